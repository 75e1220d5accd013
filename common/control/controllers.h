#pragma once
/// @file
/// FTSMC, AFTSMC and PT-AFTSMC (paper eq. 58, Theorems 2 and 3; docs/algorithm.md §4).
///
/// Every law has the form
///
///     u = M0(eta) (v - alpha(eta, eta_dot) - delta_c) = M0 v + C0 eta_dot + G0 - M0 delta_c
///
/// with w = eta - eta_d, a law-specific desired acceleration v and delta_c = delta_hat + S
/// (paper) or delta_hat (conventional).
///
/// FTSMC / AFTSMC, r1 = m/n, r0 = p/q:
///     S2 = w_dot + lambda1 w + lambda2 sig^r1(w)
///     v  = eta_ddot_d - lambda1 w_dot - lambda2 r1 diag(|w|^(r1-1)) w_dot - K(S2)
///          - c2 S2 - c3 sig^r0(S2)
///     FTSMC: K = c1 sign(S2);  AFTSMC: K = rho(t) Sat(S2)
///
/// PT-AFTSMC, r = m2/n2, h = r/2, kappa = pi n2 / (m2 Tc3), a3 = 2^(h-1), b3 = 2^(-1-h) N^h,
/// chi = p2/q2, a_c = 2^(chi/2-1), b_c = 2^(-1-chi/2) N^(chi/2), g2 = 2/(chi Tc2):
///     S3 = w_dot + kappa (a3 sig^(1-r)(w) + b3 sig^(1+r)(w))
///     v  = eta_ddot_d - kappa (a3 (1-r) diag(|w|^-r) + b3 (1+r) diag(|w|^r)) w_dot
///          - rho Sat(S3) - (nu + g2) S3 - g2 (a_c sig^(1-chi)(S3) + b_c sig^(1+chi)(S3))
///     with sig^(1-r) and its derivative replaced inside |w_i| < eps_s by the C1 odd
///     continuation (functions.h), so the command stays bounded as w_i crosses 0.
///     Guarantee: S3 = 0 by t0 + Tc2, w = 0 by t0 + Tc2 + Tc3, for any initial state.

#include <memory>
#include <optional>
#include <string>

#include "common/control/adaptive_gain.h"
#include "common/control/params.h"
#include "common/dynamics/model.h"

namespace skyarm::control {

using dynamics::VectorN;

enum class Law { kFtsmc, kAftsmc, kPtAftsmc };

/// "ftsmc", "aftsmc", "pt-aftsmc".
const char* to_string(Law law);
/// Parses the names above; std::nullopt otherwise.
std::optional<Law> parse_law(const std::string& name);

/// What a controller reads at step k (docs/algorithm.md §6 step 3).
struct ControlInputs {
  VectorN eta = VectorN::Zero();
  VectorN eta_dot = VectorN::Zero();
  VectorN eta_d = VectorN::Zero();
  VectorN eta_dot_d = VectorN::Zero();
  VectorN eta_ddot_d = VectorN::Zero();
  VectorN delta_hat = VectorN::Zero();
  VectorN S = VectorN::Zero();  ///< the observer's S_k
  /// Optional: the nominal model's terms at (eta, eta_dot), when the caller already has them
  /// (the in-process loop evaluates them once per step for the observer, the controller and
  /// the true disturbance). Must be exactly nominal.evaluate(eta, eta_dot); null: the
  /// controller evaluates them itself. Either way the command is bit-identical.
  const dynamics::DynamicsTerms* nominal_terms = nullptr;
};

struct ControlOutput {
  VectorN u = VectorN::Zero();  ///< generalized force command
  VectorN v = VectorN::Zero();  ///< desired acceleration
  double surface_norm = 0.0;    ///< ||S2|| or ||S3||
  double rho = 0.0;             ///< adaptive gain used at this step (c1 for FTSMC)
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual Law law() const = 0;
  /// Computes u_k from the inputs, then advances the adaptive gain by h. Does not allocate.
  virtual ControlOutput step(const ControlInputs& in, double h) = 0;
  /// Re-arms the contract at t0 (resets the adaptive gain).
  virtual void reset(double t0) = 0;
  double t0() const { return t0_; }
  const ControllerParams& params() const { return params_; }

 protected:
  Controller(const dynamics::Model& nominal, const ControllerParams& params);
  /// u = M0 (v - alpha - delta_c) at the inputs' state.
  VectorN command_from_acceleration(const ControlInputs& in, const VectorN& v);

  dynamics::Model nominal_;
  ControllerParams params_;
  double t0_ = 0.0;
  dynamics::DynamicsTerms terms_;
};

/// Validates `params` and builds the law.
std::unique_ptr<Controller> make_controller(Law law, const dynamics::Model& nominal,
                                            const ControllerParams& params);

/// Theorem 2's settling-time bound for AFTSMC/FTSMC (depends on the initial state):
///     t_s1 <= 1/(2 c2 (1 - e)) ln((2 c2 V0^(1-e) + 2^e c3) / (2^e c3)),
///     e = (p+q)/(2q), V0 = 0.5 S2(0)^T S2(0).
/// Reported, never promised.
double aftsmc_settling_bound(const ControllerParams& params, double V0);

}  // namespace skyarm::control
