#include "common/dynamics/model.h"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "common/dynamics/inertia_blocks.h"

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
  throw std::invalid_argument(key + " = " + format_number(value) + ": " + rule);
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

void plain_blocks(const ModelParams& p, const VectorN& eta, InertiaBlocks<double>* out) {
  const Eigen::Matrix<double, kNumJoints, 1> q = eta.tail<kNumJoints>();
  detail::inertia_blocks(p, eta(kAttitudeIndex), eta(kAttitudeIndex + 1), eta(kAttitudeIndex + 2), q,
                         out);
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

/// G = dU/deta with U = g (m_total z + e_z^T R_b c): z from the total mass, attitude and
/// joints from the AutoDiff derivatives of the height moment; psi, x and y do not enter U.
void assemble_gravity(const ModelParams& p, const InertiaBlocks<AdScalar>& b, VectorN* G) {
  G->setZero();
  (*G)(2) = p.gravity * detail::total_mass(p);
  const AdVector& d = b.arm_height_moment.derivatives();
  for (int k = 0; k < kAdDirections; ++k) (*G)(detail::eta_index_of_direction(k)) = p.gravity * d(k);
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
  InertiaBlocks<double> b;
  plain_blocks(params_, eta, &b);
  MatrixN M;
  assemble_mass(detail::total_mass(params_), b, &M);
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
  InertiaBlocks<AdScalar> b;
  differentiated_blocks(params_, eta, &b);
  VectorN out;
  coriolis_from_blocks(b, eta_dot, &out);
  return out;
}

VectorN Model::gravity_vector(const VectorN& eta) const {
  InertiaBlocks<AdScalar> b;
  differentiated_blocks(params_, eta, &b);
  VectorN G;
  assemble_gravity(params_, b, &G);
  return G;
}

double Model::kinetic_energy(const VectorN& eta, const VectorN& eta_dot) const {
  return 0.5 * eta_dot.dot(mass_matrix(eta) * eta_dot);
}

double Model::potential_energy(const VectorN& eta) const {
  InertiaBlocks<double> b;
  plain_blocks(params_, eta, &b);
  return params_.gravity * (detail::total_mass(params_) * eta(2) + b.arm_height_moment);
}

void Model::evaluate(const VectorN& eta, const VectorN& eta_dot, DynamicsTerms* out) const {
  InertiaBlocks<AdScalar> b;
  differentiated_blocks(params_, eta, &b);
  assemble_mass(detail::total_mass(params_), b, &out->mass);
  VectorN G;
  assemble_gravity(params_, b, &G);
  coriolis_from_blocks(b, eta_dot, &out->bias);
  out->bias += G;
  out->mass_solver.compute(out->mass);
}

void MassSolver::compute(const MatrixN& M) {
  constexpr int n = kRotDof;
  const double m = M(0, 0);
  inv_m_ = 1.0 / m;
  A_ = M.topRightCorner<3, n>();
  // Lower triangle of S = B - A^T A / m.
  double S[n][n];
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      S[i][j] = M(3 + i, 3 + j) - inv_m_ * (A_(0, i) * A_(0, j) + A_(1, i) * A_(1, j) + A_(2, i) * A_(2, j));
    }
  }
  // S = L D L^T, column by column; W_ik = L_ik d_k.
  bool ok = m > 0.0;
  double W[n][n];
  for (int j = 0; j < n; ++j) {
    double dj = S[j][j];
    for (int k = 0; k < j; ++k) dj -= W[j][k] * L_(j, k);
    ok = ok && dj > 0.0;  // false for NaN too
    inv_d_(j) = 1.0 / dj;
    for (int i = j + 1; i < n; ++i) {
      double w = S[i][j];
      for (int k = 0; k < j; ++k) w -= W[i][k] * L_(j, k);
      W[i][j] = w;
      L_(i, j) = w * inv_d_(j);
    }
  }
  positive_definite_ = ok;
}

VectorN MassSolver::solve(const VectorN& b) const {
  constexpr int n = kRotDof;
  // y = b_r - A^T b_t / m, then L z = y, D w = z, L^T x_r = w.
  double x[n];
  for (int i = 0; i < n; ++i) {
    double y = b(3 + i) - inv_m_ * (A_(0, i) * b(0) + A_(1, i) * b(1) + A_(2, i) * b(2));
    for (int k = 0; k < i; ++k) y -= L_(i, k) * x[k];
    x[i] = y;
  }
  for (int i = 0; i < n; ++i) x[i] *= inv_d_(i);
  for (int i = n - 1; i >= 0; --i) {
    for (int k = i + 1; k < n; ++k) x[i] -= L_(k, i) * x[k];
  }
  VectorN out;
  for (int r = 0; r < 3; ++r) {
    double s = b(r);
    for (int i = 0; i < n; ++i) s -= A_(r, i) * x[i];
    out(r) = inv_m_ * s;
  }
  for (int i = 0; i < n; ++i) out(3 + i) = x[i];
  return out;
}

}  // namespace skyarm::dynamics
