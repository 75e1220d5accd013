// The elementwise functions of docs/algorithm.md (Notation) and the nonsingular continuation of
// sig^(1-r) (docs/algorithm.md §4).

#include <cmath>

#include <gtest/gtest.h>

#include "common/control/functions.h"

namespace skyarm::control {
namespace {

TEST(Functions, SignOfZeroIsZeroAndSigSatFollowTheDefinitions) {
  EXPECT_EQ(sign(0.0), 0.0);
  EXPECT_EQ(sign(-0.0), 0.0);
  EXPECT_EQ(sign(-3.0), -1.0);
  EXPECT_EQ(sig(0.0, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(sig(-8.0, 1.0 / 3.0), -2.0);
  EXPECT_EQ(sat(0.0, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(sat(0.05, 0.1), 0.5);
  EXPECT_EQ(sat(-0.2, 0.1), -1.0);
  EXPECT_TRUE(unit_or_zero(Eigen::Vector3d::Zero()).isZero(0.0));
  EXPECT_DOUBLE_EQ(unit_or_zero(Eigen::Vector3d(3, 0, 4)).norm(), 1.0);
}

TEST(Functions, SigPairEqualsTheTwoSigTermsItFuses) {
  for (const double a : {2.0 / 3.0, 0.1, 0.9}) {
    for (const double x : {-7.5, -1.0, -1e-3, -1e-300, 0.0, 1e-300, 2e-8, 0.3, 1.0, 42.0}) {
      const double expected = 0.7 * sig(x, 1.0 - a) + 1.3 * sig(x, 1.0 + a);
      EXPECT_NEAR(sig_pair(x, a, 0.7, 1.3), expected, 1e-13 * std::abs(expected)) << x;
    }
    EXPECT_EQ(sig_pair(0.0, a, 0.7, 1.3), 0.0);
  }
}

class Continuation : public ::testing::TestWithParam<double> {};  // parameter: r

TEST_P(Continuation, ValueAndSlopeAreContinuousAtEpsS) {
  const double r = GetParam();
  for (const double eps_s : {1e-3, 1e-2, 0.5}) {
    // At |w| = eps_s the continuation equals sig^(1-r) and so does its slope (C1).
    const double inside_value = (1.0 + r) * std::pow(eps_s, -r) * eps_s -
                                r * std::pow(eps_s, -r - 1.0) * eps_s * eps_s;
    EXPECT_NEAR(inside_value, std::pow(eps_s, 1.0 - r), 1e-14 * std::pow(eps_s, 1.0 - r));
    const double inside_slope =
        (1.0 + r) * std::pow(eps_s, -r) - 2.0 * r * std::pow(eps_s, -r - 1.0) * eps_s;
    EXPECT_NEAR(inside_slope, (1.0 - r) * std::pow(eps_s, -r), 1e-12 * std::pow(eps_s, -r));
    // Just inside and just outside agree to first order in the gap.
    const double dw = 1e-9 * eps_s;
    for (const double s : {1.0, -1.0}) {
      const double lo = s * (eps_s - dw), hi = s * (eps_s + dw);
      const double slope = (1.0 - r) * std::pow(eps_s, -r);
      EXPECT_NEAR(sig_continued(lo, r, eps_s), sig_continued(hi, r, eps_s),
                  3.0 * slope * dw);
      EXPECT_NEAR(sig_continued_derivative(lo, r, eps_s),
                  sig_continued_derivative(hi, r, eps_s), 1e-6 * slope);
      EXPECT_EQ(sig_continued(hi, r, eps_s), sig(hi, 1.0 - r));
    }
  }
}

TEST_P(Continuation, IsOddAndItsDerivativeIsBoundedByOnePlusRTimesEpsSToMinusR) {
  const double r = GetParam();
  const double eps_s = 1e-3;
  const double bound = (1.0 + r) * std::pow(eps_s, -r);
  for (double w = -2e-3; w <= 2e-3; w += 1e-6) {
    EXPECT_EQ(sig_continued(-w, r, eps_s), -sig_continued(w, r, eps_s));
    EXPECT_LE(sig_continued_derivative(w, r, eps_s), bound);
    EXPECT_GT(sig_continued_derivative(w, r, eps_s), 0.0);  // monotone, like sig^(1-r)
  }
  EXPECT_EQ(sig_continued(0.0, r, eps_s), 0.0);
  EXPECT_DOUBLE_EQ(sig_continued_derivative(0.0, r, eps_s), bound);
}

INSTANTIATE_TEST_SUITE_P(Exponents, Continuation, ::testing::Values(2.0 / 3.0, 0.2, 0.5, 0.9));

}  // namespace
}  // namespace skyarm::control
