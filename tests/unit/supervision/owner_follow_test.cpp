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

/// The plant applies `a`'s commands at 1 kHz; the reader delivers none.
void plant_applies(OwnerFollow* f, const std::string& a, std::int64_t from_ms, std::int64_t to_ms) {
  for (std::int64_t t = from_ms; t < to_ms; ++t) f->on_state(a, static_cast<std::uint64_t>(t), t * kMs);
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
  // AND a second failover (pt-b killed, pt-c takes the plant) is followed the same way
  plant_applies(&f, "controller/pt-c", 410, 420);
  EXPECT_TRUE(f.reopen_due(420 * kMs));
  f.reopened(420 * kMs);
  fly(&f, "controller/pt-c", 425, 500);
  EXPECT_EQ(f.owner(), "controller/pt-c");
  EXPECT_FALSE(f.reopen_due(500 * kMs));
  EXPECT_EQ(f.reopens(), 2u);
}

TEST(OwnerFollow, AHandBackToTheOldOwnerAfterAReopenIsFollowedByItsCommandsNotByAnotherReopen) {
  // pt-a stalls 20 ms: the plant flies pt-b's commands, the reader is re-created; then pt-a
  // (stronger) comes back and takes the new reader as it takes the plant.
  OwnerFollow f(kSilence, kRetry);
  fly(&f, "controller/pt-a", 0, 100);
  plant_applies(&f, "controller/pt-b", 106, 110);
  ASSERT_TRUE(f.reopen_due(110 * kMs));
  f.reopened(110 * kMs);
  fly(&f, "controller/pt-b", 111, 120);
  fly(&f, "controller/pt-a", 120, 300);
  EXPECT_EQ(f.owner(), "controller/pt-a");
  EXPECT_FALSE(f.reopen_due(300 * kMs));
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
  // The owner's commands are lost to this reader while the plant applies them: nothing due.
  OwnerFollow g(kSilence, kRetry);
  fly(&g, "controller/pt-a", 0, 10);
  plant_applies(&g, "controller/pt-a", 10, 50);
  EXPECT_FALSE(g.reopen_due(50 * kMs));
  // The safe action is nobody's, nor is "" (no command yet): a silent owner while the plant
  // flies its safe action is nothing to follow.
  OwnerFollow h(kSilence, kRetry);
  fly(&h, "controller/pt-a", 1, 10);
  h.on_state("safe_action", 0, 12 * kMs);
  h.on_state("", 0, 13 * kMs);
  EXPECT_FALSE(h.reopen_due(30 * kMs));
  // A state that repeats the last applied command of another is not new; a change of the
  // applied controller is.
  OwnerFollow k(kSilence, kRetry);
  k.on_state("controller/pt-b", 7, 0);
  fly(&k, "controller/pt-a", 1, 10);
  EXPECT_FALSE(k.reopen_due(30 * kMs)) << "pt-b's command 7 was applied before pt-a's last command";
  k.on_state("controller/pt-a", 9, 31 * kMs);
  k.on_state("controller/pt-b", 7, 32 * kMs);  // pt-b's command 7 again, after pt-a's
  EXPECT_TRUE(k.reopen_due(32 * kMs));
}

TEST(OwnerFollow, AReopenedReaderThatGetsNoCommandIsReopenedAgainWithABackoffWhileThePlantStillFliesOnAnother) {
  OwnerFollow f(kSilence, kRetry);
  fly(&f, "controller/pt-a", 0, 10);
  f.on_state("controller/pt-b", 20, 20 * kMs);
  ASSERT_TRUE(f.reopen_due(20 * kMs));
  std::int64_t at = 20 * kMs;
  f.reopened(at);
  // The retry doubles after each re-creation that brought no command: 1, 2, 4, ... 32 retries.
  for (std::int64_t wait : {1, 2, 4, 8, 16, 32, 32}) {
    f.on_state("controller/pt-b", static_cast<std::uint64_t>(at), at + kMs);
    EXPECT_FALSE(f.reopen_due(at + wait * kRetry - 1)) << wait;
    ASSERT_TRUE(f.reopen_due(at + wait * kRetry)) << wait;
    at += wait * kRetry;
    f.reopened(at);
  }
  // No state since the last re-creation applied a new command: not again.
  EXPECT_FALSE(f.reopen_due(at + 100 * kRetry));
  // A command resets the backoff: the next failover retries after one retry again.
  fly(&f, "controller/pt-b", at / kMs + 1, at / kMs + 20);
  const std::int64_t t = at + 30 * kMs;
  f.on_state("controller/pt-c", 1, t);
  ASSERT_TRUE(f.reopen_due(t));
  f.reopened(t);
  f.on_state("controller/pt-c", 2, t + kMs);
  EXPECT_TRUE(f.reopen_due(t + kRetry));
  EXPECT_EQ(f.reopens(), 9u);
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
