#pragma once
/// @file
/// Predefined-time nonlinear disturbance observer (paper Theorem 1, docs/algorithm.md §3).
///
/// With l = p1/q1, a_l = 2^(l/2 - 1), b_l = 2^(-1 - l/2) N^(l/2), g1 = 2 / (l Tc1):
///
///     z = eta_dot - xi,   S = z_dot (= delta - delta_hat)
///     xi_dot        = alpha + beta u + delta_hat
///     delta_hat_dot = (k + g1) S + mu Sat(S) + sigma S/||S||
///                     + g1 (a_l sig^(1-l)(S) + b_l sig^(1+l)(S))
///
/// If ||delta_dot|| <= sigma, S = 0 for all t >= t0 + Tc1 whatever the initial estimate.
/// Discrete schedule (docs/algorithm.md §6 step 2): step() computes S_k from the state at t_k and
/// the command applied over the last period, returns delta_hat_k and S_k, then advances
/// delta_hat by forward Euler. In differentiation mode xi advances by the trapezoidal rule.

#include "common/control/params.h"
#include "common/dynamics/model.h"

namespace skyarm::control {

using dynamics::VectorN;

struct ObserverOutput {
  VectorN delta_hat;  ///< estimate at t_k (acceleration units)
  VectorN S;          ///< S_k
};

class Observer {
 public:
  /// Validates `params`. Keeps a copy of the nominal model.
  Observer(const dynamics::Model& nominal, const ObserverParams& params);

  /// Re-arms the contract at t0: delta_hat(t0) = delta_hat0, xi(t0) = eta_dot0, S_0 = 0 in
  /// differentiation mode.
  void reset(double t0, const VectorN& eta_dot0, const VectorN& delta_hat0);

  /// One period. `eta_ddot_measured` is used (and required) in measured-acceleration mode and
  /// ignored in differentiation mode. `u_applied` is the command applied over [t_(k-1), t_k].
  /// `nominal_terms`, optional, are the nominal model's terms at (eta, eta_dot) when the caller
  /// already has them: exactly nominal.evaluate(eta, eta_dot), so the output is bit-identical
  /// either way; null: the observer evaluates them itself.
  ObserverOutput step(const VectorN& eta, const VectorN& eta_dot,
                      const VectorN& eta_ddot_measured, const VectorN& u_applied, double h,
                      const dynamics::DynamicsTerms* nominal_terms = nullptr);

  /// delta_hat_dot as a function of S (exposed for tests).
  VectorN estimate_rate(const VectorN& S) const;

  const ObserverParams& params() const { return params_; }
  double t0() const { return t0_; }
  /// t0 + Tc1: the time after which S must be 0.
  double deadline() const { return t0_ + params_.Tc1; }

 private:
  dynamics::Model nominal_;
  ObserverParams params_;
  double t0_ = 0.0;
  VectorN delta_hat_ = VectorN::Zero();
  VectorN xi_ = VectorN::Zero();
  VectorN z_prev_ = VectorN::Zero();
  bool first_step_ = true;
  dynamics::DynamicsTerms terms_;
  dynamics::DynamicsTerms terms_prev_;
  VectorN delta_hat_prev_ = VectorN::Zero();  ///< delta_hat_(k-1), held over the last period
  bool current_is_prev_slot_ = false;  ///< which of terms_/terms_prev_ holds the newest state
  double a_l_ = 0.0;  ///< 2^(l/2 - 1)
  double b_l_ = 0.0;  ///< 2^(-1 - l/2) N^(l/2)
  double g1_ = 0.0;   ///< 2 / (l Tc1)
};

}  // namespace skyarm::control
