/// @file
/// Validation of the observer and controller parameters (docs/algorithm.md §5).
///
/// Every rule throws dynamics::ValidationError (a std::invalid_argument) with the message
/// `<prefix>.<key> = <value>: must be <rule>`; exponent ratios are reported under the pair of
/// keys that forms them (`observer.p1/q1 = 1.5: l must be in (0, 1)`). Each key is first
/// checked to be finite, then against its rule, in declaration order, so the first violated
/// rule is the one reported. Values are printed in the shortest form that round-trips.

#include "common/control/params.h"

#include <charconv>
#include <cmath>

#include "common/dynamics/validation_error.h"

namespace skyarm::control {
namespace {

std::string format_value(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

[[noreturn]] void fail(const std::string& prefix, const std::string& key, double value,
                       const std::string& rule) {
  throw dynamics::ValidationError(prefix + "." + key, format_value(value), rule);
}

void require_finite(const std::string& prefix, const std::string& key, double value) {
  if (!std::isfinite(value)) fail(prefix, key, value, "must be finite");
}

void require_positive(const std::string& prefix, const std::string& key, double value) {
  require_finite(prefix, key, value);
  if (!(value > 0.0)) fail(prefix, key, value, "must be > 0");
}

/// A ratio `num/den` named `symbol`, which must lie in the open interval (lo, hi).
void require_ratio_in(const std::string& prefix, const std::string& num_key, double num,
                      const std::string& den_key, double den, const std::string& symbol,
                      double lo, double hi) {
  require_finite(prefix, num_key, num);
  require_finite(prefix, den_key, den);
  const double ratio = num / den;
  if (!(ratio > lo && ratio < hi)) {
    fail(prefix, num_key + "/" + den_key, ratio,
         symbol + " must be in (" + format_value(lo) + ", " + format_value(hi) + ")");
  }
}

bool is_integer(double x) { return std::isfinite(x) && std::floor(x) == x; }
bool is_odd_integer(double x) { return is_integer(x) && std::fmod(std::abs(x), 2.0) == 1.0; }
bool is_even_integer(double x) { return is_integer(x) && std::fmod(std::abs(x), 2.0) == 0.0; }

void parity_warning(std::vector<std::string>* out, const std::string& prefix,
                    const std::string& key, double value, bool want_odd) {
  const bool ok = want_odd ? is_odd_integer(value) : is_even_integer(value);
  if (ok) return;
  out->push_back(prefix + "." + key + " = " + format_value(value) + ": the paper requires " +
                 (want_odd ? "an odd" : "an even") +
                 " integer (not needed here: sig^a is odd for any exponent)");
}

}  // namespace

void ObserverParams::validate(const std::string& prefix) const {
  require_positive(prefix, "Tc1", Tc1);
  require_ratio_in(prefix, "p1", p1, "q1", q1, "l", 0.0, 1.0);
  require_positive(prefix, "mu", mu);
  require_positive(prefix, "sigma", sigma);
  require_positive(prefix, "k", k);
  require_positive(prefix, "phi", phi);
}

std::vector<std::string> ObserverParams::warnings(const std::string& prefix,
                                                  double delta_dot_bound) const {
  std::vector<std::string> out;
  parity_warning(&out, prefix, "p1", p1, /*want_odd=*/false);
  parity_warning(&out, prefix, "q1", q1, /*want_odd=*/true);
  if (delta_dot_bound >= 0.0 && sigma < delta_dot_bound) {
    out.push_back(prefix + ".sigma = " + format_value(sigma) +
                  ": below the disturbance-rate bound ||delta_dot|| <= " +
                  format_value(delta_dot_bound) +
                  "; the predefined-time guarantee of the observer does not hold");
  }
  return out;
}

void AdaptiveGainParams::validate(const std::string& prefix) const {
  require_positive(prefix, "rho_a", rho_a);
  require_finite(prefix, "rho_b", rho_b);
  require_finite(prefix, "rho0", rho0);
  if (!(rho_a <= rho0 && rho0 <= rho_b)) {
    fail(prefix, "rho0", rho0,
         "must satisfy rho_a <= rho0 <= rho_b (rho_a = " + format_value(rho_a) +
             ", rho_b = " + format_value(rho_b) + ")");
  }
  require_positive(prefix, "d", d);
  require_positive(prefix, "k1", k1);
  require_positive(prefix, "k2", k2);
  require_positive(prefix, "epsilon", epsilon);
}

void ControllerParams::validate(const std::string& prefix) const {
  require_positive(prefix, "lambda1", lambda1);
  require_positive(prefix, "lambda2", lambda2);
  require_ratio_in(prefix, "m", m, "n", n, "r1", 1.0, 2.0);
  require_ratio_in(prefix, "p", p, "q", q, "r0", 0.0, 1.0);
  require_positive(prefix, "c1", c1);
  require_positive(prefix, "c2", c2);
  require_positive(prefix, "c3", c3);
  require_positive(prefix, "Tc2", Tc2);
  require_positive(prefix, "Tc3", Tc3);
  require_ratio_in(prefix, "m2", m2, "n2", n2, "r", 0.0, 1.0);
  require_ratio_in(prefix, "p2", p2, "q2", q2, "chi", 0.0, 1.0);
  require_positive(prefix, "nu", nu);
  require_positive(prefix, "phi", phi);
  require_positive(prefix, "eps_s", eps_s);
  adaptive.validate(prefix + ".adaptive");
}

std::vector<std::string> ControllerParams::warnings(const std::string& prefix) const {
  std::vector<std::string> out;
  parity_warning(&out, prefix, "m", m, /*want_odd=*/true);
  parity_warning(&out, prefix, "n", n, /*want_odd=*/true);
  parity_warning(&out, prefix, "p", p, /*want_odd=*/true);
  parity_warning(&out, prefix, "q", q, /*want_odd=*/true);
  parity_warning(&out, prefix, "m2", m2, /*want_odd=*/false);
  parity_warning(&out, prefix, "n2", n2, /*want_odd=*/true);
  parity_warning(&out, prefix, "p2", p2, /*want_odd=*/false);
  parity_warning(&out, prefix, "q2", q2, /*want_odd=*/true);
  return out;
}

}  // namespace skyarm::control
