#pragma once
/// @file
/// Adaptive switching gain rho(t) shared by AFTSMC and PT-AFTSMC (docs/algorithm.md §4):
///
///     D1 = d (1 + k1 exp(-s)),  D2 = d (1 + k2 exp(-s)),   s = ||S_j||
///     rho >= rho_b:          rho_dot = D2 (sign(s - epsilon) - 1)
///     rho_a < rho < rho_b:   rho_dot = D1 (sign(s - epsilon) + 1) + D2 (sign(s - epsilon) - 1)
///     rho <= rho_a:          rho_dot = D1 (sign(s - epsilon) + 1)
///
/// then rho <- clamp(rho + h rho_dot, rho_a, rho_b).

#include "common/control/params.h"

namespace skyarm::control {

class AdaptiveGain {
 public:
  explicit AdaptiveGain(const AdaptiveGainParams& params);  ///< validates
  void reset() { rho_ = params_.rho0; }
  double rho() const { return rho_; }
  /// rho_dot at the current rho for surface norm s.
  double rate(double s) const;
  /// rho_(k+1) = clamp(rho_k + h rho_dot_k).
  void update(double s, double h);
  const AdaptiveGainParams& params() const { return params_; }

 private:
  AdaptiveGainParams params_;
  double rho_;
};

}  // namespace skyarm::control
