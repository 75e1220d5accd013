/// @file
/// Predefined-time nonlinear disturbance observer (docs/algorithm.md §3, §6 step 2).
///
/// Decisions where the spec is silent:
/// - Differentiation mode, first step after reset(): S_0 = 0 and z_0 = eta_dot_0 - xi_0, where
///   xi_0 is the eta_dot0 given to reset(); the model terms of the state are cached so the next
///   step's trapezoidal rule evaluates the model only at the new state.
/// - step() is the periodic hot path: it neither allocates nor throws; h > 0 and finite inputs
///   are the caller's precondition (the loop rejects bad samples before calling it).

#include "common/control/observer.h"

#include <cmath>

#include "common/control/functions.h"

namespace skyarm::control {

namespace {
const ObserverParams& validated(const ObserverParams& params) {
  params.validate();
  return params;
}
}  // namespace

Observer::Observer(const dynamics::Model& nominal, const ObserverParams& params)
    : nominal_(nominal), params_(validated(params)) {
  const double l = params_.l();
  const double N = static_cast<double>(dynamics::kDof);
  a_l_ = std::pow(2.0, l / 2.0 - 1.0);
  b_l_ = std::pow(2.0, -1.0 - l / 2.0) * std::pow(N, l / 2.0);
  g1_ = 2.0 / (l * params_.Tc1);
  // Valid (if unused) terms before the first step.
  nominal_.evaluate(VectorN::Zero(), VectorN::Zero(), &terms_);
  terms_prev_ = terms_;
}

void Observer::reset(double t0, const VectorN& eta_dot0, const VectorN& delta_hat0) {
  t0_ = t0;
  delta_hat_ = delta_hat0;
  delta_hat_prev_ = delta_hat0;
  xi_ = eta_dot0;
  z_prev_.setZero();
  first_step_ = true;
}

VectorN Observer::estimate_rate(const VectorN& S) const {
  const double l = params_.l();
  const double n = S.norm();
  const double unit_scale = n > 0.0 ? params_.sigma / n : 0.0;  // sigma S/||S||, 0 at S = 0
  VectorN rate;
  for (int i = 0; i < dynamics::kDof; ++i) {
    const double s = S[i];
    rate[i] = (params_.k + g1_ + unit_scale) * s + params_.mu * sat(s, params_.phi) +
              g1_ * sig_pair(s, l, a_l_, b_l_);
  }
  return rate;
}

ObserverOutput Observer::step(const VectorN& eta, const VectorN& eta_dot,
                              const VectorN& eta_ddot_measured, const VectorN& u_applied,
                              double h, const dynamics::DynamicsTerms* nominal_terms) {
  // The model at the new state, evaluated once. In difference mode the two slots alternate
  // so the previous state's terms stay cached without copying them.
  const bool difference = params_.mode == ObserverMode::kDifferentiation;
  if (difference) current_is_prev_slot_ = !current_is_prev_slot_;
  // Given terms are used in place in measured mode and copied into the slot in difference
  // mode (the next step needs them as the previous state's).
  dynamics::DynamicsTerms& slot = current_is_prev_slot_ ? terms_prev_ : terms_;
  const dynamics::DynamicsTerms& previous = current_is_prev_slot_ ? terms_ : terms_prev_;
  if (nominal_terms == nullptr) {
    nominal_.evaluate(eta, eta_dot, &slot);
  } else if (difference) {
    slot = *nominal_terms;
  }
  const dynamics::DynamicsTerms& current =
      (nominal_terms != nullptr && !difference) ? *nominal_terms : slot;

  ObserverOutput out;
  if (!difference) {
    // S_k = eta_ddot_meas - alpha - beta u_prev - delta_hat_k.
    out.S = eta_ddot_measured - current.acceleration(u_applied) - delta_hat_;
  } else if (first_step_) {
    out.S.setZero();
    z_prev_ = eta_dot - xi_;
  } else {
    // xi_k = xi_(k-1) + (h/2)(a(x_(k-1), u) + a(x_k, u)) + h delta_hat_(k-1), a = alpha + beta u.
    xi_ += (0.5 * h) * (previous.acceleration(u_applied) + current.acceleration(u_applied)) +
           h * delta_hat_prev_;
    const VectorN z = eta_dot - xi_;
    out.S = (z - z_prev_) / h;
    z_prev_ = z;
  }
  first_step_ = false;

  out.delta_hat = delta_hat_;
  // delta_hat_(k+1) = delta_hat_k + h delta_hat_dot(S_k).
  delta_hat_prev_ = delta_hat_;
  delta_hat_ += h * estimate_rate(out.S);
  return out;
}

}  // namespace skyarm::control
