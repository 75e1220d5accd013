#include "common/dynamics/model.h"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "common/dynamics/inertia_blocks.h"
#include "common/dynamics/validation_error.h"

namespace skyarm::dynamics {

namespace {

using detail::AdScalar;
using detail::AdVector;
using detail::InertiaBlocks;
using detail::kAdDirections;
using detail::kRot;

/// Shortest decimal form that reads back to the same double ("-0.5", "1e-09", "nan", "inf").
std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

[[noreturn]] void fail(const std::string& key, double value, const std::string& rule) {
  throw ValidationError(key, format_number(value), rule);
}

void require_finite(const std::string& key, double value) {
  if (!std::isfinite(value)) fail(key, value, "must be finite");
}
void require_positive(const std::string& key, double value) {
  require_finite(key, value);
  if (!(value > 0.0)) fail(key, value, "must be > 0");
}
void require_non_negative(const std::string& key, double value) {
  require_finite(key, value);
  if (!(value >= 0.0)) fail(key, value, "must be >= 0");
}

std::string indexed(const char* key, int i) { return std::string(key) + "[" + std::to_string(i) + "]"; }
std::string indexed(const char* key, int i, int j) { return indexed(key, i) + "[" + std::to_string(j) + "]"; }

/// AutoDiff over the joints only: the arm's terms depend on q alone, so they are computed
/// with a derivative vector of size kNumJoints.
using ArmAdScalar = Eigen::AutoDiffScalar<Eigen::Matrix<double, kNumJoints, 1>>;

/// A forward-mode dual number with N derivative lanes, for the attitude half of the AutoDiff
/// pass. The hot path keeps factors that depend on (phi, theta) only (Att) and on q only (Arm)
/// in their own 2-lane types and forms the full (phi, theta, q) derivative only where the two
/// meet: a product att * arm has derivative [att' arm, att arm'] with no additions, where the
/// full-width product rule would spend half its work on known-zero lanes. The arithmetic per
/// lane is the product rule; only zero lanes are skipped, so derivatives stay exact.
template <int N>
struct Dual {
  double v;
  double d[N];
};
using Att = Dual<2>;
using Arm = Dual<kNumJoints>;
using Full = Dual<kAdDirections>;
static_assert(kAdDirections == 2 + kNumJoints, "AutoDiff directions are (phi, theta, q)");

template <int N>
inline Dual<N> operator*(const Dual<N>& a, const Dual<N>& b) {
  Dual<N> r;
  r.v = a.v * b.v;
  for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k];
  return r;
}
template <int N>
inline Dual<N> operator*(const Dual<N>& a, double s) {
  Dual<N> r;
  r.v = a.v * s;
  for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * s;
  return r;
}
template <int N>
inline Dual<N> operator+(const Dual<N>& a, const Dual<N>& b) {
  Dual<N> r;
  r.v = a.v + b.v;
  for (int k = 0; k < N; ++k) r.d[k] = a.d[k] + b.d[k];
  return r;
}
template <int N>
inline Dual<N> operator-(const Dual<N>& a, const Dual<N>& b) {
  Dual<N> r;
  r.v = a.v - b.v;
  for (int k = 0; k < N; ++k) r.d[k] = a.d[k] - b.d[k];
  return r;
}
template <int N>
inline Dual<N> operator-(const Dual<N>& a) {
  Dual<N> r;
  r.v = -a.v;
  for (int k = 0; k < N; ++k) r.d[k] = -a.d[k];
  return r;
}

/// att(phi, theta) * arm(q), full width.
inline Full mix(const Att& a, const Arm& b) {
  Full r;
  r.v = a.v * b.v;
  r.d[0] = a.d[0] * b.v;
  r.d[1] = a.d[1] * b.v;
  for (int k = 0; k < kNumJoints; ++k) r.d[2 + k] = a.v * b.d[k];
  return r;
}
/// att(phi, theta) * full(phi, theta, q).
inline Full operator*(const Att& a, const Full& b) {
  Full r;
  r.v = a.v * b.v;
  r.d[0] = a.d[0] * b.v + a.v * b.d[0];
  r.d[1] = a.d[1] * b.v + a.v * b.d[1];
  for (int k = 0; k < kNumJoints; ++k) r.d[2 + k] = a.v * b.d[2 + k];
  return r;
}
inline Full widen(const Arm& b) {
  Full r;
  r.v = b.v;
  r.d[0] = 0.0;
  r.d[1] = 0.0;
  for (int k = 0; k < kNumJoints; ++k) r.d[2 + k] = b.d[k];
  return r;
}
inline Full zero_full() {
  Full r;
  r.v = 0.0;
  for (int k = 0; k < kAdDirections; ++k) r.d[k] = 0.0;
  return r;
}
inline AdScalar to_ad(const Full& x) {
  AdVector d;
  for (int k = 0; k < kAdDirections; ++k) d(k) = x.d[k];
  return AdScalar(x.v, d);
}

inline Arm arm_dual(const ArmAdScalar& x) {
  Arm r;
  r.v = x.value();
  for (int k = 0; k < kNumJoints; ++k) r.d[k] = x.derivatives()(k);
  return r;
}

/// The AutoDiff pass (the hot path): blocks of M and the arm's height moment, with derivatives
/// with respect to (phi, theta, q1..qJ); psi enters as a plain double (see inertia_blocks.h).
/// M_rr and the height moment are detail::inertia_blocks_from_arm's formulas term by term on
/// the split dual types above; M_tr uses the cheaper grouping documented below. The unit tests
/// compare every entry, value and derivative, with the generic template.

void differentiated_blocks(const ModelParams& p, const VectorN& eta, InertiaBlocks<AdScalar>* out) {
  // The arm's terms: q only, kNumJoints lanes (Eigen's AutoDiff on the generic template).
  Eigen::Matrix<ArmAdScalar, kNumJoints, 1> q;
  for (int j = 0; j < kNumJoints; ++j) q(j) = ArmAdScalar(eta(kJointIndex + j), kNumJoints, j);
  detail::ArmTerms<ArmAdScalar> arm_q;
  detail::arm_terms(p, q, &arm_q);
  const Arm A = arm_dual(arm_q.k_xx), B = arm_dual(arm_q.k_xz), D = arm_dual(arm_q.k_yy),
            E = arm_dual(arm_q.k_zz), c_x = arm_dual(arm_q.c_x), c_z = arm_dual(arm_q.c_z);

  // Trig once per angle; lanes (phi, theta).
  const double phi = eta(kAttitudeIndex), theta = eta(kAttitudeIndex + 1), psi = eta(kAttitudeIndex + 2);
  double sp, cp, st, ct, sy, cy;
  detail::sin_cos(phi, &sp, &cp);
  detail::sin_cos(theta, &st, &ct);
  detail::sin_cos(psi, &sy, &cy);
  const Att sphi{sp, {cp, 0.0}}, cphi{cp, {-sp, 0.0}};
  const Att sth{st, {0.0, ct}}, cth{ct, {0.0, -st}};
  const Att sphi_cth = sphi * cth, cphi_cth = cphi * cth;

  // M_rr = Lambda^T K Lambda (inertia_blocks.h, same grouping of the terms).
  Full Mr[kRot][kRot];
  const Full B_cphi_cth = mix(cphi_cth, B);
  Mr[0][0] = widen(A);
  Mr[0][1] = -mix(sphi, B);
  Mr[0][2] = B_cphi_cth - mix(sth, A);
  Mr[1][1] = mix(cphi * cphi, D) + mix(sphi * sphi, E);
  const Arm D_minus_E = D - E;
  Mr[1][2] = mix(cphi * sphi_cth, D_minus_E) + mix(sphi * sth, B);
  Mr[2][2] = mix(sth * sth, A) - sth * B_cphi_cth * 2.0 + mix(sphi_cth * sphi_cth, D) +
             mix(cphi_cth * cphi_cth, E);
  for (int i = 0; i < kNumJoints; ++i) {
    const Arm k_yq = arm_dual(arm_q.k_yq(i));
    Mr[0][3 + i] = zero_full();
    Mr[1][3 + i] = mix(cphi, k_yq);
    Mr[2][3 + i] = mix(sphi_cth, k_yq);
    for (int k = i; k < kNumJoints; ++k) Mr[3 + i][3 + k] = widen(arm_dual(arm_q.k_qq(i, k)));
  }
  for (int a = 0; a < kRot; ++a) {
    for (int c = a; c < kRot; ++c) {
      out->rotational(a, c) = to_ad(Mr[a][c]);
      if (c != a) out->rotational(c, a) = out->rotational(a, c);
    }
  }

  // M_tr = R_b [S(c)^T Q, sum m_j J_p_j]. With R S(c)^T = S(R c)^T R and T = R_b Q this is
  //   M_tr(:, Phi) = S(w)^T T = [t_phi x w, t_theta x w, e_z x w],  w = R_b c,
  //   M_tr(:, q_j) = R_b (sum m_j J_p_j),
  // the columns of T (ZYX) being t_phi = R_b e_x = (c(psi)c(theta), s(psi)c(theta), -s(theta)),
  // t_theta = (-s(psi), c(psi), 0), t_psi = e_z. The same matrix as inertia_blocks_from_arm's
  // Rz(psi) R' [S(c)^T Q, ..] (the tests compare them), at about half the products.
  // Columns x and z of R_b (the body-frame arm terms have no y component):
  const Att ex[3] = {cth * cy, cth * sy, -sth};
  const Att sth_cphi = sth * cphi;
  const Att ez[3] = {sth_cphi * cy + sphi * sy, sth_cphi * sy - sphi * cy, cphi_cth};
  const Full w[3] = {mix(ex[0], c_x) + mix(ez[0], c_z), mix(ex[1], c_x) + mix(ez[1], c_z),
                     mix(ex[2], c_x) + mix(ez[2], c_z)};
  const Full col_phi[3] = {ex[1] * w[2] - ex[2] * w[1], ex[2] * w[0] - ex[0] * w[2],
                           ex[0] * w[1] - ex[1] * w[0]};
  const Full col_theta[3] = {w[2] * cy, w[2] * sy, -(w[1] * sy) - w[0] * cy};
  for (int r = 0; r < 3; ++r) {
    out->coupling(r, 0) = to_ad(col_phi[r]);
    out->coupling(r, 1) = to_ad(col_theta[r]);
  }
  out->coupling(0, 2) = to_ad(-w[1]);
  out->coupling(1, 2) = to_ad(w[0]);
  out->coupling(2, 2) = to_ad(zero_full());
  for (int i = 0; i < kNumJoints; ++i) {
    const Arm jm_x = arm_dual(arm_q.jm_x(i)), jm_z = arm_dual(arm_q.jm_z(i));
    for (int r = 0; r < 3; ++r) out->coupling(r, 3 + i) = to_ad(mix(ex[r], jm_x) + mix(ez[r], jm_z));
  }

  // e_z^T R_b c = w_z.
  out->arm_height_moment = to_ad(w[2]);
}

template <typename T>
double value_of(const T& x) {
  if constexpr (std::is_same_v<T, double>) {
    return x;
  } else {
    return x.value();
  }
}

/// M from its blocks: [[m_total I3, M_tr], [M_tr^T, M_rr]].
template <typename T>
void assemble_mass(double total_mass, const InertiaBlocks<T>& b, MatrixN* mass) {
  mass->topLeftCorner<3, 3>() = total_mass * Eigen::Matrix3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < kRot; ++c) {
      const double v = value_of(b.coupling(r, c));
      (*mass)(r, 3 + c) = v;
      (*mass)(3 + c, r) = v;
    }
  }
  for (int a = 0; a < kRot; ++a) {
    for (int c = 0; c < kRot; ++c) (*mass)(3 + a, 3 + c) = value_of(b.rotational(a, c));
  }
}

/// The plain-double pass of the hot path, one set of sines and cosines for everything:
/// M(eta) from the block formulas of inertia_blocks.h (values only), and C(eta, eta_dot) eta_dot
/// and G(eta) by a Newton-Euler pass over the three bodies (Kane's form of the Euler-Lagrange
/// equations): with J_v_k, J_w_k the per-body Jacobians of model.h,
///
///     C eta_dot = sum_k J_v_k^T m_k a_k + J_w_k^T (H_k alpha_k + w_k x H_k w_k),
///     G         = sum_k J_v_k^T m_k g e_z,
///
/// where a_k = J_v_dot_k eta_dot and alpha_k = J_w_dot_k eta_dot are the velocity-product
/// ("bias") accelerations, i.e. the body accelerations at this (eta, eta_dot) with eta_ddot = 0.
/// This is the same vector as the Christoffel form M_dot eta_dot - 0.5 d/deta (eta_dot^T M
/// eta_dot) (C eta_dot is unique even though C is not); the tests compare the two on random
/// states. It is exact (no finite differences) and needs no derivative of M at all.
///
/// Everything is in the airframe's body frame: omega = Q Phi_dot, omega_dot = Q_dot Phi_dot
/// (bias), p_j, J_p_j the link's centre of mass and its Jacobian (arm_terms), a_j = q_1 + .. + q_j,
///
///     b_j     = omega_dot x p_j + omega x (omega x p_j) + 2 omega x p_dot_j + p_ddot_j
///               p_dot_j = J_p_j q_dot,  p_ddot_j = -sum_(i<j) l_i a_dot_i^2 e(a_i) - (l_j/2) a_dot_j^2 e(a_j)
///     tau_j   = I_j (omega_dot + a_dot_j omega x e_y) + W_j x I_j W_j,  W_j = omega + a_dot_j e_y,
///               I_j = Ry(a_j) H_j Ry(a_j)^T
///     tau_b   = H_b omega_dot + omega x H_b omega
///     f_omega = tau_b + sum_j (tau_j + p_j x m_j b_j),  f_q(i) = sum_(j>=i) (J_p_j(:, i) . m_j b_j + e_y . tau_j)
///     C eta_dot = [R_b sum_j m_j b_j ; Q^T f_omega ; f_q]
///
/// and G = [m_total g e_z ; Q^T (c x g_b) ; (sum_j m_j J_p_j)^T g_b] with g_b = R_b^T g e_z and
/// c = sum_j m_j p_j. Any output pointer may be null (not computed); `eta_dot` may be null when
/// `coriolis` is.
/// a x b (Eigen's cross() lives in the Geometry module; this is the plain formula).
inline Eigen::Vector3d cross(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::Vector3d(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0));
}

void fast_pass(const ModelParams& p, const VectorN& eta, const VectorN* eta_dot, MatrixN* mass,
               VectorN* coriolis, VectorN* gravity) {
  const Eigen::Matrix<double, kNumJoints, 1> q = eta.tail<kNumJoints>();
  detail::ArmTerms<double> arm;
  detail::arm_terms(p, q, &arm);
  double sp, cp, st, ct, sy, cy;
  detail::sin_cos(eta(kAttitudeIndex), &sp, &cp);
  detail::sin_cos(eta(kAttitudeIndex + 1), &st, &ct);
  detail::sin_cos(eta(kAttitudeIndex + 2), &sy, &cy);
  const double sp_ct = sp * ct, cp_ct = cp * ct;
  // Columns x and z of R_b = Rz(psi) Ry(theta) Rx(phi).
  const double st_cp = st * cp, st_sp = st * sp;
  const double ex0 = cy * ct, ex1 = sy * ct, ex2 = -st;
  const double ez0 = st_cp * cy + sp * sy, ez1 = st_cp * sy - sp * cy, ez2 = cp_ct;
  if (mass != nullptr) {
    // inertia_blocks_from_arm's M_rr, term by term, and M_tr in the grouping S(w)^T T,
    // w = R_b c, that differentiated_blocks documents (the tests compare both with the literal
    // per-body sum).
    MatrixN& M = *mass;
    const double m_total = detail::total_mass(p);
    M.topLeftCorner<3, 3>() = m_total * Eigen::Matrix3d::Identity();
    const double A = arm.k_xx, B = arm.k_xz, D = arm.k_yy, E = arm.k_zz;
    const double B_cp_ct = B * cp_ct;
    double Mr[kRot][kRot];
    Mr[0][0] = A;
    Mr[0][1] = -(B * sp);
    Mr[0][2] = B_cp_ct - A * st;
    Mr[1][1] = D * (cp * cp) + E * (sp * sp);
    Mr[1][2] = (D - E) * (cp * sp_ct) + B * (sp * st);
    Mr[2][2] = A * (st * st) - 2.0 * (B_cp_ct * st) + D * (sp_ct * sp_ct) + E * (cp_ct * cp_ct);
    for (int i = 0; i < kNumJoints; ++i) {
      Mr[0][3 + i] = 0.0;
      Mr[1][3 + i] = cp * arm.k_yq(i);
      Mr[2][3 + i] = sp_ct * arm.k_yq(i);
      for (int k = i; k < kNumJoints; ++k) Mr[3 + i][3 + k] = arm.k_qq(i, k);
    }
    for (int a = 0; a < kRot; ++a) {
      M(3 + a, 3 + a) = Mr[a][a];
      for (int c = a + 1; c < kRot; ++c) {
        M(3 + a, 3 + c) = Mr[a][c];
        M(3 + c, 3 + a) = Mr[a][c];
      }
    }
    const double w0 = ex0 * arm.c_x + ez0 * arm.c_z, w1 = ex1 * arm.c_x + ez1 * arm.c_z,
                 w2 = ex2 * arm.c_x + ez2 * arm.c_z;
    double Mt[3][kRot];
    Mt[0][0] = ex1 * w2 - ex2 * w1;  // t_phi x w, t_phi = R_b e_x
    Mt[1][0] = ex2 * w0 - ex0 * w2;
    Mt[2][0] = ex0 * w1 - ex1 * w0;
    Mt[0][1] = w2 * cy;  // t_theta x w, t_theta = (-s(psi), c(psi), 0)
    Mt[1][1] = w2 * sy;
    Mt[2][1] = -(w1 * sy) - w0 * cy;
    Mt[0][2] = -w1;  // e_z x w
    Mt[1][2] = w0;
    Mt[2][2] = 0.0;
    for (int i = 0; i < kNumJoints; ++i) {
      Mt[0][3 + i] = ex0 * arm.jm_x(i) + ez0 * arm.jm_z(i);
      Mt[1][3 + i] = ex1 * arm.jm_x(i) + ez1 * arm.jm_z(i);
      Mt[2][3 + i] = ex2 * arm.jm_x(i) + ez2 * arm.jm_z(i);
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < kRot; ++c) {
        M(r, 3 + c) = Mt[r][c];
        M(3 + c, r) = Mt[r][c];
      }
    }
  }
  // Q^T v for a body-frame vector v (Q's rows: (1, 0, -st), (0, cp, sp ct), (0, -sp, cp ct)).
  auto q_transpose = [&](const Eigen::Vector3d& v, VectorN* out) {
    (*out)(kAttitudeIndex) = v(0);
    (*out)(kAttitudeIndex + 1) = cp * v(1) - sp * v(2);
    (*out)(kAttitudeIndex + 2) = -st * v(0) + sp_ct * v(1) + cp_ct * v(2);
  };
  if (gravity != nullptr) {
    // g_b = R_b^T g e_z = g (third row of R_b).
    const Eigen::Vector3d g_b = p.gravity * Eigen::Vector3d(-st, sp_ct, cp_ct);
    const Eigen::Vector3d c(arm.c_x, 0.0, arm.c_z);
    gravity->setZero();
    (*gravity)(2) = p.gravity * detail::total_mass(p);
    q_transpose(cross(c, g_b), gravity);
    for (int i = 0; i < kNumJoints; ++i) (*gravity)(kJointIndex + i) = arm.jm_x(i) * g_b(0) + arm.jm_z(i) * g_b(2);
  }
  if (coriolis == nullptr) return;

  const VectorN& v = *eta_dot;
  const double phi_d = v(kAttitudeIndex), theta_d = v(kAttitudeIndex + 1), psi_d = v(kAttitudeIndex + 2);
  const Eigen::Vector3d omega(phi_d - st * psi_d, cp * theta_d + sp_ct * psi_d, -sp * theta_d + cp_ct * psi_d);
  // Q_dot Phi_dot.
  const Eigen::Vector3d omega_dot(-ct * theta_d * psi_d,
                                  -sp * phi_d * theta_d + (cp_ct * phi_d - sp * st * theta_d) * psi_d,
                                  -cp * phi_d * theta_d - (sp_ct * phi_d + cp * st * theta_d) * psi_d);
  const Eigen::Vector3d& H_b = p.airframe_inertia;
  Eigen::Vector3d f_omega = H_b.cwiseProduct(omega_dot) + cross(omega, H_b.cwiseProduct(omega));
  Eigen::Vector3d f_trans = Eigen::Vector3d::Zero();
  double f_q[kNumJoints] = {};

  // The arm lies in the body x-z plane: p_j, p_dot_j, p_ddot_j and e(a_j) have no y component,
  // and the link inertia in the body frame is [[i_xx, 0, i_xz], [0, h_y, 0], [i_xz, 0, i_zz]].
  // The products below are the formulas above with those zeros left out (without -ffast-math
  // the compiler must multiply by a literal 0.0).
  const double wx = omega(0), wy = omega(1), wz = omega(2);
  const double dx = omega_dot(0), dy = omega_dot(1), dz = omega_dot(2);
  double angle_rate = 0.0;                  // a_dot_j
  double joint_ax = 0.0, joint_az = 0.0;    // p_ddot of link j's proximal joint (x, z)
  for (int j = 0; j < kNumJoints; ++j) {
    angle_rate += v(kJointIndex + j);
    const double l = p.link_length[j];
    const double m = p.link_mass[j];
    const double sa = arm.link_sin[j], ca = arm.link_cos[j];  // e(a_j) = (ca, 0, -sa)
    const double rate_sq = angle_rate * angle_rate;

    const double px = arm.link_px[j], pz = arm.link_pz[j];
    double pdx = 0.0, pdz = 0.0;
    for (int i = 0; i <= j; ++i) {
      pdx += arm.link_jx[j](i) * v(kJointIndex + i);
      pdz += arm.link_jz[j](i) * v(kJointIndex + i);
    }
    const double half = 0.5 * l * rate_sq;
    const double pddx = joint_ax - half * ca, pddz = joint_az + half * sa;
    joint_ax -= (l * rate_sq) * ca;
    joint_az += (l * rate_sq) * sa;

    // u = omega x p; b = omega_dot x p + omega x u + 2 omega x p_dot + p_ddot.
    const double u0 = wy * pz, u1 = wz * px - wx * pz, u2 = -wy * px;
    const double b0 = dy * pz + (wy * u2 - wz * u1) + 2.0 * (wy * pdz) + pddx;
    const double b1 = (dz * px - dx * pz) + (wz * u0 - wx * u2) + 2.0 * (wz * pdx - wx * pdz);
    const double b2 = -dy * px + (wx * u1 - wy * u0) + 2.0 * (-wy * pdx) + pddz;
    const double F0 = m * b0, F1 = m * b1, F2 = m * b2;

    // Link inertia in the body frame: Ry(a) diag(h) Ry(a)^T.
    const Eigen::Vector3d& h = p.link_inertia[j];
    const double cc = ca * ca, ss = sa * sa;
    const double i_xx = h(0) * cc + h(2) * ss;
    const double i_zz = h(0) * ss + h(2) * cc;
    const double i_xz = (h(2) - h(0)) * (ca * sa);
    // alpha_j = omega_dot + a_dot_j omega x e_y, omega x e_y = (-omega_z, 0, omega_x);
    // W_j = omega + a_dot_j e_y; tau = I alpha + W x I W.
    const double al0 = dx - angle_rate * wz, al1 = dy, al2 = dz + angle_rate * wx;
    const double W0 = wx, W1 = wy + angle_rate, W2 = wz;
    const double IW0 = i_xx * W0 + i_xz * W2, IW1 = h(1) * W1, IW2 = i_xz * W0 + i_zz * W2;
    const double t0 = (i_xx * al0 + i_xz * al2) + (W1 * IW2 - W2 * IW1);
    const double t1 = h(1) * al1 + (W2 * IW0 - W0 * IW2);
    const double t2 = (i_xz * al0 + i_zz * al2) + (W0 * IW1 - W1 * IW0);

    f_trans(0) += F0;
    f_trans(1) += F1;
    f_trans(2) += F2;
    // tau + p x F, p x F = (-p_z F_y, p_z F_x - p_x F_z, p_x F_y).
    f_omega(0) += t0 - pz * F1;
    f_omega(1) += t1 + (pz * F0 - px * F2);
    f_omega(2) += t2 + px * F1;
    for (int i = 0; i <= j; ++i) f_q[i] += arm.link_jx[j](i) * F0 + arm.link_jz[j](i) * F2 + t1;
  }
  // R_b f_trans, R_b = [e_x-column, e_y-column, e_z-column].
  const double ey0 = cy * st_sp - sy * cp, ey1 = sy * st_sp + cy * cp, ey2 = sp_ct;
  (*coriolis)(0) = ex0 * f_trans(0) + ey0 * f_trans(1) + ez0 * f_trans(2);
  (*coriolis)(1) = ex1 * f_trans(0) + ey1 * f_trans(1) + ez1 * f_trans(2);
  (*coriolis)(2) = ex2 * f_trans(0) + ey2 * f_trans(1) + ez2 * f_trans(2);
  q_transpose(f_omega, coriolis);
  for (int i = 0; i < kNumJoints; ++i) (*coriolis)(kJointIndex + i) = f_q[i];
}

/// dM_tr/dpsi = S(e_z) M_tr (M_tr = Rz(psi) B): rows (-row_y, row_x, 0).
Eigen::Matrix<double, 3, kRot> coupling_yaw_partial(const Eigen::Matrix<double, 3, kRot>& coupling) {
  Eigen::Matrix<double, 3, kRot> d;
  d.row(0) = -coupling.row(1);
  d.row(1) = coupling.row(0);
  d.row(2).setZero();
  return d;
}

/// C(eta, eta_dot) eta_dot = M_dot eta_dot - 0.5 d/deta (eta_dot^T M eta_dot), from the
/// AutoDiff blocks, touching each independent entry of dM once:
///   M_dot_ab = sum_i dM_ab/deta_i eta_dot_i,
///   (grad)_i = sum_ab dM_ab/deta_i eta_dot_a eta_dot_b  (symmetric entries counted twice).
/// Written as fixed-size scalar loops (hot path): Eigen's products at these odd sizes take its
/// general, runtime-sized kernel.
void coriolis_from_blocks(const InertiaBlocks<AdScalar>& b, const VectorN& eta_dot, VectorN* out) {
  double v_t[3];
  double v_r[kRot];
  for (int r = 0; r < 3; ++r) v_t[r] = eta_dot(r);
  for (int c = 0; c < kRot; ++c) v_r[c] = eta_dot(3 + c);
  const double psi_dot = eta_dot(kAttitudeIndex + 2);
  AdVector rates;  // eta_dot along the AutoDiff directions
  for (int k = 0; k < kAdDirections; ++k) rates(k) = eta_dot(detail::eta_index_of_direction(k));

  // Per entry, the lane operations stay Eigen's (packet) vector ops.
  AdVector grad = AdVector::Zero();
  double grad_psi = 0.0;
  double mdot_tr[3][kRot];
  double mdot_rr[kRot][kRot];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < kRot; ++c) {
      const AdVector& d = b.coupling(r, c).derivatives();
      // dM_tr/dpsi = S(e_z) M_tr: rows (-row_y, row_x, 0).
      const double d_psi = r == 0 ? -b.coupling(1, c).value() : (r == 1 ? b.coupling(0, c).value() : 0.0);
      mdot_tr[r][c] = d.dot(rates) + d_psi * psi_dot;
      const double w = 2.0 * v_t[r] * v_r[c];
      grad += w * d;
      grad_psi += w * d_psi;
    }
  }
  for (int a = 0; a < kRot; ++a) {
    for (int c = a; c < kRot; ++c) {
      const AdVector& d = b.rotational(a, c).derivatives();
      const double m = d.dot(rates);
      mdot_rr[a][c] = m;
      mdot_rr[c][a] = m;
      grad += ((a == c ? 1.0 : 2.0) * v_r[a] * v_r[c]) * d;
    }
  }
  for (int r = 0; r < 3; ++r) {
    double s = 0.0;
    for (int c = 0; c < kRot; ++c) s += mdot_tr[r][c] * v_r[c];
    (*out)(r) = s;
  }
  for (int c = 0; c < kRot; ++c) {
    double s = 0.0;
    for (int r = 0; r < 3; ++r) s += mdot_tr[r][c] * v_t[r];
    for (int a = 0; a < kRot; ++a) s += mdot_rr[c][a] * v_r[a];
    (*out)(3 + c) = s;
  }
  for (int k = 0; k < kAdDirections; ++k) (*out)(detail::eta_index_of_direction(k)) -= 0.5 * grad(k);
  (*out)(kAttitudeIndex + 2) -= 0.5 * grad_psi;
}

}  // namespace

void ModelParams::validate() const {
  require_non_negative("model.gravity", gravity);
  require_positive("model.airframe_mass", airframe_mass);
  for (int a = 0; a < 3; ++a) require_positive(indexed("model.airframe_inertia", a), airframe_inertia(a));
  for (int j = 0; j < kNumJoints; ++j) {
    require_positive(indexed("model.link_mass", j), link_mass[j]);
    require_positive(indexed("model.link_length", j), link_length[j]);
    for (int a = 0; a < 3; ++a)
      require_non_negative(indexed("model.link_inertia", j, a), link_inertia[j](a));
  }
}

ModelParams ModelParams::scaled(double mass_scale, double inertia_scale) const {
  require_positive("mass_scale", mass_scale);
  require_positive("inertia_scale", inertia_scale);
  ModelParams out = *this;
  out.airframe_mass *= mass_scale;
  out.airframe_inertia *= inertia_scale;
  for (int j = 0; j < kNumJoints; ++j) {
    out.link_mass[j] *= mass_scale;
    out.link_inertia[j] *= inertia_scale;
  }
  return out;
}

Model::Model(const ModelParams& params) : params_(params) { params_.validate(); }

MatrixN Model::mass_matrix(const VectorN& eta) const {
  MatrixN M;
  fast_pass(params_, eta, nullptr, &M, nullptr, nullptr);
  return M;
}

std::array<MatrixN, kDof> Model::mass_matrix_partials(const VectorN& eta) const {
  InertiaBlocks<AdScalar> b;
  differentiated_blocks(params_, eta, &b);
  std::array<MatrixN, kDof> partials;
  for (MatrixN& P : partials) P.setZero();
  for (int k = 0; k < kAdDirections; ++k) {
    MatrixN& P = partials[detail::eta_index_of_direction(k)];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < kRot; ++c) {
        P(r, 3 + c) = b.coupling(r, c).derivatives()(k);
        P(3 + c, r) = P(r, 3 + c);
      }
    }
    for (int a = 0; a < kRot; ++a)
      for (int c = 0; c < kRot; ++c) P(3 + a, 3 + c) = b.rotational(a, c).derivatives()(k);
  }
  Eigen::Matrix<double, 3, kRot> coupling_value;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < kRot; ++c) coupling_value(r, c) = b.coupling(r, c).value();
  MatrixN& P_psi = partials[kAttitudeIndex + 2];
  P_psi.topRightCorner<3, kRot>() = coupling_yaw_partial(coupling_value);
  P_psi.bottomLeftCorner<kRot, 3>() = P_psi.topRightCorner<3, kRot>().transpose();
  return partials;
}

MatrixN Model::coriolis_matrix(const VectorN& eta, const VectorN& eta_dot) const {
  // C_kj = 0.5 (M_dot_kj + V_j(k) - V_k(j)),  V_i = (dM/deta_i) eta_dot.
  const std::array<MatrixN, kDof> partials = mass_matrix_partials(eta);
  MatrixN M_dot = MatrixN::Zero();
  MatrixN V;
  for (int i = 0; i < kDof; ++i) {
    M_dot += eta_dot(i) * partials[i];
    V.col(i) = partials[i] * eta_dot;
  }
  return 0.5 * (M_dot + V - V.transpose());
}

VectorN Model::coriolis_vector(const VectorN& eta, const VectorN& eta_dot) const {
  VectorN out;
  fast_pass(params_, eta, &eta_dot, nullptr, &out, nullptr);
  return out;
}

VectorN Model::christoffel_coriolis_vector(const VectorN& eta, const VectorN& eta_dot) const {
  InertiaBlocks<AdScalar> b;
  differentiated_blocks(params_, eta, &b);
  VectorN out;
  coriolis_from_blocks(b, eta_dot, &out);
  return out;
}

VectorN Model::gravity_vector(const VectorN& eta) const {
  VectorN G;
  fast_pass(params_, eta, nullptr, nullptr, nullptr, &G);
  return G;
}

double Model::kinetic_energy(const VectorN& eta, const VectorN& eta_dot) const {
  return 0.5 * eta_dot.dot(mass_matrix(eta) * eta_dot);
}

double Model::potential_energy(const VectorN& eta) const {
  InertiaBlocks<double> b;
  const Eigen::Matrix<double, kNumJoints, 1> q = eta.tail<kNumJoints>();
  detail::inertia_blocks(params_, eta(kAttitudeIndex), eta(kAttitudeIndex + 1), eta(kAttitudeIndex + 2), q,
                         &b);
  return params_.gravity * (detail::total_mass(params_) * eta(2) + b.arm_height_moment);
}

void Model::evaluate(const VectorN& eta, const VectorN& eta_dot, DynamicsTerms* out) const {
  // One plain-double pass (M, C eta_dot, G); bias = C eta_dot + G as coriolis_vector() +
  // gravity_vector() would give it, bit for bit.
  VectorN coriolis, G;
  fast_pass(params_, eta, &eta_dot, &out->mass, &coriolis, &G);
  out->bias = coriolis + G;
  out->mass_solver.compute(out->mass);
}

void MassSolver::compute(const MatrixN& M) {
  constexpr int n = kRotDof;
  const double m = M(0, 0);
  const double inv_m = 1.0 / m;
  inv_m_ = inv_m;
#pragma GCC unroll 5
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r) a_[i][r] = M(r, 3 + i);
  // Lower triangle of S = B - A^T A / m.
  double S[n][n];
#pragma GCC unroll 5
  for (int i = 0; i < n; ++i) {
#pragma GCC unroll 5
    for (int j = 0; j <= i; ++j) {
      S[i][j] = M(3 + i, 3 + j) - inv_m * (a_[i][0] * a_[j][0] + a_[i][1] * a_[j][1] + a_[i][2] * a_[j][2]);
    }
  }
  // S = L D L^T, column by column; W_ik = L_ik d_k.
  bool ok = m > 0.0;
  double W[n][n];
#pragma GCC unroll 5
  for (int j = 0; j < n; ++j) {
    double dj = S[j][j];
#pragma GCC unroll 5
    for (int k = 0; k < j; ++k) dj -= W[j][k] * l_[j][k];
    ok = ok && dj > 0.0;  // false for NaN too
    const double inv_dj = 1.0 / dj;
    inv_d_[j] = inv_dj;
#pragma GCC unroll 5
    for (int i = j + 1; i < n; ++i) {
      double w = S[i][j];
#pragma GCC unroll 5
      for (int k = 0; k < j; ++k) w -= W[i][k] * l_[j][k];
      W[i][j] = w;
      l_[i][j] = w * inv_dj;
    }
  }
  positive_definite_ = ok;
}

VectorN MassSolver::solve(const VectorN& b) const {
  constexpr int n = kRotDof;
  // y = b_r - A^T b_t / m, then L z = y, D w = z, L^T x_r = w.
  double x[n];
#pragma GCC unroll 5
  for (int i = 0; i < n; ++i) {
    double y = b(3 + i) - inv_m_ * (a_[i][0] * b(0) + a_[i][1] * b(1) + a_[i][2] * b(2));
#pragma GCC unroll 5
    for (int k = 0; k < i; ++k) y -= l_[i][k] * x[k];
    x[i] = y;
  }
  for (int i = 0; i < n; ++i) x[i] *= inv_d_[i];
#pragma GCC unroll 5
  for (int i = n - 1; i >= 0; --i) {
#pragma GCC unroll 5
    for (int k = i + 1; k < n; ++k) x[i] -= l_[k][i] * x[k];
  }
  VectorN out;
#pragma GCC unroll 3
  for (int r = 0; r < 3; ++r) {
    double s = b(r);
#pragma GCC unroll 5
    for (int i = 0; i < n; ++i) s -= a_[i][r] * x[i];
    out(r) = inv_m_ * s;
  }
  for (int i = 0; i < n; ++i) out(3 + i) = x[i];
  return out;
}

}  // namespace skyarm::dynamics
