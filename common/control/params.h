#pragma once
/// @file
/// Parameters of the observer and the controllers, validated at construction against
/// docs/algorithm.md §5. A violated rule throws dynamics::ValidationError
/// (common/dynamics/validation_error.h, a std::invalid_argument) carrying the key, the value and
/// the rule; its message is `controller.Tc2 = -1: must be > 0`. The paper's parity
/// conditions on exponents are not needed with sig^a; they are returned as warnings.

#include <string>
#include <vector>

namespace skyarm::control {

/// How the observer obtains the acceleration it needs for S (docs/algorithm.md §3).
enum class ObserverMode {
  kMeasuredAcceleration,  ///< (a) the state carries a measured eta_ddot
  kDifferentiation,       ///< (b) S is the backward difference of z over one period
};

struct ObserverParams {
  double Tc1 = 8.0;    ///< predefined time, s
  double p1 = 2.0;     ///< l = p1 / q1 in (0, 1)
  double q1 = 3.0;
  double mu = 1.0;
  double sigma = 2.0;  ///< must bound ||delta_dot|| for the guarantee
  double k = 0.4;
  double phi = 0.1;    ///< Sat boundary layer (shared with the controllers)
  ObserverMode mode = ObserverMode::kMeasuredAcceleration;

  double l() const { return p1 / q1; }
  /// Throws dynamics::ValidationError (prefix names the YAML section, e.g. "observer").
  void validate(const std::string& prefix = "observer") const;
  /// Parity warnings (p1 even, q1 odd) and, when `delta_dot_bound` >= 0 is known,
  /// `sigma` below it.
  std::vector<std::string> warnings(const std::string& prefix = "observer",
                                    double delta_dot_bound = -1.0) const;
};

/// Adaptive gain rho(t) of AFTSMC and PT-AFTSMC (docs/algorithm.md §4).
struct AdaptiveGainParams {
  double rho0 = 1.0;
  double rho_a = 0.5;
  double rho_b = 5.0;
  double d = 1.0;
  double k1 = 2.0;
  double k2 = 4.0;
  double epsilon = 2.5;
  void validate(const std::string& prefix = "controller.adaptive") const;
};

/// What the controller subtracts to cancel the disturbance (docs/algorithm.md §4).
enum class Compensation {
  kEstimatePlusResidual,  ///< delta_c = delta_hat + S (the paper's u1; default)
  kEstimate,              ///< delta_c = delta_hat (conventional)
};

/// Parameters of all three laws; each law reads the ones it uses.
struct ControllerParams {
  // FTSMC / AFTSMC surface S2 and reaching law.
  double lambda1 = 10.0;
  double lambda2 = 8.0;
  double m = 5.0;  ///< r1 = m / n in (1, 2)
  double n = 3.0;
  double p = 1.0;  ///< r0 = p / q in (0, 1)
  double q = 3.0;
  double c1 = 1.0;  ///< FTSMC switching gain
  double c2 = 0.2;
  double c3 = 0.2;
  // PT-AFTSMC.
  double Tc2 = 8.0;  ///< reaching time bound, s
  double Tc3 = 2.0;  ///< sliding time bound, s
  double m2 = 2.0;   ///< r = m2 / n2 in (0, 1)
  double n2 = 3.0;
  double p2 = 2.0;   ///< chi = p2 / q2 in (0, 1)
  double q2 = 3.0;
  double nu = 0.4;
  // Shared.
  double phi = 0.1;     ///< Sat boundary layer
  double eps_s = 1e-3;  ///< nonsingular continuation radius
  Compensation compensation = Compensation::kEstimatePlusResidual;
  AdaptiveGainParams adaptive;

  double r1() const { return m / n; }
  double r0() const { return p / q; }
  double r() const { return m2 / n2; }
  double chi() const { return p2 / q2; }
  void validate(const std::string& prefix = "controller") const;
  /// Parity warnings: m, n, p, q odd; m2, p2 even; n2, q2 odd.
  std::vector<std::string> warnings(const std::string& prefix = "controller") const;
};

}  // namespace skyarm::control
