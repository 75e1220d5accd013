#pragma once
/// @file
/// Test-only reference: docs/algorithm.md §1 written literally, one per-body Jacobian at a time,
/// in plain double (no factorisation, no AutoDiff). The production model must agree with it.

#include "common/dynamics/model.h"

namespace skyarm::dynamics::testing {

/// M(eta) = sum_k ( m_k J_v_k^T J_v_k + J_w_k^T H_k J_w_k ) with the Jacobians of §1.
MatrixN reference_mass_matrix(const ModelParams& p, const VectorN& eta);

/// U = g sum_k m_k z_k.
double reference_potential_energy(const ModelParams& p, const VectorN& eta);

/// The body rotation R_b = Rz(psi) Ry(theta) Rx(phi) and the maps T and Q of §1.
Eigen::Matrix3d reference_rotation(const VectorN& eta);
Eigen::Matrix3d reference_T(const VectorN& eta);
Eigen::Matrix3d reference_Q(const VectorN& eta);

}  // namespace skyarm::dynamics::testing
