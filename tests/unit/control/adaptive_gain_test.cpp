// Adaptive switching gain (docs/algorithm.md §4): grows at 2 D1 while s > epsilon, decays at 2 D2
// while s < epsilon, stays in [rho_a, rho_b].

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "common/control/adaptive_gain.h"

namespace skyarm::control {
namespace {

AdaptiveGainParams paper() { return AdaptiveGainParams{}; }  // rho0 1, [0.5, 5], d 1, k1 2, k2 4, eps 2.5

double D1(const AdaptiveGainParams& p, double s) { return p.d * (1.0 + p.k1 * std::exp(-s)); }
double D2(const AdaptiveGainParams& p, double s) { return p.d * (1.0 + p.k2 * std::exp(-s)); }

TEST(AdaptiveGain, GrowsAtTwoD1WhileSurfaceNormAboveEpsilon) {
  AdaptiveGain g(paper());
  const double h = 1e-3;
  for (const double s : {2.6, 3.0, 10.0}) {
    g.reset();
    EXPECT_DOUBLE_EQ(g.rate(s), 2.0 * D1(paper(), s));
    g.update(s, h);
    EXPECT_DOUBLE_EQ(g.rho(), 1.0 + h * 2.0 * D1(paper(), s));
  }
  // Integrated over 0.5 s at constant s the ramp is (almost) linear and the slope varies with
  // s only through exp(-s).
  g.reset();
  for (int i = 0; i < 500; ++i) g.update(3.0, h);
  EXPECT_NEAR(g.rho(), 1.0 + 0.5 * 2.0 * D1(paper(), 3.0), 1e-12);
}

TEST(AdaptiveGain, DecaysAtTwoD2WhileSurfaceNormBelowEpsilon) {
  AdaptiveGainParams p = paper();
  p.rho0 = 4.0;
  AdaptiveGain g(p);
  const double h = 1e-3;
  for (const double s : {0.0, 1.0, 2.4}) {
    g.reset();
    EXPECT_DOUBLE_EQ(g.rate(s), -2.0 * D2(p, s));
    g.update(s, h);
    EXPECT_DOUBLE_EQ(g.rho(), 4.0 - h * 2.0 * D2(p, s));
  }
}

TEST(AdaptiveGain, ClampsToRhoBAndStaysThereWhileAboveEpsilon) {
  AdaptiveGainParams p = paper();
  p.rho0 = 4.999;
  AdaptiveGain g(p);
  g.update(5.0, 1e-2);  // would overshoot to 4.999 + 0.02 D1
  EXPECT_EQ(g.rho(), p.rho_b);
  EXPECT_EQ(g.rate(5.0), 0.0);  // at rho_b: D2 (sign(s - eps) - 1) = 0
  g.update(5.0, 1e-2);
  EXPECT_EQ(g.rho(), p.rho_b);
  // Leaves rho_b downward at 2 D2 once s < epsilon.
  EXPECT_DOUBLE_EQ(g.rate(1.0), -2.0 * D2(p, 1.0));
}

TEST(AdaptiveGain, ClampsToRhoAAndStaysThereWhileBelowEpsilon) {
  AdaptiveGainParams p = paper();
  p.rho0 = 0.5001;
  AdaptiveGain g(p);
  g.update(0.0, 1e-2);
  EXPECT_EQ(g.rho(), p.rho_a);
  EXPECT_EQ(g.rate(0.0), 0.0);  // at rho_a: D1 (sign(s - eps) + 1) = 0
  g.update(0.0, 1.0);
  EXPECT_EQ(g.rho(), p.rho_a);
  // Leaves rho_a upward at 2 D1 once s > epsilon.
  EXPECT_DOUBLE_EQ(g.rate(3.0), 2.0 * D1(p, 3.0));
}

TEST(AdaptiveGain, BoundaryCasesExactlyAtRhoAAndRhoB) {
  AdaptiveGainParams p = paper();
  p.rho0 = p.rho_b;
  AdaptiveGain at_b(p);
  EXPECT_EQ(at_b.rate(3.0), 0.0);
  EXPECT_DOUBLE_EQ(at_b.rate(2.0), -2.0 * D2(p, 2.0));
  EXPECT_DOUBLE_EQ(at_b.rate(p.epsilon), -D2(p, p.epsilon));  // sign(0) = 0
  p.rho0 = p.rho_a;
  AdaptiveGain at_a(p);
  EXPECT_EQ(at_a.rate(2.0), 0.0);
  EXPECT_DOUBLE_EQ(at_a.rate(3.0), 2.0 * D1(p, 3.0));
  EXPECT_DOUBLE_EQ(at_a.rate(p.epsilon), D1(p, p.epsilon));
  // Degenerate band rho_a = rho_b: rho never moves.
  p.rho_a = p.rho0 = p.rho_b = 2.0;
  AdaptiveGain pinned(p);
  for (const double s : {0.0, 2.5, 100.0}) {
    pinned.update(s, 0.1);
    EXPECT_EQ(pinned.rho(), 2.0);
  }
}

TEST(AdaptiveGain, AtEpsilonInsideTheBandRateIsD1MinusD2) {
  AdaptiveGain g(paper());
  EXPECT_DOUBLE_EQ(g.rate(2.5), D1(paper(), 2.5) - D2(paper(), 2.5));
}

TEST(AdaptiveGain, StaysInBandUnderArbitrarySurfaceNorms) {
  AdaptiveGain g(paper());
  unsigned state = 12345u;  // deterministic LCG
  for (int i = 0; i < 20000; ++i) {
    state = state * 1664525u + 1013904223u;
    const double s = 5.0 * (state >> 8) / double(1u << 24);
    g.update(s, 0.05);
    ASSERT_GE(g.rho(), 0.5);
    ASSERT_LE(g.rho(), 5.0);
  }
}

TEST(AdaptiveGain, ResetRestoresRho0AndConstructorValidates) {
  AdaptiveGain g(paper());
  for (int i = 0; i < 3; ++i) g.update(10.0, 1.0);  // 1 -> 3.0002 -> 5 (clamped)
  EXPECT_EQ(g.rho(), 5.0);
  g.reset();
  EXPECT_EQ(g.rho(), 1.0);
  AdaptiveGainParams bad = paper();
  bad.rho0 = 9.0;
  EXPECT_THROW(AdaptiveGain{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace skyarm::control
