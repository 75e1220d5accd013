#include "common/dynamics/kinematics.h"

#include <Eigen/Geometry>

#include "common/dynamics/inertia_blocks.h"

namespace skyarm::dynamics {

std::array<BodyPose, 1 + kNumJoints> body_poses(const ModelParams& params, const VectorN& eta) {
  const Eigen::Matrix<double, kNumJoints, 1> q = eta.tail<kNumJoints>();
  detail::ArmTerms<double> arm;
  detail::arm_terms(params, q, &arm);
  const Eigen::Matrix3d R_b = (Eigen::AngleAxisd(eta(kAttitudeIndex + 2), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(eta(kAttitudeIndex + 1), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(eta(kAttitudeIndex), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
  std::array<BodyPose, 1 + kNumJoints> poses;
  poses[0].position = eta.head<3>();
  poses[0].rotation = R_b;
  for (int j = 0; j < kNumJoints; ++j) {
    // Ry(a_j) from the sine and cosine arm_terms computed for the link's absolute angle.
    Eigen::Matrix3d Ry;
    Ry << arm.link_cos[j], 0.0, arm.link_sin[j], 0.0, 1.0, 0.0, -arm.link_sin[j], 0.0, arm.link_cos[j];
    poses[1 + j].position = poses[0].position + R_b * Eigen::Vector3d(arm.link_px[j], 0.0, arm.link_pz[j]);
    poses[1 + j].rotation = R_b * Ry;
  }
  return poses;
}

}  // namespace skyarm::dynamics
