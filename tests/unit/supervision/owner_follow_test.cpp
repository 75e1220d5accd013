// common/supervision/owner_follow.h: when the monitor and the logger re-create their command
// reader (no DDS).
#include <stdexcept>

#include <gtest/gtest.h>

#include "common/supervision/owner_follow.h"

namespace skyarm::supervision {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kSilence = 5 * kMs;  // the deadline period
constexpr std::int64_t kRetry = 200 * kMs;

/// 1 kHz: at each ms `a` commands and the plant applies `a`'s command of that step.
void fly(OwnerFollow* f, const std::string& a, std::int64_t from_ms, std::int64_t to_ms) {
  for (std::int64_t t = from_ms; t < to_ms; ++t) {
    f->on_command(a, t * kMs);
    f->on_state(a, static_cast<std::uint64_t>(t), t * kMs + kMs / 2);
  }
}

TEST(OwnerFollow, AKilledOwnersReaderIsReopenedOnceTheOwnerIsSilentAndThePlantAppliesAnother) {
  // GIVEN pt-a owning the stream for 100 ms
  OwnerFollow f(kSilence, kRetry);
  fly(&f, "controller/pt-a", 0, 100);
  EXPECT_EQ(f.owner(), "controller/pt-a");
  EXPECT_FALSE(f.reopen_due(100 * kMs));
  // WHEN pt-a falls silent at 100 ms and the plant applies pt-b's commands from 105 ms on
  for (std::int64_t t = 100; t < 105; ++t) f.on_state("controller/pt-a", 99, t * kMs);
  EXPECT_FALSE(f.reopen_due(104 * kMs)) << "nobody else applied yet";
  f.on_state("controller/pt-b", 105, 105 * kMs);
  // THEN it is due from the owner's silence of one deadline (its last command at 99 ms), once
  EXPECT_TRUE(f.reopen_due(105 * kMs));
  f.reopened(105 * kMs);
  EXPECT_EQ(f.reopens(), 1u);
  f.on_state("controller/pt-b", 106, 106 * kMs);
  EXPECT_FALSE(f.reopen_due(110 * kMs)) << "waiting for the new reader's first command";
  // AND the new reader's first command makes pt-b the owner: nothing more is due
  fly(&f, "controller/pt-b", 107, 400);
  EXPECT_EQ(f.owner(), "controller/pt-b");
  EXPECT_FALSE(f.reopen_due(400 * kMs));
  EXPECT_EQ(f.reopens(), 1u);
}

TEST(OwnerFollow, NothingIsDueWhileTheOwnerIsHeardOrWhileThePlantAppliesNobodyElsesNewCommand) {
  OwnerFollow f(kSilence, kRetry);
  EXPECT_FALSE(f.reopen_due(0)) << "no owner yet";
  // Before the reader's first command the plant may apply anyone: nothing to follow yet.
  f.on_state("controller/pt-b", 1, 1 * kMs);
  EXPECT_FALSE(f.reopen_due(50 * kMs));
  fly(&f, "controller/pt-a", 50, 100);
  // The plant applies pt-b (its deadline fired in a stall of pt-a) while pt-a is still heard.
  f.on_state("controller/pt-b", 100, 100 * kMs);
  f.on_command("controller/pt-a", 101 * kMs);
  EXPECT_FALSE(f.reopen_due(104 * kMs)) << "the owner spoke 3 ms ago";
  // The owner's commands are lost to the monitor while the plant applies them: nothing due.
  OwnerFollow g(kSilence, kRetry);
  fly(&g, "controller/pt-a", 0, 10);
  for (std::int64_t t = 10; t < 50; ++t) g.on_state("controller/pt-a", static_cast<std::uint64_t>(t), t * kMs);
  EXPECT_FALSE(g.reopen_due(50 * kMs));
  // The safe action is nobody's, and a state that repeats the other's command applied before
  // the owner's last command is not new.
  OwnerFollow h(kSilence, kRetry);
  h.on_state("controller/pt-b", 7, 0);
  fly(&h, "controller/pt-a", 1, 10);
  h.on_state("safe_action", 0, 12 * kMs);
  h.on_state("", 0, 13 * kMs);
  EXPECT_FALSE(h.reopen_due(30 * kMs));
  h.on_state("controller/pt-a", 9, 31 * kMs);
  h.on_state("controller/pt-b", 7, 32 * kMs);  // pt-b's command 7 again, after pt-a's
  EXPECT_TRUE(h.reopen_due(32 * kMs)) << "a change of the applied controller is new";
}

TEST(OwnerFollow, AReopenedReaderThatGetsNoCommandIsReopenedAgainAfterTheRetryOnlyIfThePlantStillFliesOnAnother) {
  OwnerFollow f(kSilence, kRetry);
  fly(&f, "controller/pt-a", 0, 10);
  f.on_state("controller/pt-b", 20, 20 * kMs);
  ASSERT_TRUE(f.reopen_due(20 * kMs));
  f.reopened(20 * kMs);
  f.on_state("controller/pt-b", 21, 21 * kMs);
  EXPECT_FALSE(f.reopen_due(20 * kMs + kRetry - 1));
  EXPECT_TRUE(f.reopen_due(20 * kMs + kRetry));
  f.reopened(20 * kMs + kRetry);
  // No state since the second re-creation applied a new command: not again.
  EXPECT_FALSE(f.reopen_due(20 * kMs + 3 * kRetry));
  EXPECT_EQ(f.reopens(), 2u);
}

TEST(OwnerFollow, RefusesASilenceThatIsNotPositiveOrNotBelowTheRetry) {
  EXPECT_THROW(OwnerFollow(0, kRetry), std::invalid_argument);
  EXPECT_THROW(OwnerFollow(-kMs, kRetry), std::invalid_argument);
  EXPECT_THROW(OwnerFollow(kSilence, kSilence), std::invalid_argument);
  EXPECT_THROW(OwnerFollow(0), std::invalid_argument);
  // A silence longer than the default retry (a monitor configured with a long deadline period)
  // retries after ten silences.
  OwnerFollow slow(400 * kMs);
  slow.on_command("controller/pt-a", 0);
  slow.on_state("controller/pt-b", 1, 500 * kMs);
  ASSERT_TRUE(slow.reopen_due(500 * kMs));
  slow.reopened(500 * kMs);
  slow.on_state("controller/pt-b", 2, 600 * kMs);
  EXPECT_FALSE(slow.reopen_due(500 * kMs + 4000 * kMs - 1));
  EXPECT_TRUE(slow.reopen_due(500 * kMs + 4000 * kMs));
}

}  // namespace
}  // namespace skyarm::supervision
