#pragma once
/// @file
/// Euler-Lagrange model of the aerial manipulator: M(eta), C(eta, eta_dot), G(eta).
///
/// docs/algorithm.md §1. For each rigid body k (airframe, link 1, link 2):
///
///     M(eta) = sum_k ( m_k J_v_k^T J_v_k + J_w_k^T H_k J_w_k )
///
/// with J_v_k mapping eta_dot to the inertial velocity of the body's centre of mass and J_w_k
/// mapping eta_dot to its angular velocity in its own frame. C comes from the Christoffel
/// symbols of M, with the partial derivatives of M computed exactly by forward-mode automatic
/// differentiation (Eigen's AutoDiff module); G = dU/deta with U = g sum_k m_k z_k.
///
/// The hot path (evaluate(), coriolis_vector(), gravity_vector()) needs only the vector
/// C eta_dot, which is the same for every valid C; it computes it, exactly and without any
/// derivative of M, by a Newton-Euler pass over the three bodies (docs/decisions.md). The
/// Christoffel form stays as the reference (coriolis_matrix(), christoffel_coriolis_vector(),
/// mass_matrix_partials()) and the tests hold the two together.
///
/// The class is a constant model (Pinocchio's Model); every evaluation works on fixed-size
/// types and does not allocate.

#include <array>
#include <string>

#include <Eigen/Cholesky>  // kept for includers that use M.llt()/ldlt() (tests, tools)
#include <Eigen/Core>

#include "common/dynamics/types.h"

namespace skyarm::dynamics {

/// Physical parameters (docs/algorithm.md §1, paper Table 1). SI units.
struct ModelParams {
  double gravity = 9.81;                                 ///< m/s^2, along -z
  double airframe_mass = 2.0;                            ///< kg
  Eigen::Vector3d airframe_inertia{1.24, 1.24, 2.48};   ///< kg m^2, body (x, y, z)
  std::array<double, kNumJoints> link_mass{0.5, 0.5};    ///< kg
  std::array<double, kNumJoints> link_length{0.15, 0.15};///< m
  /// Link inertia, diagonal in the link frame: (x along the link, y the joint axis, z).
  /// Table 1's "Ix = Iy = 0.001, Iz = 0" read as zero about the long axis (docs/algorithm.md §1).
  std::array<Eigen::Vector3d, kNumJoints> link_inertia{Eigen::Vector3d(0.0, 0.001, 0.001),
                                                       Eigen::Vector3d(0.0, 0.001, 0.001)};

  /// Throws ValidationError (validation_error.h) naming the key, the value and the rule
  /// (docs/algorithm.md §5): masses and lengths > 0, inertias >= 0 (airframe inertias > 0),
  /// gravity >= 0, all finite.
  void validate() const;

  /// A copy with every mass scaled by `mass_scale` and every inertia by `inertia_scale`
  /// (model-error mode). Scales must be finite and > 0.
  ModelParams scaled(double mass_scale, double inertia_scale) const;
};

/// Solves M x = b for the model's mass matrix by block elimination on its constant
/// translational block (the hot path: a general 8x8 Cholesky costs several times more).
///
/// M = [[m I3, A], [A^T, B]] with m = M(0, 0) > 0 the total mass, A = M_tr (3 x 5) and
/// B = M_rr (5 x 5). The Schur complement S = B - A^T A / m is symmetric positive definite
/// whenever M is, and is factored as S = L D L^T (L unit lower triangular, no square roots).
/// Then, for b = (b_t, b_r):
///
///     x_r = S^-1 (b_r - A^T b_t / m),   x_t = (b_t - A x_r) / m.
///
/// compute() reads only the entries that structure defines (the top-left block of every
/// Model's M is m I3: see inertia_blocks.h); it neither allocates nor throws.
class MassSolver {
 public:
  static constexpr int kRotDof = kDof - 3;

  /// Factors M. Afterwards positive_definite() tells whether every pivot was > 0 (false also
  /// for NaN entries); solve() is meaningful only then.
  void compute(const MatrixN& M);
  bool positive_definite() const { return positive_definite_; }
  /// M^-1 b.
  VectorN solve(const VectorN& b) const;

 private:
  // Plain arrays (the hot path: the compiler keeps the unrolled loops in registers).
  double inv_m_ = 1.0;                 ///< 1 / m
  double a_[kRotDof][3] = {};          ///< column i of M_tr
  double l_[kRotDof][kRotDof] = {};    ///< L, strictly lower part used
  double inv_d_[kRotDof] = {};         ///< 1 / D
  bool positive_definite_ = false;
};

/// The terms the control laws and the integrator need at one state, computed in one pass.
struct DynamicsTerms {
  MatrixN mass;                   ///< M(eta)
  VectorN bias;                   ///< C(eta, eta_dot) eta_dot + G(eta)
  MassSolver mass_solver;         ///< factor of M, for M^-1 x

  /// eta_ddot = M^-1 (u - bias): the model's acceleration under generalized force u.
  VectorN acceleration(const VectorN& u) const { return mass_solver.solve(u - bias); }
};

class Model {
 public:
  /// Validates `params` (throws std::invalid_argument).
  explicit Model(const ModelParams& params);

  const ModelParams& params() const { return params_; }

  /// M(eta), symmetric positive definite.
  MatrixN mass_matrix(const VectorN& eta) const;

  /// dM/d eta_i for every i, exact (AutoDiff). Entries for x, y, z are zero.
  std::array<MatrixN, kDof> mass_matrix_partials(const VectorN& eta) const;

  /// C(eta, eta_dot) from the Christoffel symbols of M (docs/algorithm.md §1):
  /// C_kj = sum_i 0.5 (dM_kj/deta_i + dM_ki/deta_j - dM_ij/deta_k) eta_dot_i.
  MatrixN coriolis_matrix(const VectorN& eta, const VectorN& eta_dot) const;

  /// C(eta, eta_dot) eta_dot, computed without forming C and without derivatives of M, by a
  /// Newton-Euler pass over the bodies: sum_k J_v_k^T m_k J_v_dot_k eta_dot +
  /// J_w_k^T (H_k J_w_dot_k eta_dot + w_k x H_k w_k) (model.cpp, fast_pass). The hot path's form;
  /// equal to christoffel_coriolis_vector() up to rounding (at most 7e-15 relative over 1e5 random states; tests bound it at 1e-12).
  VectorN coriolis_vector(const VectorN& eta, const VectorN& eta_dot) const;

  /// The reference form of C(eta, eta_dot) eta_dot from the Christoffel symbols of M:
  /// M_dot eta_dot - 0.5 d/deta (eta_dot^T M eta_dot), with the exact AutoDiff partials of M.
  /// For tests and diagnostics (about 2x the cost of coriolis_vector()).
  VectorN christoffel_coriolis_vector(const VectorN& eta, const VectorN& eta_dot) const;

  /// G(eta) = dU/deta = sum_k J_v_k^T m_k g e_z (same pass as coriolis_vector()).
  VectorN gravity_vector(const VectorN& eta) const;

  /// 0.5 eta_dot^T M eta_dot.
  double kinetic_energy(const VectorN& eta, const VectorN& eta_dot) const;
  /// U = g sum_k m_k z_k (z of each body's centre of mass).
  double potential_energy(const VectorN& eta) const;

  /// M, C eta_dot + G and the factor of M, in one plain-double pass (the hot path): the bias is
  /// exactly coriolis_vector() + gravity_vector(), M exactly mass_matrix().
  void evaluate(const VectorN& eta, const VectorN& eta_dot, DynamicsTerms* out) const;

 private:
  ModelParams params_;
};

}  // namespace skyarm::dynamics
