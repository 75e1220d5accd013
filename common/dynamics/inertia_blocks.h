#pragma once
/// @file
/// Private to skyarm_dynamics (and its tests): the mass matrix and the potential energy as
/// templates on the scalar, so that one evaluation with Eigen's forward-mode AutoDiff scalar
/// yields M(eta) together with its exact partial derivatives.
///
/// docs/algorithm.md §1 writes, for each rigid body k (airframe, link 1, link 2),
///
///     M(eta) = sum_k ( m_k J_v_k^T J_v_k + J_w_k^T H_k J_w_k )
///     airframe: J_v = [I3 0 0],  J_w = [0 Q 0]
///     link i:   J_v = [I3, S(R_b p_i)^T T, R_b J_p_i],  J_w = R_i^T [0, Q, J_w_i]
///
/// Since T = R_b Q and S(R_b p)^T R_b = R_b S(p)^T, each link's Jacobian factors as
///
///     J_v_i = [I3, R_b F_i Lambda],   F_i = [S(p_i)^T, J_p_i]            (3 x (3+J), body frame)
///     J_w_i = G_i Lambda,             G_i = R_i^T [I3, J_w_i]            (3 x (3+J), link frame)
///     Lambda = blockdiag(Q, I_J)      maps (Phi_dot, q_dot) to (omega_b^b, q_dot)
///
/// so, with r = (phi, theta, psi, q) the rotational coordinates,
///
///     M_tt = (m_b + sum_i m_i) I3
///     M_tr = R_b [S(c)^T Q, sum_i m_i J_p_i],      c = sum_i m_i p_i   (first moment of the arm)
///     M_rr = Lambda^T K(q) Lambda,
///     K(q) = blockdiag(H_b, 0) + sum_i ( m_i F_i^T F_i + G_i^T H_i G_i ).
///
/// This is the same sum of per-body Jacobian products, only grouped so that K depends on q
/// alone and Lambda on (phi, theta) alone; the unit tests compare it entry by entry with the
/// literal per-body formula. The potential is U = g (m_total z + e_z^T R_b c).
///
/// Since 2026-12-15 the hot path (Model::evaluate) uses this file in plain double only: arm_terms
/// (with its per-link kinematics) for M and for the Newton-Euler pass that gives C eta_dot and G
/// (model.cpp, fast_pass). The AutoDiff pass described below (differentiated_blocks) now serves
/// the Christoffel reference, mass_matrix_partials() and the tests.
///
/// Where the coordinates enter (documented because the AutoDiff pass exploits it):
/// - x, y, z never enter M (M_tt is constant; translation does not change any Jacobian).
/// - psi enters M only through M_tr = Rz(psi) B(phi, theta, q), because R_b = Rz(psi) R',
///   Q does not depend on psi, and K does not depend on the attitude. Hence
///   dM_tr/dpsi = S(e_z) M_tr exactly, dM_rr/dpsi = 0: the AutoDiff pass carries derivatives
///   with respect to (phi, theta, q) only and dM/dpsi is obtained from that identity (the
///   tests check it against an AutoDiff pass with psi active).
/// - K, c and sum m_i J_p_i depend on q alone: the AutoDiff pass (model.cpp) computes them with
///   this file's arm_terms on a kNumJoints-wide AutoDiff derivative, keeps the attitude
///   factors in their own 2-lane (phi, theta) dual numbers, and forms the full
///   (2 + kNumJoints)-lane derivative only where the two meet (a product att(phi, theta) *
///   arm(q) has derivative [att' arm, att arm']). Derivatives stay exact; only zero lanes are
///   skipped.
/// - model.cpp builds M_tr's attitude columns as S(w)^T T, w = R_b c, T = R_b Q (the
///   identity R S(c)^T = S(R c)^T R), which needs about half the products of the
///   Rz(psi) R' (S(c)^T Q) grouping below; the tests compare the two entry by entry.
/// - U does not depend on psi (the third row of R_b is [-s(theta), c(theta)s(phi), c(theta)c(phi)]).
///
/// The planar arm is a serial chain of kNumJoints links rotating about the body y axis:
/// link j's absolute angle is a_j = q_1 + .. + q_j, R_j = Ry(a_j), e(a) = Ry(a) e_x =
/// [cos a, 0, -sin a], p_j = sum_{i<j} l_i e(a_i) + (l_j/2) e(a_j), J_w_j has e_y in the
/// columns of joints 1..j. For two joints this is exactly docs/algorithm.md §1.

#include <array>
#include <cmath>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "common/dynamics/model.h"
#include "common/dynamics/types.h"

namespace skyarm::dynamics::detail {

/// Number of rotational coordinates (phi, theta, psi, q1..qJ).
inline constexpr int kRot = 3 + kNumJoints;
/// Coordinates the AutoDiff pass differentiates with respect to: phi, theta, q1..qJ (psi by
/// the rotation identity above; x, y, z do not enter M).
inline constexpr int kAdDirections = 2 + kNumJoints;

using AdVector = Eigen::Matrix<double, kAdDirections, 1>;
using AdScalar = Eigen::AutoDiffScalar<AdVector>;

/// eta index of AutoDiff direction d: phi, theta, then the joints.
constexpr int eta_index_of_direction(int d) { return d < 2 ? kAttitudeIndex + d : kJointIndex + d - 2; }

/// sin and cos computed once (the AutoDiff overloads would each evaluate both); doubles take
/// glibc's sincos (one call for both), the AutoDiff overload libm.
inline void sin_cos(double x, double* s, double* c) { ::sincos(x, s, c); }
template <typename Derivative>
void sin_cos(const Eigen::AutoDiffScalar<Derivative>& x, Eigen::AutoDiffScalar<Derivative>* s,
             Eigen::AutoDiffScalar<Derivative>* c) {
  const double sv = std::sin(x.value());
  const double cv = std::cos(x.value());
  *s = Eigen::AutoDiffScalar<Derivative>(sv, x.derivatives() * cv);
  *c = Eigen::AutoDiffScalar<Derivative>(cv, x.derivatives() * -sv);
}

/// The psi-independent and psi-dependent pieces of M and U at one attitude and arm pose.
template <typename T>
struct InertiaBlocks {
  Eigen::Matrix<T, 3, kRot> coupling;   ///< M_tr: rows x, y, z; columns phi, theta, psi, q
  Eigen::Matrix<T, kRot, kRot> rotational;  ///< M_rr
  T arm_height_moment;                  ///< e_z^T R_b c, so U = g (m_total z + this)
};

/// The arm's part of K, c and sum m_j J_p_j (body frame, q only).
///
/// The arm lies in the body x-z plane, so every p_j and every column of J_p_j has a zero y
/// component and R_j = Ry(a_j) keeps e_y. The per-link terms of K are written out for that
/// structure (same sums as m F^T F + G^T H G, without multiplying known zeros: this is the hot
/// path and every product here is an AutoDiff product):
///
///     m F^T F:  K_ww += m (|p|^2 I - p p^T),  K_wq(y, i) += m (p_z Jx_i - p_x Jz_i),
///               K_qq(i, k) += m (Jx_i Jx_k + Jz_i Jz_k)
///     G^T H G:  K_ww += Ry(a) H Ry(a)^T,  K_wq(y, i) += H_y,  K_qq(i, k) += H_y   (i, k <= j)
template <typename T>
struct ArmTerms {
  // K_ww = [[k_xx, 0, k_xz], [0, k_yy, 0], [k_xz, 0, k_zz]] (airframe's diagonal included).
  T k_xx, k_yy, k_zz, k_xz;
  Eigen::Matrix<T, kNumJoints, 1> k_yq;               ///< K_wq, row y (the other rows are 0)
  Eigen::Matrix<T, kNumJoints, kNumJoints> k_qq;      ///< K_qq, upper triangle
  T c_x, c_z;                                         ///< first moment c = sum m_j p_j (c_y = 0)
  Eigen::Matrix<T, kNumJoints, 1> jm_x, jm_z;         ///< sum m_j J_p_j, rows x and z (y is 0)
  // Per-link kinematics, kept for the Newton-Euler pass of the hot path (model.cpp):
  std::array<T, kNumJoints> link_sin, link_cos;       ///< sin, cos of link j's absolute angle a_j
  std::array<T, kNumJoints> link_px, link_pz;         ///< p_j, body frame (x, z; y is 0)
  /// J_p_j, rows x and z: column i = d p_j / d q_i (zero for i > j).
  std::array<Eigen::Matrix<T, kNumJoints, 1>, kNumJoints> link_jx, link_jz;
};

/// The arm's terms in the body frame: they depend on q only.
template <typename T>
void arm_terms(const ModelParams& p, const Eigen::Matrix<T, kNumJoints, 1>& q, ArmTerms<T>* arm) {
  // Constants enter as plain doubles (AD * double is a scaling, AD * AD a product rule).
  T k_xx(p.airframe_inertia(0)), k_yy(p.airframe_inertia(1)), k_zz(p.airframe_inertia(2)), k_xz(0.0);
  Eigen::Matrix<T, kNumJoints, 1> k_yq = Eigen::Matrix<T, kNumJoints, 1>::Zero();
  Eigen::Matrix<T, kNumJoints, kNumJoints> k_qq = Eigen::Matrix<T, kNumJoints, kNumJoints>::Zero();
  T c_x(0.0), c_z(0.0);
  Eigen::Matrix<T, kNumJoints, 1> jm_x = Eigen::Matrix<T, kNumJoints, 1>::Zero();
  Eigen::Matrix<T, kNumJoints, 1> jm_z = Eigen::Matrix<T, kNumJoints, 1>::Zero();

  T angle(0.0);
  T joint_x(0.0), joint_z(0.0);  // body-frame position of link j's proximal joint
  Eigen::Matrix<T, kNumJoints, 1> joint_jx = Eigen::Matrix<T, kNumJoints, 1>::Zero();  // its d/dq
  Eigen::Matrix<T, kNumJoints, 1> joint_jz = Eigen::Matrix<T, kNumJoints, 1>::Zero();
  #pragma GCC unroll 4
  for (int j = 0; j < kNumJoints; ++j) {
    angle = angle + q(j);
    T sa, ca;
    sin_cos(angle, &sa, &ca);
    const double m = p.link_mass[j];
    const double l = p.link_length[j];
    const Eigen::Vector3d& h = p.link_inertia[j];

    // p_j = joint + (l/2) e(a), e(a) = [cos a, 0, -sin a]; J_p_j = joint' + (l/2) e'(a) on i <= j.
    const T px = joint_x + ca * (0.5 * l);
    const T pz = joint_z - sa * (0.5 * l);
    Eigen::Matrix<T, kNumJoints, 1> jx = joint_jx, jz = joint_jz;
    #pragma GCC unroll 4
    for (int i = 0; i <= j; ++i) {
      jx(i) -= sa * (0.5 * l);
      jz(i) -= ca * (0.5 * l);
    }

    // m F^T F.
    const T mpx = px * m, mpz = pz * m;
    k_xx += mpz * pz;
    k_zz += mpx * px;
    k_yy += mpx * px + mpz * pz;
    k_xz -= mpx * pz;
    #pragma GCC unroll 4
    for (int i = 0; i <= j; ++i) {
      k_yq(i) += mpz * jx(i) - mpx * jz(i);
      #pragma GCC unroll 4
      for (int k = i; k <= j; ++k) k_qq(i, k) += (jx(i) * jx(k) + jz(i) * jz(k)) * m;
    }
    // G^T H G with Ry(a) diag(h) Ry(a)^T = [[h_x c^2 + h_z s^2, 0, (h_z - h_x) c s], [0, h_y, 0], ..].
    const T cc = ca * ca, ss = sa * sa;
    k_xx += cc * h(0) + ss * h(2);
    k_zz += ss * h(0) + cc * h(2);
    k_xz += (ca * sa) * (h(2) - h(0));
    k_yy += h(1);
    #pragma GCC unroll 4
    for (int i = 0; i <= j; ++i) {
      k_yq(i) += h(1);
      #pragma GCC unroll 4
      for (int k = i; k <= j; ++k) k_qq(i, k) += h(1);
    }

    arm->link_sin[j] = sa;
    arm->link_cos[j] = ca;
    arm->link_px[j] = px;
    arm->link_pz[j] = pz;
    arm->link_jx[j] = jx;
    arm->link_jz[j] = jz;

    c_x += mpx;
    c_z += mpz;
    jm_x += jx * m;
    jm_z += jz * m;

    // Next joint: joint + l e(a), its Jacobian + l e'(a) on i <= j.
    joint_x += ca * l;
    joint_z -= sa * l;
    #pragma GCC unroll 4
    for (int i = 0; i <= j; ++i) {
      joint_jx(i) -= sa * l;
      joint_jz(i) -= ca * l;
    }
  }
  arm->k_xx = k_xx;
  arm->k_yy = k_yy;
  arm->k_zz = k_zz;
  arm->k_xz = k_xz;
  arm->k_yq = k_yq;
  arm->k_qq = k_qq;
  arm->c_x = c_x;
  arm->c_z = c_z;
  arm->jm_x = jm_x;
  arm->jm_z = jm_z;
}

/// M_tr, M_rr and e_z^T R_b c from the arm's terms and the sines and cosines of the attitude
/// (the hot path computes them once and shares them with its Newton-Euler pass).
template <typename T, typename Yaw>
void inertia_blocks_from_arm_trig(const ArmTerms<T>& arm, const T& sphi, const T& cphi, const T& sth,
                                  const T& cth, const Yaw& spsi, const Yaw& cpsi, InertiaBlocks<T>* out) {
  const T& k_xx = arm.k_xx;
  const T& k_yy = arm.k_yy;
  const T& k_zz = arm.k_zz;
  const T& k_xz = arm.k_xz;
  const auto& k_yq = arm.k_yq;
  const auto& k_qq = arm.k_qq;
  const T& c_x = arm.c_x;
  const T& c_z = arm.c_z;
  const auto& jm_x = arm.jm_x;
  const auto& jm_z = arm.jm_z;

  const T sphi_cth = sphi * cth, cphi_cth = cphi * cth;

  // Q (omega_b^b = Q Phi_dot), docs/algorithm.md §1, column by column:
  //   Q = [[1, 0, -s(theta)], [0, c(phi), s(phi)c(theta)], [0, -s(phi), c(phi)c(theta)]].
  // M_rr = Lambda^T K Lambda, Lambda = blockdiag(Q, I), written out for the sparsity of K
  // (K_ww = [[A, 0, B], [0, D, 0], [B, 0, E]], K_wq non-zero in row y only):
  const T& A = k_xx;
  const T& B = k_xz;
  const T& D = k_yy;
  const T& E = k_zz;
  const T B_cphi_cth = B * cphi_cth;
  Eigen::Matrix<T, kRot, kRot>& Mr = out->rotational;
  Mr(0, 0) = A;
  Mr(0, 1) = -B * sphi;
  Mr(0, 2) = B_cphi_cth - A * sth;
  Mr(1, 1) = D * (cphi * cphi) + E * (sphi * sphi);
  Mr(1, 2) = (D - E) * (cphi * sphi_cth) + B * (sphi * sth);
  Mr(2, 2) = A * (sth * sth) - 2.0 * (B_cphi_cth * sth) + D * (sphi_cth * sphi_cth) +
             E * (cphi_cth * cphi_cth);
  Mr(1, 0) = Mr(0, 1);
  Mr(2, 0) = Mr(0, 2);
  Mr(2, 1) = Mr(1, 2);
  for (int i = 0; i < kNumJoints; ++i) {
    // (Q^T K_wq)(a, i) = Q(y, a) K_wq(y, i), Q's row y = (0, c(phi), s(phi)c(theta)).
    const T v1 = cphi * k_yq(i), v2 = sphi_cth * k_yq(i);
    Mr(0, 3 + i) = T(0.0);
    Mr(1, 3 + i) = v1;
    Mr(2, 3 + i) = v2;
    Mr(3 + i, 0) = T(0.0);
    Mr(3 + i, 1) = v1;
    Mr(3 + i, 2) = v2;
    for (int k = i; k < kNumJoints; ++k) {
      Mr(3 + i, 3 + k) = k_qq(i, k);
      Mr(3 + k, 3 + i) = k_qq(i, k);
    }
  }

  // M_tr = R_b [S(c)^T Q, sum m_j J_p_j] with S(c)^T = [[0, c_z, 0], [-c_z, 0, c_x], [0, -c_x, 0]]:
  //   S(c)^T Q = [[0, c_z c(phi), c_z s(phi)c(theta)],
  //               [-c_z, -c_x s(phi), c_x c(phi)c(theta) + c_z s(theta)],
  //               [0, -c_x c(phi), -c_x s(phi)c(theta)]].
  Eigen::Matrix<T, 3, kRot> body_coupling;
  body_coupling(0, 0) = T(0.0);
  body_coupling(0, 1) = c_z * cphi;
  body_coupling(0, 2) = c_z * sphi_cth;
  body_coupling(1, 0) = -c_z;
  body_coupling(1, 1) = -c_x * sphi;
  body_coupling(1, 2) = c_x * cphi_cth + c_z * sth;
  body_coupling(2, 0) = T(0.0);
  body_coupling(2, 1) = -c_x * cphi;
  body_coupling(2, 2) = -c_x * sphi_cth;
  body_coupling.row(0).template tail<kNumJoints>() = jm_x.transpose();
  body_coupling.row(1).template tail<kNumJoints>().setZero();
  body_coupling.row(2).template tail<kNumJoints>() = jm_z.transpose();

  // R_b = Rz(psi) R', R' = Ry(theta) Rx(phi); M_tr = Rz(psi) (R' body_coupling).
  //   R' = [[c(theta), s(theta)s(phi), s(theta)c(phi)], [0, c(phi), -s(phi)],
  //         [-s(theta), s(phi)c(theta), c(phi)c(theta)]].
  const T sth_sphi = sth * sphi, sth_cphi = sth * cphi;
  Eigen::Matrix<T, 3, kRot> tilted;
  for (int c = 0; c < kRot; ++c) {
    const T& b0 = body_coupling(0, c);
    const T& b1 = body_coupling(1, c);
    const T& b2 = body_coupling(2, c);
    tilted(0, c) = cth * b0 + sth_sphi * b1 + sth_cphi * b2;
    tilted(1, c) = cphi * b1 - sphi * b2;
    tilted(2, c) = sphi_cth * b1 + cphi_cth * b2 - sth * b0;
  }
  for (int c = 0; c < kRot; ++c) {
    out->coupling(0, c) = tilted(0, c) * cpsi - tilted(1, c) * spsi;
    out->coupling(1, c) = tilted(0, c) * spsi + tilted(1, c) * cpsi;
  }
  out->coupling.row(2) = tilted.row(2);

  // e_z^T R_b c = -s(theta) c_x + c(theta) c(phi) c_z  (c_y = 0).
  out->arm_height_moment = cphi_cth * c_z - sth * c_x;
}

/// M_tr, M_rr and e_z^T R_b c from the arm's terms and the attitude.
template <typename T, typename Yaw>
void inertia_blocks_from_arm(const ArmTerms<T>& arm, const T& phi, const T& theta, const Yaw& psi,
                             InertiaBlocks<T>* out) {
  T sphi, cphi, sth, cth;
  Yaw spsi, cpsi;
  sin_cos(phi, &sphi, &cphi);
  sin_cos(theta, &sth, &cth);
  sin_cos(psi, &spsi, &cpsi);
  inertia_blocks_from_arm_trig(arm, sphi, cphi, sth, cth, spsi, cpsi, out);
}

/// M_tr, M_rr and e_z^T R_b c at (phi, theta, psi, q), for any scalar type T. psi has its own
/// type `Yaw` so that the hot path can pass it as a plain double.
template <typename T, typename Yaw>
void inertia_blocks(const ModelParams& p, const T& phi, const T& theta, const Yaw& psi,
                    const Eigen::Matrix<T, kNumJoints, 1>& q, InertiaBlocks<T>* out) {
  ArmTerms<T> arm;
  arm_terms(p, q, &arm);
  inertia_blocks_from_arm(arm, phi, theta, psi, out);
}

/// Total mass m_b + sum m_i.
inline double total_mass(const ModelParams& p) {
  double m = p.airframe_mass;
  for (double mi : p.link_mass) m += mi;
  return m;
}

}  // namespace skyarm::dynamics::detail
