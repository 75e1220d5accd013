/// CommandBlend (common/supervision/command_blend.h): bumpless transfer between owners and the
/// per-step bound it guarantees.

#include "common/supervision/command_blend.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace skyarm::supervision {
namespace {

using std::chrono::milliseconds;
using VectorN = dynamics::VectorN;

VectorN constant(double v) { return VectorN::Constant(v); }

TEST(CommandBlend, RejectsANegativeBlendTime) {
  EXPECT_THROW(CommandBlend(milliseconds(-1)), std::invalid_argument);
}

TEST(CommandBlend, ZeroBlendTimeAppliesTheNewCommandAtOnce) {
  CommandBlend b(milliseconds(0));
  b.start(constant(100.0), constant(0.0), milliseconds(10));
  EXPECT_FALSE(b.active(milliseconds(10)));
  EXPECT_EQ(b.apply(constant(1.0), milliseconds(10)), constant(1.0));
  EXPECT_DOUBLE_EQ(b.jump(), constant(100.0).norm());
  EXPECT_DOUBLE_EQ(b.step_bound(2.0, milliseconds(1)), 2.0 + b.jump());
}

TEST(CommandBlend, NoBlendBeforeTheFirstStart) {
  CommandBlend b(milliseconds(100));
  EXPECT_FALSE(b.active(milliseconds(0)));
  EXPECT_EQ(b.apply(constant(3.0), milliseconds(5)), constant(3.0));
}

TEST(CommandBlend, StartsAtTheLastAppliedCommandAndEndsOnTheNewOwnersAfterTheBlendTime) {
  CommandBlend b(milliseconds(100));
  const VectorN held = constant(1000.0), first = constant(-500.0);
  b.start(held, first, milliseconds(2000));
  EXPECT_TRUE((b.apply(first, milliseconds(2000)) - held).norm() < 1e-9) << "no step at the switch";
  const VectorN half = b.apply(first, milliseconds(2050));
  EXPECT_NEAR(half[0], 250.0, 1e-9);
  EXPECT_TRUE(b.active(milliseconds(2099)));
  EXPECT_FALSE(b.active(milliseconds(2100)));
  EXPECT_EQ(b.apply(constant(7.0), milliseconds(2100)), constant(7.0));
  EXPECT_EQ(b.apply(constant(7.0), milliseconds(3000)), constant(7.0));
}

TEST(CommandBlend, FollowsTheNewOwnersCommandWhileTheOffsetDecays) {
  CommandBlend b(milliseconds(10));
  b.start(constant(10.0), constant(0.0), milliseconds(0));
  // The new owner's command moves by 1 per ms: the blend keeps that motion, shifted.
  for (int ms = 0; ms <= 10; ++ms) {
    const VectorN u = b.apply(constant(ms), milliseconds(ms));
    EXPECT_NEAR(u[0], ms + 10.0 * (1.0 - ms / 10.0), 1e-9) << ms;
  }
}

TEST(CommandBlend, NoStepExceedsTheStatedBound) {
  // A jump of 13.7 kN (FTSMC -> PT-AFTSMC measured at a failover) over a 100 ms blend at 1 kHz,
  // with a new owner whose command oscillates: every applied step stays within the bound.
  const milliseconds h(1);
  CommandBlend b(milliseconds(100));
  VectorN held = VectorN::Zero();
  held[2] = 13700.0;
  auto owner = [](int k) {
    VectorN u = VectorN::Zero();
    u[2] = 50.0 * std::sin(0.3 * k);
    u[0] = 0.5 * k;
    return u;
  };
  b.start(held, owner(0), milliseconds(0));
  VectorN prev = held;  // applied at the tick before the switch
  double worst_ratio = 0.0;
  for (int k = 0; k <= 150; ++k) {
    const VectorN u = b.apply(owner(k), k * h);
    const double step = (u - prev).norm();
    const double own = k == 0 ? 0.0 : (owner(k) - owner(k - 1)).norm();
    const double bound = b.step_bound(own, h);
    EXPECT_LE(step, bound + 1e-9) << "k = " << k;
    worst_ratio = std::max(worst_ratio, step / bound);
    prev = u;
  }
  EXPECT_GT(worst_ratio, 0.5) << "the bound should be close to tight";
  // The jump spread over 100 steps: about 137 per step, against 13700 without the blend.
  EXPECT_NEAR(b.step_bound(0.0, h), 137.0, 1e-9);
}

TEST(CommandBlend, ANewChangeInsideABlendStartsFromTheCommandAppliedLast) {
  CommandBlend b(milliseconds(100));
  b.start(constant(100.0), constant(0.0), milliseconds(0));
  const VectorN applied = b.apply(constant(0.0), milliseconds(40));  // 60 applied
  EXPECT_NEAR(applied[0], 60.0, 1e-9);
  b.start(applied, constant(-20.0), milliseconds(40));  // a hand-back
  EXPECT_NEAR(b.apply(constant(-20.0), milliseconds(40))[0], 60.0, 1e-9);
  EXPECT_NEAR(b.apply(constant(-20.0), milliseconds(140))[0], -20.0, 1e-9);
  EXPECT_NEAR(b.jump(), constant(80.0).norm(), 1e-9);
}

}  // namespace
}  // namespace skyarm::supervision
