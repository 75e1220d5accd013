#include "tests/unit/dynamics/reference_model.h"

#include <cmath>

#include <Eigen/Geometry>

namespace skyarm::dynamics::testing {

namespace {

static_assert(kNumJoints == 2, "the literal reference is written for the paper's 2-link arm");

Eigen::Matrix3d Rx(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d Ry(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
}
Eigen::Matrix3d Rz(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}
/// d/da Ry(a).
Eigen::Matrix3d dRy(double a) {
  Eigen::Matrix3d D;
  D << -std::sin(a), 0, std::cos(a), 0, 0, 0, -std::cos(a), 0, -std::sin(a);
  return D;
}

struct Link {
  Eigen::Vector3d p;                 // p_i^b
  Eigen::Matrix<double, 3, 2> J_p;   // d p_i^b / d q
  Eigen::Matrix<double, 3, 2> J_w;   // body-frame joint-rate Jacobian of the angular velocity
  Eigen::Matrix3d R;                 // R_i^b
};

Link link(const ModelParams& p, const VectorN& eta, int i) {
  const double q1 = eta(6), q2 = eta(7);
  const double l1 = p.link_length[0], l2 = p.link_length[1];
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
  Link L;
  if (i == 0) {
    L.R = Ry(q1);
    L.p = Ry(q1) * (0.5 * l1 * ex);
    L.J_p.col(0) = dRy(q1) * (0.5 * l1 * ex);
    L.J_p.col(1).setZero();
    L.J_w << 0, 0, 1, 0, 0, 0;
  } else {
    L.R = Ry(q1 + q2);
    L.p = Ry(q1) * (l1 * ex) + Ry(q1 + q2) * (0.5 * l2 * ex);
    L.J_p.col(0) = dRy(q1) * (l1 * ex) + dRy(q1 + q2) * (0.5 * l2 * ex);
    L.J_p.col(1) = dRy(q1 + q2) * (0.5 * l2 * ex);
    L.J_w << 0, 0, 1, 1, 0, 0;
  }
  return L;
}

}  // namespace

Eigen::Matrix3d reference_rotation(const VectorN& eta) { return Rz(eta(5)) * Ry(eta(4)) * Rx(eta(3)); }

Eigen::Matrix3d reference_T(const VectorN& eta) {
  const double th = eta(4), ps = eta(5);
  Eigen::Matrix3d T;
  T << std::cos(ps) * std::cos(th), -std::sin(ps), 0,  //
      std::sin(ps) * std::cos(th), std::cos(ps), 0,    //
      -std::sin(th), 0, 1;
  return T;
}

Eigen::Matrix3d reference_Q(const VectorN& eta) {
  const double ph = eta(3), th = eta(4);
  Eigen::Matrix3d Q;
  Q << 1, 0, -std::sin(th),  //
      0, std::cos(ph), std::sin(ph) * std::cos(th),  //
      0, -std::sin(ph), std::cos(ph) * std::cos(th);
  return Q;
}

MatrixN reference_mass_matrix(const ModelParams& p, const VectorN& eta) {
  using Jac = Eigen::Matrix<double, 3, kDof>;
  const Eigen::Matrix3d Rb = reference_rotation(eta);
  const Eigen::Matrix3d T = reference_T(eta);
  const Eigen::Matrix3d Q = reference_Q(eta);

  // Airframe: J_v = [I3 0 0], J_w = [0 Q 0], H_b = diag(Ixx, Iyy, Izz).
  Jac Jv = Jac::Zero();
  Jv.leftCols<3>().setIdentity();
  Jac Jw = Jac::Zero();
  Jw.middleCols<3>(3) = Q;
  MatrixN M = p.airframe_mass * Jv.transpose() * Jv +
              Jw.transpose() * p.airframe_inertia.asDiagonal() * Jw;

  // Link i: J_v = [I3, S(R_b p_i)^T T, R_b J_p_i], J_w = R_i^T [0, Q, J_w_i].
  for (int i = 0; i < 2; ++i) {
    const Link L = link(p, eta, i);
    Jv.setZero();
    Jv.leftCols<3>().setIdentity();
    Jv.middleCols<3>(3) = skew(Rb * L.p).transpose() * T;
    Jv.rightCols<2>() = Rb * L.J_p;
    Jac body = Jac::Zero();
    body.middleCols<3>(3) = Q;
    body.rightCols<2>() = L.J_w;
    Jw = L.R.transpose() * body;
    M += p.link_mass[i] * Jv.transpose() * Jv +
         Jw.transpose() * p.link_inertia[i].asDiagonal() * Jw;
  }
  return M;
}

double reference_potential_energy(const ModelParams& p, const VectorN& eta) {
  const Eigen::Matrix3d Rb = reference_rotation(eta);
  double U = p.airframe_mass * eta(2);
  for (int i = 0; i < 2; ++i) U += p.link_mass[i] * (eta(2) + (Rb * link(p, eta, i).p).z());
  return p.gravity * U;
}

}  // namespace skyarm::dynamics::testing
