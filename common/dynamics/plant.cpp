#include "common/dynamics/plant.h"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/dynamics/validation_error.h"

namespace skyarm::dynamics {

namespace {

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

}  // namespace

void PlantOptions::validate() const {
  if (substeps < 1) {
    throw ValidationError("plant.substeps", std::to_string(substeps), "must be >= 1");
  }
  for (int i = 0; i < kDof; ++i) {
    const double limit = actuator_limit(i);
    // +infinity is allowed and means "no limit"; NaN compares false and is rejected here.
    if (!(limit > 0.0)) {
      throw ValidationError("plant.actuator_limit[" + std::to_string(i) + "]", format_number(limit),
                            "must be > 0 (inf = no limit)", kCoordinateNames[i]);
    }
  }
}

Plant::Plant(const Model& true_model, const PlantOptions& options,
             const TimeFunction* acceleration_disturbance, const TimeFunction* external_force)
    : model_(true_model),
      options_(options),
      disturbance_(acceleration_disturbance),
      force_(external_force) {
  options_.validate();
}

void Plant::reset(const PlantState& state) {
  state_ = state;
  state_terms_valid_ = false;
  last_applied_.setZero();
  last_saturated_ = false;
}

VectorN Plant::saturate(const VectorN& u) const {
  // With an infinite limit this is the identity; NaN components pass through unchanged (the
  // command is the caller's to validate, the plant does not invent a value).
  return u.cwiseMax(-options_.actuator_limit).cwiseMin(options_.actuator_limit);
}

VectorN Plant::acceleration_from(const DynamicsTerms& terms, const VectorN& generalized_force,
                                 const VectorN* disturbance) {
  VectorN eta_ddot = terms.acceleration(generalized_force);
  if (disturbance != nullptr) eta_ddot += *disturbance;
  return eta_ddot;
}

VectorN Plant::generalized_force(double t, const VectorN& u_applied) const {
  VectorN force = u_applied;
  if (force_ != nullptr) force += force_->value(t);
  return force;
}

VectorN Plant::acceleration(double t, const VectorN& eta, const VectorN& eta_dot,
                            const VectorN& u_applied) const {
  DynamicsTerms terms;
  model_.evaluate(eta, eta_dot, &terms);
  VectorN disturbance;
  if (disturbance_ != nullptr) disturbance = disturbance_->value(t);
  return acceleration_from(terms, generalized_force(t, u_applied),
                           disturbance_ != nullptr ? &disturbance : nullptr);
}

VectorN Plant::measured_acceleration() const {
  if (!state_terms_valid_) {
    model_.evaluate(state_.eta, state_.eta_dot, &state_terms_);
    if (disturbance_ != nullptr) state_disturbance_ = disturbance_->value(state_.t);
    if (force_ != nullptr) state_force_ = force_->value(state_.t);
    state_terms_valid_ = true;
  }
  VectorN force = last_applied_;
  if (force_ != nullptr) force += state_force_;
  return acceleration_from(state_terms_, force, disturbance_ != nullptr ? &state_disturbance_ : nullptr);
}

// The period h is the caller's (validated once by the scenario/config layer); step() neither
// checks nor throws, as the periodic step must not (docs/architecture.md, "Layers of `common/`":
// the math core sizes everything once). Every VectorN below is fixed-size: no allocation.
//
// Substep s spans [t_s, t_(s+1)], t_s = t_start + s dt, computed from the period start so that
// t does not accumulate rounding, and so that substep s's last stage and substep s+1's first
// stage see the same time: f and delta_inj are evaluated once per distinct time (t_s and the
// midpoint t_s + dt/2, shared by stages 2 and 3). The first stage of the period reuses the terms
// (and f, delta_inj) that measured_acceleration() cached at the same state and time. These are
// the same calls on the same numbers as evaluating each stage from scratch.
VectorN Plant::step(const VectorN& u, double h) {
  const VectorN u_applied = saturate(u);
  last_saturated_ = (u_applied.array() != u.array()).any();

  // Classic RK4 on y = (eta, eta_dot), y' = (eta_dot, a(t, eta, eta_dot, u_applied)).
  const int n = options_.substeps;
  const double dt = h / n;
  const double t_start = state_.t;
  VectorN eta = state_.eta;
  VectorN eta_dot = state_.eta_dot;
  DynamicsTerms terms;
  // delta_inj and f at t_s, the midpoint and t_(s+1) (zero-size work when absent).
  VectorN d_start, d_mid, d_end, f_start, f_mid, f_end;
  const bool cached = state_terms_valid_;
  if (disturbance_ != nullptr) d_start = cached ? state_disturbance_ : disturbance_->value(t_start);
  if (force_ != nullptr) f_start = cached ? state_force_ : force_->value(t_start);
  const VectorN* dist_start = disturbance_ != nullptr ? &d_start : nullptr;
  const VectorN* dist_mid = disturbance_ != nullptr ? &d_mid : nullptr;
  const VectorN* dist_end = disturbance_ != nullptr ? &d_end : nullptr;
  VectorN gf_start = u_applied, gf_mid = u_applied, gf_end = u_applied;  // u_applied + f(t)
  if (force_ != nullptr) gf_start += f_start;
  for (int s = 0; s < n; ++s) {
    const double t = t_start + s * dt;
    const double t_mid = t + 0.5 * dt;
    const double t_end = t_start + (s + 1) * dt;
    if (disturbance_ != nullptr) {
      d_mid = disturbance_->value(t_mid);
      d_end = disturbance_->value(t_end);
    }
    if (force_ != nullptr) {
      f_mid = force_->value(t_mid);
      f_end = force_->value(t_end);
      gf_mid = u_applied;
      gf_mid += f_mid;
      gf_end = u_applied;
      gf_end += f_end;
    }

    const VectorN k1_x = eta_dot;
    const DynamicsTerms* k1_terms = &terms;
    if (s == 0 && cached) {
      k1_terms = &state_terms_;
    } else {
      model_.evaluate(eta, eta_dot, &terms);
    }
    const VectorN k1_v = acceleration_from(*k1_terms, gf_start, dist_start);
    const VectorN k2_x = eta_dot + 0.5 * dt * k1_v;
    model_.evaluate(eta + 0.5 * dt * k1_x, k2_x, &terms);
    const VectorN k2_v = acceleration_from(terms, gf_mid, dist_mid);
    const VectorN k3_x = eta_dot + 0.5 * dt * k2_v;
    model_.evaluate(eta + 0.5 * dt * k2_x, k3_x, &terms);
    const VectorN k3_v = acceleration_from(terms, gf_mid, dist_mid);
    const VectorN k4_x = eta_dot + dt * k3_v;
    model_.evaluate(eta + dt * k3_x, k4_x, &terms);
    const VectorN k4_v = acceleration_from(terms, gf_end, dist_end);
    eta += (dt / 6.0) * (k1_x + 2.0 * k2_x + 2.0 * k3_x + k4_x);
    eta_dot += (dt / 6.0) * (k1_v + 2.0 * k2_v + 2.0 * k3_v + k4_v);
    // t_(s+1) is the next substep's start.
    d_start = d_end;
    gf_start = gf_end;
  }
  state_.eta = eta;
  state_.eta_dot = eta_dot;
  state_.t = t_start + h;
  state_terms_valid_ = false;
  last_applied_ = u_applied;
  return u_applied;
}

}  // namespace skyarm::dynamics
