/// @file
/// Adaptive switching gain (docs/algorithm.md §4). At s == epsilon sign(0) = 0, so inside the band
/// rho_dot = D1 - D2; at the band edges the clamp keeps rho in [rho_a, rho_b].

#include "common/control/adaptive_gain.h"

#include <algorithm>
#include <cmath>

#include "common/control/functions.h"

namespace skyarm::control {

AdaptiveGain::AdaptiveGain(const AdaptiveGainParams& params) : params_(params) {
  params_.validate();
  rho_ = params_.rho0;
}

double AdaptiveGain::rate(double s) const {
  const double e = std::exp(-s);
  const double D1 = params_.d * (1.0 + params_.k1 * e);
  const double D2 = params_.d * (1.0 + params_.k2 * e);
  const double sg = sign(s - params_.epsilon);
  if (rho_ >= params_.rho_b) return D2 * (sg - 1.0);
  if (rho_ <= params_.rho_a) return D1 * (sg + 1.0);
  return D1 * (sg + 1.0) + D2 * (sg - 1.0);
}

void AdaptiveGain::update(double s, double h) {
  rho_ = std::clamp(rho_ + h * rate(s), params_.rho_a, params_.rho_b);
}

}  // namespace skyarm::control
