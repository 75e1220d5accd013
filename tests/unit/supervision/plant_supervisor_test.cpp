// common/supervision/plant_supervisor.h: each rule of the plant's command gate, its order, and
// the NORMAL / HOLDING / SAFE modes, on synthetic commands.

#include <chrono>

#include <gtest/gtest.h>

#include "common/supervision/plant_supervisor.h"

namespace skyarm::supervision {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;

constexpr nanoseconds kStaleAfter = milliseconds(50);

/// A command computed from state `state_seq`, published at `published` ms, received at
/// `received` ms (plant clock).
CommandCandidate command(std::uint64_t state_seq, double published, double received, std::uint32_t epoch = 0) {
  CommandCandidate c;
  c.controller = "controller/pt-aftsmc";
  c.epoch = epoch;
  c.state_seq = state_seq;
  c.state_published = nanoseconds(static_cast<std::int64_t>(published * 1e6));
  c.received = nanoseconds(static_cast<std::int64_t>(received * 1e6));
  return c;
}

TEST(CommandGate, AFreshCommandIsTakenAndBecomesTheGoodOne) {
  CommandGate gate(kStaleAfter, true);
  EXPECT_FALSE(gate.have_command());
  const GateVerdict v = gate.offer(command(3, 3.0, 3.4), 0, 3, false);
  EXPECT_TRUE(v.taken()) << v.detail;
  EXPECT_TRUE(gate.have_command());
  EXPECT_EQ(gate.good_state_seq(), 3u);
  EXPECT_EQ(gate.good_received(), nanoseconds(3'400'000));
}

TEST(CommandGate, EachRuleNamesWhatWasWrong) {
  CommandGate gate(kStaleAfter, true);
  ASSERT_TRUE(gate.offer(command(10, 10.0, 10.5), 0, 10, false).taken());
  struct Case {
    CommandCandidate c;
    bool fenced;
    Rejection want;
    const char* detail;
  };
  CommandCandidate invalid = command(11, 11.0, 11.5);
  invalid.invalid = "u has 7 values, the plant has 8";
  CommandCandidate none = command(CommandGate::kNoState, 11.0, 11.5);
  const Case cases[] = {
      {command(11, 11.0, 11.5), true, Rejection::kConfig, "configuration differs"},
      {invalid, false, Rejection::kInvalid, "7 values"},
      {command(11, 11.0, 11.5, 1), false, Rejection::kEpoch, "epoch 1, plant epoch 0"},
      {none, false, Rejection::kUnknownState, "state_seq none not published yet"},
      {command(12, 11.0, 11.5), false, Rejection::kUnknownState, "state_seq 12 not published yet"},
      {command(9, 9.0, 11.5), false, Rejection::kOutOfOrder, "from state 9, already holding one from state 10"},
      {command(11, 11.0, 61.5), false, Rejection::kStale, "published 50.500 ms ago"},
  };
  for (const Case& k : cases) {
    const GateVerdict v = gate.offer(k.c, 0, 11, k.fenced);
    EXPECT_EQ(v.rejection, k.want) << to_string(k.want) << ": " << v.detail;
    EXPECT_NE(v.detail.find(k.detail), std::string::npos) << v.detail;
    EXPECT_EQ(gate.good_state_seq(), 10u) << "a rejected command is never taken";
  }
}

TEST(CommandGate, TheFirstBrokenRuleIsTheOneNamed) {
  CommandGate gate(kStaleAfter, true);
  CommandCandidate c = command(99, 0.0, 100.0, 7);  // fenced, wrong epoch, unknown, stale
  c.invalid = "non-finite u[2]";
  EXPECT_EQ(gate.offer(c, 0, 5, true).rejection, Rejection::kConfig);
  EXPECT_EQ(gate.offer(c, 0, 5, false).rejection, Rejection::kInvalid);
  c.invalid.clear();
  EXPECT_EQ(gate.offer(c, 0, 5, false).rejection, Rejection::kEpoch);
  c.epoch = 0;
  EXPECT_EQ(gate.offer(c, 0, 5, false).rejection, Rejection::kUnknownState);
  c.state_seq = 5;
  EXPECT_EQ(gate.offer(c, 0, 5, false).rejection, Rejection::kStale);
}

TEST(CommandGate, WithoutAgeChecksOrAKnownPublishTimeAnOldCommandIsTaken) {
  CommandGate lockstep(kStaleAfter, false);
  EXPECT_TRUE(lockstep.offer(command(2, 0.0, 500.0), 0, 2, false).taken());
  CommandGate realtime(kStaleAfter, true);
  CommandCandidate c = command(2, 0.0, 500.0);
  c.state_published.reset();  // out of the plant's ring
  EXPECT_TRUE(realtime.offer(c, 0, 2, false).taken());
}

TEST(CommandGate, TheSameStateAgainIsTakenAndAResetForgetsTheGoodCommand) {
  CommandGate gate(kStaleAfter, true);
  ASSERT_TRUE(gate.offer(command(4, 4.0, 4.3), 0, 4, false).taken());
  EXPECT_TRUE(gate.offer(command(4, 4.0, 4.6), 0, 4, false).taken());  // another controller, same state
  gate.reset();
  EXPECT_FALSE(gate.have_command());
  EXPECT_TRUE(gate.offer(command(0, 0.0, 0.4, 1), 1, 0, false).taken());  // state 0 of the new epoch
}

TEST(PlantModes, NormalUpToHoldAfterHoldingUpToSafeAfterThenSafe) {
  const nanoseconds hold = milliseconds(50), safe = milliseconds(250);
  EXPECT_EQ(supervise(nanoseconds(0), hold, safe), PlantHealth::kNormal);
  EXPECT_EQ(supervise(hold, hold, safe), PlantHealth::kNormal);
  EXPECT_EQ(supervise(hold + nanoseconds(1), hold, safe), PlantHealth::kHolding);
  EXPECT_EQ(supervise(safe, hold, safe), PlantHealth::kHolding);
  EXPECT_EQ(supervise(safe + nanoseconds(1), hold, safe), PlantHealth::kSafe);
}

}  // namespace
}  // namespace skyarm::supervision
