#pragma once
/// @file
/// Seeded random states for the dynamics property tests.
///
/// Range: every angle in [-pi, pi] except theta, drawn in [-1.4, 1.4] rad (|theta| <= 80 deg):
/// the ZYX parametrisation is singular at |theta| = pi/2 (Q loses rank there, so M is only
/// positive semi-definite), and the suite keeps 10 degrees away from it. Positions in
/// [-10, 10] m, rates in [-2, 2] (m/s or rad/s).

#include <random>

#include "common/dynamics/types.h"

namespace skyarm::dynamics::testing {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kMaxAbsTheta = 1.4;

class StateSampler {
 public:
  explicit StateSampler(unsigned seed) : rng_(seed) {}

  VectorN eta() {
    VectorN e;
    for (int i = 0; i < 3; ++i) e(i) = uniform(-10.0, 10.0);
    e(3) = uniform(-kPi, kPi);
    e(4) = uniform(-kMaxAbsTheta, kMaxAbsTheta);
    e(5) = uniform(-kPi, kPi);
    for (int j = 0; j < kNumJoints; ++j) e(kJointIndex + j) = uniform(-kPi, kPi);
    return e;
  }
  VectorN eta_dot() {
    VectorN v;
    for (int i = 0; i < kDof; ++i) v(i) = uniform(-2.0, 2.0);
    return v;
  }

 private:
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  std::mt19937_64 rng_;
};

}  // namespace skyarm::dynamics::testing
