#pragma once
/// @file
/// The plant's safe action when the command stream is stale beyond its hold time: gravity
/// compensation with damping, in generalized forces, on the NOMINAL model:
///
///     u_safe = G0(eta) - K_d eta_dot,     K_d = diag(damping) >= 0
///
/// Why this action: with the true model equal to the nominal one and no disturbance, the
/// closed loop is M eta_ddot + C eta_dot = -K_d eta_dot, so the energy-like function
/// V = 0.5 eta_dot^T M eta_dot satisfies V_dot = -eta_dot^T K_d eta_dot <= 0 (M_dot - 2C is
/// skew-symmetric): the airframe holds its weight, the arm its gravity torques, and every
/// generalized velocity decays instead of the vehicle falling or spinning up. It needs no
/// reference and no observer, so it is valid when every other process is gone. It does not
/// restore position or attitude (no stiffness term: a stale reference is not trusted); it
/// buys time until fresh commands resume or a person takes over. A disturbance still acts
/// and is not compensated.
///
/// Not part of the paper, which does not cover faults (docs/algorithm.md §8); the gains are per-coordinate
/// plant configuration (deploy/config/plant.yaml, `safe.damping`).

#include "common/dynamics/model.h"

namespace skyarm::control {

/// G0(eta) - damping .* eta_dot. `damping` entries must be >= 0 (validated by the caller's
/// configuration loader).
inline dynamics::VectorN safe_action(const dynamics::Model& nominal, const dynamics::VectorN& eta,
                                     const dynamics::VectorN& eta_dot,
                                     const dynamics::VectorN& damping) {
  return nominal.gravity_vector(eta) - damping.cwiseProduct(eta_dot);
}

}  // namespace skyarm::control
