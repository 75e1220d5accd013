/// Handover (common/supervision/handover.h): the plant's account of owner changes, driven step
/// by step as the plant node drives it, without processes.

#include "common/supervision/handover.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace skyarm::supervision {
namespace {

using std::chrono::milliseconds;
using VectorN = dynamics::VectorN;
using Duration = Handover::Duration;

VectorN constant(double v) { return VectorN::Constant(v); }

/// A 1 kHz plant: each step applies the owner's newest command (fresh or held), like
/// PlantNode::run_realtime. Step k's tick is at k ms, sim time k ms, wall time 1e6 s + k ms.
struct Plant {
  explicit Plant(milliseconds blend = milliseconds(20), milliseconds window = milliseconds(5000))
      : handover({window, blend, milliseconds(1)}) {}

  /// Applies `u` from `owner` at this step; `fresh`: it is a newly taken command, received
  /// `age` before the tick. Returns what was integrated.
  VectorN step(const std::string& owner, const VectorN& u, bool fresh = true, milliseconds age = milliseconds(0)) {
    if (fresh) {
      const Handover::Fresh f = handover.fresh(owner, u, tick() - age, k, tick(), tick(), wall(), last);
      if (f.opened) opened.push_back(*f.opened);
      if (f.closed) closed.push_back(*f.closed);
    }
    const VectorN applied = handover.apply(u, k, tick(), last, last_safe);
    last = applied;
    last_safe = false;
    ++k;
    if (const auto c = handover.close(tick())) closed.push_back(*c);
    return applied;
  }
  Duration tick() const { return milliseconds(k); }
  Duration wall() const { return std::chrono::seconds(1'000'000) + milliseconds(k); }

  Handover handover;
  long k = 0;
  VectorN last = VectorN::Zero();
  bool last_safe = false;
  std::vector<OwnerChange> opened, closed;
};

TEST(Handover, OneOwnerIsNoChangeAndItsGapsAndStepsAreMeasured) {
  Plant p;
  p.step("a", constant(1.0));
  p.step("a", constant(1.0), false);  // a held command: no fresh one this step
  p.step("a", constant(1.0), false);
  p.step("a", constant(3.0));
  EXPECT_EQ(p.handover.count(), 0u);
  EXPECT_TRUE(p.opened.empty());
  EXPECT_EQ(p.handover.max_gap_steps(), 3);
  EXPECT_EQ(p.handover.max_owner_gap(), milliseconds(3));
  EXPECT_EQ(p.handover.step_change().count(), 1u);
  EXPECT_NEAR(p.handover.step_change().max(), constant(2.0).norm(), 1e-6 * constant(2.0).norm());
}

TEST(Handover, AFailoverIsTimedFromTheOldOwnersLastCommandAndBlendedWithinItsBound) {
  Plant p;
  for (int i = 0; i < 100; ++i) p.step("a", constant(100.0));
  for (int i = 0; i < 4; ++i) p.step("a", constant(100.0), false);  // a fell silent
  const VectorN first = p.step("b", constant(0.0), true, milliseconds(1));
  ASSERT_EQ(p.opened.size(), 1u);
  const OwnerChange& c = p.opened[0];
  EXPECT_EQ(c.from, "a");
  EXPECT_EQ(c.to, "b");
  EXPECT_FALSE(c.requested());
  EXPECT_DOUBLE_EQ(c.t, 0.104);
  EXPECT_EQ(c.gap_steps, 5);
  EXPECT_NEAR(c.gap, 0.005, 1e-12);
  EXPECT_NEAR(c.switch_time, 0.005, 1e-12);  // a's last command was received at its tick
  EXPECT_DOUBLE_EQ(c.jump, constant(100.0).norm());
  EXPECT_TRUE((first - constant(100.0)).norm() < 1e-9) << "no step at the change";
  for (int i = 0; i < 30; ++i) p.step("b", constant(0.0));
  ASSERT_EQ(p.closed.size(), 1u);
  const OwnerChange& done = p.closed[0];
  EXPECT_NEAR(done.applied_jump, constant(100.0).norm() / 20, 1e-9);  // the jump over 20 steps
  EXPECT_LE(done.applied_jump, done.bound + 1e-9);
  EXPECT_EQ(p.handover.changes().size(), 1u);
  EXPECT_EQ(p.last, constant(0.0));
}

TEST(Handover, AChangeToTheRequestedControllerWithinTheWindowAnswersTheRequest) {
  Plant p;
  for (int i = 0; i < 50; ++i) p.step("a", constant(1.0));
  p.handover.request(7, "c", p.wall() - milliseconds(30), p.tick());  // for another controller
  p.step("b", constant(1.0));
  p.handover.request(8, "a", p.wall() - milliseconds(12), p.tick());
  p.step("b", constant(1.0));
  p.step("a", constant(1.0));
  ASSERT_EQ(p.opened.size(), 2u);
  EXPECT_FALSE(p.opened[0].requested());
  EXPECT_EQ(p.opened[1].request_id, 8u);
  EXPECT_NEAR(p.opened[1].switch_time, 0.013, 1e-9);  // published 12 ms before the request's step, applied 1 ms later
  // Answered once: the next change to "a" is a failover.
  p.step("b", constant(1.0));
  p.step("a", constant(1.0));
  EXPECT_FALSE(p.opened.back().requested());
}

TEST(Handover, ARequestOlderThanTheWindowExplainsNothing) {
  Plant p(milliseconds(20), milliseconds(10));
  for (int i = 0; i < 50; ++i) p.step("a", constant(1.0));
  p.handover.request(3, "b", p.wall(), p.tick());
  for (int i = 0; i < 11; ++i) p.step("a", constant(1.0));
  p.step("b", constant(1.0));
  ASSERT_EQ(p.opened.size(), 1u);
  EXPECT_FALSE(p.opened[0].requested());
}

TEST(Handover, AChangeInTheLoopsFirstBlendTimeIsNotBlended) {
  Plant p;
  p.step("a", constant(1e6));
  const VectorN u = p.step("b", constant(0.0));
  EXPECT_EQ(u, constant(0.0)) << "the start-up bias is not flown";
  ASSERT_EQ(p.closed.size(), 1u);  // nothing to blend: closed at once
  EXPECT_DOUBLE_EQ(p.closed[0].bound, p.closed[0].jump + p.closed[0].own_step);
}

TEST(Handover, AChangeInsideABlendEndsThePreviousOne) {
  Plant p;
  for (int i = 0; i < 50; ++i) p.step("a", constant(10.0));
  p.step("b", constant(0.0));
  for (int i = 0; i < 5; ++i) p.step("b", constant(0.0));
  p.step("c", constant(5.0));
  ASSERT_EQ(p.opened.size(), 2u);
  ASSERT_EQ(p.closed.size(), 1u);
  EXPECT_EQ(p.closed[0].to, "b");
  EXPECT_EQ(p.handover.count(), 2u);
}

TEST(Handover, LeavingTheSafeActionBlendsFromIt) {
  Plant p;
  for (int i = 0; i < 50; ++i) p.step("a", constant(0.0));
  p.last = constant(40.0);  // the safe action was integrated at the step before
  p.last_safe = true;
  const VectorN u = p.step("a", constant(0.0), false);
  EXPECT_TRUE((u - constant(40.0)).norm() < 1e-9) << "no step when leaving the safe action";
  EXPECT_EQ(p.handover.count(), 0u);
}

TEST(Handover, AResetForgetsThePreviousOwner) {
  Plant p;
  for (int i = 0; i < 50; ++i) p.step("a", constant(1.0));
  p.handover.reset();
  p.step("b", constant(2.0));
  EXPECT_EQ(p.handover.count(), 0u);
  p.step("c", constant(2.0));
  EXPECT_EQ(p.handover.count(), 1u);
}

TEST(Handover, ANegativeBlendTimeIsRefused) {
  EXPECT_THROW(Handover({milliseconds(1), milliseconds(-1), milliseconds(1)}), std::invalid_argument);
}

}  // namespace
}  // namespace skyarm::supervision
