/// LawSchedule (common/supervision/law_schedule.h): when a controller runs its law and over
/// which interval, state by state.

#include "common/supervision/law_schedule.h"

#include <gtest/gtest.h>

namespace skyarm::supervision {
namespace {

using Action = LawSchedule::Action;
constexpr double kH = 0.001;

TEST(LawSchedule, ArmsAtTheFirstStateThenStepsOnePeriodPerState) {
  LawSchedule s(true, kH);
  EXPECT_TRUE(s.acts_on(0, 0));
  const auto first = s.on_state(0, 0, false);  // strongest is not read with shadow
  EXPECT_EQ(first.action, Action::kArm);
  EXPECT_DOUBLE_EQ(first.h, kH);
  EXPECT_TRUE(s.armed());
  const auto next = s.on_state(1, 0, false);
  EXPECT_EQ(next.action, Action::kStep);
  EXPECT_DOUBLE_EQ(next.h, kH);
}

TEST(LawSchedule, SkippedStatesAreCoveredByOneLongerStepUnlessTheControllerStalled) {
  LawSchedule s(true, kH);
  s.on_state(10, 0, true);
  const auto gap = s.on_state(14, 0, true);
  EXPECT_EQ(gap.action, Action::kStep);
  EXPECT_DOUBLE_EQ(gap.h, 4 * kH);
  s.resync();  // the gap is this process's own silence
  const auto after_stall = s.on_state(40, 0, true);
  EXPECT_EQ(after_stall.action, Action::kStep);
  EXPECT_DOUBLE_EQ(after_stall.h, kH);
  EXPECT_DOUBLE_EQ(s.on_state(42, 0, true).h, 2 * kH);  // resync counts once
}

TEST(LawSchedule, ARepublishedStateIsResentNeverStepped) {
  LawSchedule s(true, kH);
  s.on_state(5, 0, true);
  EXPECT_TRUE(s.acts_on(5, 0));
  const auto again = s.on_state(5, 0, true);
  EXPECT_EQ(again.action, Action::kResend);
  EXPECT_TRUE(again.same);
  EXPECT_FALSE(s.acts_on(4, 0));
  const auto older = s.on_state(4, 0, true);
  EXPECT_EQ(older.action, Action::kResend);
  EXPECT_FALSE(older.same);
  EXPECT_EQ(s.on_state(6, 0, true).action, Action::kStep);
}

TEST(LawSchedule, AnotherEpochRearms) {
  LawSchedule s(true, kH);
  s.on_state(500, 0, true);
  EXPECT_TRUE(s.acts_on(0, 1));
  const auto reset = s.on_state(0, 1, true);
  EXPECT_EQ(reset.action, Action::kArm);
  EXPECT_EQ(s.epoch(), 1u);
  EXPECT_EQ(s.on_state(1, 1, true).action, Action::kStep);
}

TEST(LawSchedule, WithoutShadowTheLawRunsOnlyWhileStrongestAndStartsFresh) {
  LawSchedule s(false, kH);
  EXPECT_FALSE(s.running());
  const auto idle = s.on_state(0, 0, false);
  EXPECT_EQ(idle.action, Action::kIdle);
  EXPECT_FALSE(idle.started);
  EXPECT_EQ(s.on_state(1, 0, false).action, Action::kIdle);
  const auto start = s.on_state(2, 0, true);
  EXPECT_TRUE(start.started);
  EXPECT_EQ(start.action, Action::kArm);
  EXPECT_EQ(s.on_state(3, 0, true).action, Action::kStep);
  const auto stop = s.on_state(4, 0, false);
  EXPECT_TRUE(stop.stopped);
  EXPECT_EQ(stop.action, Action::kIdle);
  EXPECT_FALSE(s.running());
  // Strongest again: armed afresh (a new t0), not stepped over the idle interval.
  const auto again = s.on_state(9, 0, true);
  EXPECT_TRUE(again.started);
  EXPECT_EQ(again.action, Action::kArm);
  EXPECT_DOUBLE_EQ(again.h, kH);
}

}  // namespace
}  // namespace skyarm::supervision
