// sim::ReferenceTrack and sim::PlantTimeBase (common/sim/reference_track.h), without DDS.
//
//   GIVEN segments with different start times THEN at(t) is the one with the latest start <= t,
//        nothing before the first start, and evaluate() is the segment's closed form at t;
//   GIVEN a segment with the start of one held THEN it replaces it; a start that is not a time
//        >= 0 is refused; beyond kMaxSegments the earliest start goes;
//   GIVEN states with publish times THEN now() is wall time minus the least (publish - sim)
//        offset of the running timer; the republished state 0 stands in until state 1; a new
//        epoch starts over.

#include <cmath>

#include <gtest/gtest.h>

#include "common/sim/reference_track.h"
#include "common/sim/scenario.h"

namespace skyarm::sim {
namespace {

ReferenceSegment constant_segment(double t_start, double value, std::uint64_t seq = 0) {
  return {t_start, Signal::constant(VectorN::Constant(value)), seq};
}

TEST(ReferenceTrack, TheSegmentInForceIsTheLatestStartAtOrBeforeT) {
  ReferenceTrack track;
  ReferencePoint p;
  EXPECT_EQ(track.at(0.0), nullptr);
  EXPECT_FALSE(track.evaluate(1.0, &p));
  ASSERT_TRUE(track.add(constant_segment(2.0, 20.0, 1)));
  ASSERT_TRUE(track.add(constant_segment(0.5, 5.0, 0)));  // out of order: kept sorted
  EXPECT_EQ(track.at(0.4), nullptr);
  ASSERT_NE(track.at(0.5), nullptr);
  EXPECT_EQ(track.at(0.5)->seq, 0u);
  EXPECT_EQ(track.at(1.999)->seq, 0u);
  EXPECT_EQ(track.at(2.0)->seq, 1u);
  EXPECT_EQ(track.at(1e9)->seq, 1u);
  EXPECT_EQ(track.at(std::nan("")), nullptr);
  ASSERT_TRUE(track.evaluate(3.0, &p));
  EXPECT_EQ(p.eta_d[7], 20.0);
  EXPECT_EQ(p.eta_dot_d[7], 0.0);
}

TEST(ReferenceTrack, EvaluationIsTheSignalsClosedFormAtT) {
  const Signal paper = paper_reference();
  ReferenceTrack track;
  ASSERT_TRUE(track.add({0.0, paper, 3}));
  for (double t : {0.0, 0.0123, 1.0, 19.999}) {
    ReferencePoint p;
    ASSERT_TRUE(track.evaluate(t, &p));
    for (int i = 0; i < kDof; ++i) {
      EXPECT_EQ(p.eta_d[i], paper.value(t)[i]) << t;
      EXPECT_EQ(p.eta_dot_d[i], paper.first_derivative(t)[i]) << t;
      EXPECT_EQ(p.eta_ddot_d[i], paper.second_derivative(t)[i]) << t;
    }
  }
}

TEST(ReferenceTrack, ASameStartReplacesBadStartsAreRefusedTheEarliestGoesWhenFull) {
  ReferenceTrack track;
  ASSERT_TRUE(track.add(constant_segment(1.0, 1.0, 0)));
  ASSERT_TRUE(track.add(constant_segment(1.0, 2.0, 1)));
  EXPECT_EQ(track.size(), 1u);
  EXPECT_EQ(track.at(1.0)->seq, 1u);
  EXPECT_FALSE(track.add(constant_segment(-0.001, 0.0)));
  EXPECT_FALSE(track.add(constant_segment(std::nan(""), 0.0)));
  EXPECT_FALSE(track.add(constant_segment(INFINITY, 0.0)));
  EXPECT_EQ(track.size(), 1u);
  for (std::size_t i = 0; i < ReferenceTrack::kMaxSegments; ++i) {
    ASSERT_TRUE(track.add(constant_segment(2.0 + static_cast<double>(i), 0.0, 10 + i)));
  }
  EXPECT_EQ(track.size(), ReferenceTrack::kMaxSegments);
  EXPECT_EQ(track.at(1.5), nullptr);  // the segment from t = 1 was the earliest: dropped
  EXPECT_EQ(track.at(2.5)->seq, 10u);
}

constexpr std::int64_t kMs = 1'000'000;

TEST(PlantTimeBase, NowIsWallTimeMinusTheLeastDelayedStatesOffset) {
  PlantTimeBase base;
  EXPECT_FALSE(base.known());
  EXPECT_TRUE(std::isnan(base.now(0)));
  const std::int64_t t0 = 1'700'000'000'000 * kMs;  // wall time of the plant's t = 0
  // State 0 republished while the plant waits: the newest copy stands in.
  base.on_state(0, 0, t0 - 30 * kMs, 0.0);
  base.on_state(0, 0, t0 - 10 * kMs, 0.0);
  EXPECT_DOUBLE_EQ(base.now(t0), 0.010);
  // The timer runs: state k published at t0 + k ms + jitter; the least jitter wins.
  base.on_state(0, 1, t0 + 1 * kMs + 300'000, 0.001);
  EXPECT_NEAR(base.now(t0 + 5 * kMs), 0.0047, 1e-12);
  base.on_state(0, 2, t0 + 2 * kMs + 50'000, 0.002);
  base.on_state(0, 3, t0 + 3 * kMs + 900'000, 0.003);
  EXPECT_NEAR(base.now(t0 + 5 * kMs), 0.00495, 1e-12);
  // A late copy of state 0 does not undo the running base.
  base.on_state(0, 0, t0 + 9 * kMs, 0.0);
  EXPECT_NEAR(base.now(t0 + 5 * kMs), 0.00495, 1e-12);
  EXPECT_EQ(base.now(t0 - 100 * kMs), 0.0);  // clamped at 0
  // A reset: a new epoch, a new time base.
  base.on_state(1, 0, t0 + 100 * kMs, 0.0);
  EXPECT_NEAR(base.now(t0 + 101 * kMs), 0.001, 1e-12);
  base.on_state(1, 1, t0 + 101 * kMs, std::nan(""));  // not a time: ignored
  EXPECT_NEAR(base.now(t0 + 101 * kMs), 0.001, 1e-12);
}

}  // namespace
}  // namespace skyarm::sim
