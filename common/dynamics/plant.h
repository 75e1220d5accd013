#pragma once
/// @file
/// The true plant: integrates M eta_ddot + C eta_dot + G = sat(u) + f(t), plus an injected
/// disturbance delta_inj(t) in acceleration space (docs/algorithm.md §1 and §6).
///
///     eta_ddot = M^-1 (sat(u) + f(t) - C eta_dot - G) + delta_inj(t)
///
/// Fixed-step RK4, the command held constant over the control period (zero-order hold),
/// `substeps` RK4 steps per period (default 4). Paper mode: the true model is the nominal one,
/// f = 0 and delta_inj is the paper's disturbance. Model-error mode: the true model has scaled
/// parameters and/or f(t) != 0.

#include <limits>

#include "common/dynamics/model.h"
#include "common/dynamics/time_function.h"

namespace skyarm::dynamics {

struct PlantOptions {
  int substeps = 4;  ///< RK4 steps per control period, >= 1
  /// Per-coordinate bound on |u| (generalized force). Infinity = no limit (the paper).
  VectorN actuator_limit = VectorN::Constant(std::numeric_limits<double>::infinity());
  void validate() const;  ///< throws ValidationError (validation_error.h): key, value, rule
};

struct PlantState {
  double t = 0.0;  ///< s
  VectorN eta = VectorN::Zero();
  VectorN eta_dot = VectorN::Zero();
};

class Plant {
 public:
  /// `acceleration_disturbance` (delta_inj) and `external_force` (f) may be null (zero).
  /// The pointed-to functions must outlive the plant.
  Plant(const Model& true_model, const PlantOptions& options,
        const TimeFunction* acceleration_disturbance, const TimeFunction* external_force);

  void reset(const PlantState& state);
  const PlantState& state() const { return state_; }

  /// Applies the actuator limit to a command.
  VectorN saturate(const VectorN& u) const;

  /// f(t, eta, eta_dot, u): the true acceleration with u already saturated by the caller.
  VectorN acceleration(double t, const VectorN& eta, const VectorN& eta_dot,
                       const VectorN& u_applied) const;

  /// The acceleration a perfect IMU + encoders report at the current state under the command
  /// applied over the last period (docs/algorithm.md §6 step 1). The model terms it evaluates at
  /// the current state are kept (a cache, hence `mutable`) and reused by the next step()'s first
  /// RK4 stage, which needs the same M, C eta_dot + G, f and delta_inj: the numbers are
  /// bit-identical with or without the cache, one model evaluation per period cheaper. Not for
  /// concurrent use.
  VectorN measured_acceleration() const;

  /// Saturates u, holds it over [t, t + h] and integrates with RK4. Returns the applied
  /// (saturated) command. Does not allocate.
  VectorN step(const VectorN& u, double h);

  /// The command applied over the last period (zero before the first step).
  const VectorN& last_applied_command() const { return last_applied_; }
  /// True when the last step clipped at least one coordinate.
  bool last_step_saturated() const { return last_saturated_; }

 private:
  Model model_;
  PlantOptions options_;
  const TimeFunction* disturbance_;
  const TimeFunction* force_;
  /// eta_ddot from the terms at a state, the total generalized force and the injected
  /// disturbance (null: none).
  static VectorN acceleration_from(const DynamicsTerms& terms, const VectorN& generalized_force,
                                   const VectorN* disturbance);
  /// u_applied + f(t) (u_applied alone without f).
  VectorN generalized_force(double t, const VectorN& u_applied) const;

  PlantState state_;
  mutable DynamicsTerms state_terms_;        ///< model terms at state_, when valid
  mutable VectorN state_disturbance_ = VectorN::Zero();  ///< delta_inj(state_.t), when valid
  mutable VectorN state_force_ = VectorN::Zero();       ///< f(state_.t), when valid
  mutable bool state_terms_valid_ = false;
  VectorN last_applied_ = VectorN::Zero();
  bool last_saturated_ = false;
};

}  // namespace skyarm::dynamics
