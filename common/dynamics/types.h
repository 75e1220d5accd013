#pragma once
/// @file
/// Sizes and Eigen types shared by the whole math core.
///
/// The generalized coordinates are `eta = [x y z phi theta psi q1 .. qJ]` (docs/algorithm.md §1):
/// inertial position of the airframe's centre of mass (m, inertial frame, z up), ZYX Euler
/// angles (rad), and the arm's joint angles (rad). The number of joints is a compile-time
/// constant so that every vector and matrix in the periodic step is fixed-size and the step
/// never allocates; the paper's 2-link arm is the default.

#include <Eigen/Core>

namespace skyarm::dynamics {

/// Number of arm joints (the paper's arm has two).
inline constexpr int kNumJoints = 2;
/// Number of generalized coordinates: 3 position + 3 attitude + joints.
inline constexpr int kDof = 6 + kNumJoints;
/// Index of the first attitude coordinate (phi) in eta.
inline constexpr int kAttitudeIndex = 3;
/// Index of the first joint coordinate (q1) in eta.
inline constexpr int kJointIndex = 6;

using VectorN = Eigen::Matrix<double, kDof, 1>;
using MatrixN = Eigen::Matrix<double, kDof, kDof>;

/// Names of the coordinates, for CSV headers, plots, messages and errors.
inline constexpr const char* kCoordinateNames[kDof] = {"x",     "y",   "z",  "phi",
                                                       "theta", "psi", "q1", "q2"};

}  // namespace skyarm::dynamics
