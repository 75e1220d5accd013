#pragma once
/// @file
/// Where each rigid body of the aerial manipulator is: the forward kinematics the model's M
/// and G are built on (inertia_blocks.h arm_terms), exposed for display and diagnostics (the
/// bridge's 3D view). Not the hot path; Eigen only.

#include <array>

#include <Eigen/Core>

#include "common/dynamics/model.h"
#include "common/dynamics/types.h"

namespace skyarm::dynamics {

/// One rigid body in the inertial frame: its centre of mass and its orientation (columns: the
/// body's axes). For a link, x runs along the link (proximal joint at -length/2, distal end
/// at +length/2) and y is its joint axis.
struct BodyPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
};

/// The airframe (index 0) and each link (1..kNumJoints) at eta: the airframe at (x, y, z)
/// with R_b = Rz(psi) Ry(theta) Rx(phi); link j's centre of mass at (x, y, z) + R_b p_j and
/// its orientation R_b Ry(q_1 + .. + q_j), p_j and the link angles from arm_terms.
std::array<BodyPose, 1 + kNumJoints> body_poses(const ModelParams& params, const VectorN& eta);

}  // namespace skyarm::dynamics
