/// FailoverPolicy (common/supervision/failover_policy.h): who may write the command stream,
/// driven by peer statuses, the plant's applied controller and its applied command age.

#include "common/supervision/failover_policy.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace skyarm::supervision {
namespace {

using std::chrono::milliseconds;
using std::chrono::microseconds;

FailoverConfig config() {
  FailoverConfig c;
  c.peer_timeout = milliseconds(100);
  c.confirm_time = milliseconds(20);
  return c;
}

constexpr Duration kAge = microseconds(1300);  // a healthy owner's applied command age

TEST(FailoverPolicy, RejectsAConfirmTimeThatIsNotPositiveOrNotBelowThePeerTimeout) {
  FailoverConfig c = config();
  c.confirm_time = Duration{0};
  EXPECT_THROW(FailoverPolicy("controller/a", "ftsmc", 10, c), std::invalid_argument);
  c.confirm_time = milliseconds(100);
  try {
    FailoverPolicy p("controller/a", "ftsmc", 10, c);
    FAIL() << "no error for confirm_time == peer_timeout";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("peer_timeout"), std::string::npos) << e.what();
  }
  c.confirm_time = milliseconds(99);
  EXPECT_NO_THROW(FailoverPolicy("controller/a", "ftsmc", 10, c));
}

TEST(FailoverPolicy, TheOwnerAndTheStrongestWrite) {
  FailoverPolicy p("controller/a", "ftsmc", 30, config());
  const Duration now = milliseconds(1000);
  p.on_peer("controller/b", "pt-aftsmc", 20, now);
  // Before the loop closed: the strongest writes.
  EXPECT_EQ(p.decide("", Duration{0}, now).reason, WriteReason::kStrongest);
  EXPECT_TRUE(p.decide("controller/a", kAge, now).write);
  EXPECT_EQ(p.decide("controller/a", kAge, now).reason, WriteReason::kOwner);
  // A weaker one does not write before the loop closed.
  FailoverPolicy weak("controller/b", "pt-aftsmc", 20, config());
  weak.on_peer("controller/a", "ftsmc", 30, now);
  EXPECT_FALSE(weak.decide("", Duration{0}, now).write);
}

TEST(FailoverPolicy, AnotherLawWaitsForTheConfirmationTime) {
  FailoverPolicy p("controller/b", "pt-aftsmc", 20, config());
  Duration now = milliseconds(1000);
  p.on_peer("controller/a", "ftsmc", 30, now);
  // The owner is live: withheld, whatever Fast DDS's deadline says.
  EXPECT_FALSE(p.decide("controller/a", kAge, now).write);
  EXPECT_EQ(p.decide("controller/a", kAge, now).reason, WriteReason::kWithheld);
  // The owner went silent (SIGKILL): the plant holds its last command, the age grows.
  now += milliseconds(6);
  EXPECT_FALSE(p.decide("controller/a", milliseconds(6), now).write) << "past the deadline, not confirmed";
  now += milliseconds(14);
  EXPECT_FALSE(p.decide("controller/a", milliseconds(20), now).write) << "confirm_time itself is not past it";
  now += milliseconds(1);
  const Decision d = p.decide("controller/a", milliseconds(21), now);
  EXPECT_TRUE(d.write);
  EXPECT_EQ(d.reason, WriteReason::kConfirmedSilence);
  // It took over: the plant applies its commands.
  EXPECT_EQ(p.decide("controller/b", kAge, now + milliseconds(2)).reason, WriteReason::kOwner);
}

TEST(FailoverPolicy, AStarvedOwnerWhoseLateCommandsStillArriveIsNotSilent) {
  FailoverPolicy p("controller/b", "pt-aftsmc", 20, config());
  Duration now = milliseconds(1000);
  // The owner computes from states 25 ms old (starved), but its statuses keep arriving.
  for (int i = 0; i < 100; ++i, now += milliseconds(1)) {
    p.on_peer("controller/a", "ftsmc", 30, now - milliseconds(2));
    ASSERT_FALSE(p.decide("controller/a", milliseconds(25), now).write) << i;
  }
  // Its statuses stop too: silent on both clocks.
  EXPECT_FALSE(p.decide("controller/a", milliseconds(25), now + milliseconds(17)).write);
  EXPECT_TRUE(p.decide("controller/a", milliseconds(25), now + milliseconds(19)).write);
}

TEST(FailoverPolicy, AnOwnerThatComesBackStopsTheConfirmedTakeover) {
  FailoverPolicy p("controller/b", "pt-aftsmc", 20, config());
  const Duration now = milliseconds(1000);
  p.on_peer("controller/a", "ftsmc", 30, now);
  EXPECT_TRUE(p.decide("controller/a", milliseconds(25), now + milliseconds(25)).write);
  // A fresh command of the owner applied again (it was only starved): back to withheld.
  p.on_peer("controller/a", "ftsmc", 30, now + milliseconds(26));
  EXPECT_FALSE(p.decide("controller/a", kAge, now + milliseconds(27)).write);
}

TEST(FailoverPolicy, ASameLawStandbyWritesAlwaysForTakeoverAtTheDeadline) {
  FailoverPolicy p("controller/pt-b", "pt-aftsmc", 10, config());
  const Duration now = milliseconds(1000);
  p.on_peer("controller/pt-a", "pt-aftsmc", 30, now);
  const Decision d = p.decide("controller/pt-a", kAge, now);
  EXPECT_TRUE(d.write);
  EXPECT_EQ(d.reason, WriteReason::kSameLaw);
}

TEST(FailoverPolicy, AnUnknownOwnerCountsAsAnotherLaw) {
  FailoverPolicy p("controller/b", "pt-aftsmc", 20, config());
  const Duration now = milliseconds(1000);
  p.on_peer("controller/a", "pt-aftsmc", 30, now);
  EXPECT_FALSE(p.decide("controller/x", kAge, now).write);
  EXPECT_TRUE(p.decide("controller/x", milliseconds(21), now).write);
}

TEST(FailoverPolicy, ARestartedWeakerControllerOfAnotherLawNeverWritesBesideALiveOwner) {
  // The SIGKILL scenario: FTSMC restarted at strength 10 while PT-AFTSMC (20) owns the stream.
  FailoverPolicy p("controller/ftsmc", "ftsmc", 10, config());
  Duration now = milliseconds(5000);
  for (int i = 0; i < 1000; ++i, now += milliseconds(1)) {
    p.on_peer("controller/pt-aftsmc", "pt-aftsmc", 20, now);
    // Any age up to the confirmation time: a late owner, a Fast DDS deadline event.
    const Duration age = microseconds(500 + (i * 37) % 19000);
    ASSERT_FALSE(p.decide("controller/pt-aftsmc", age, now).write) << "step " << i;
  }
}

TEST(FailoverPolicy, StrongestAfterTheStrongerPeerTimesOutOrAfterASwitch) {
  FailoverPolicy p("controller/b", "pt-aftsmc", 20, config());
  const Duration t0 = milliseconds(1000);
  p.on_peer("controller/a", "ftsmc", 30, t0);
  EXPECT_FALSE(p.strongest(t0 + milliseconds(99)));
  EXPECT_TRUE(p.strongest(t0 + milliseconds(100)));
  EXPECT_FALSE(p.strongest(t0 + milliseconds(100), milliseconds(50))) << "extra time (a stall) keeps it live";
  // `skyarm switch`: the strength becomes the largest known + 1.
  EXPECT_EQ(p.max_known_strength(), 30);
  EXPECT_FALSE(p.above_all_known());
  p.set_strength(p.max_known_strength() + 1);
  EXPECT_TRUE(p.above_all_known());
  EXPECT_FALSE(p.decide("controller/a", kAge, t0 + milliseconds(1)).write) << "strongest, but not requested";
  p.on_switch_request();
  const Decision d = p.decide("controller/a", kAge, t0 + milliseconds(1));
  EXPECT_TRUE(d.write);
  EXPECT_EQ(d.reason, WriteReason::kStrongest);
}

TEST(FailoverPolicy, AStrongerStandbyOfAnotherLawDoesNotTakeTheStreamFromALiveSameLawTakeover) {
  // pt-a (30) died, its hot standby pt-b (10) took over at the deadline; FTSMC (20) becomes the
  // strongest once pt-a's status is older than peer_timeout, and must still wait.
  FailoverPolicy p("controller/ftsmc", "ftsmc", 20, config());
  const Duration t0 = milliseconds(1000);
  p.on_peer("controller/pt-a", "pt-aftsmc", 30, t0);
  for (Duration now = t0; now < t0 + milliseconds(500); now += milliseconds(1)) {
    p.on_peer("controller/pt-b", "pt-aftsmc", 10, now);
    ASSERT_FALSE(p.decide("controller/pt-b", kAge, now).write) << (now - t0).count();
  }
  EXPECT_TRUE(p.strongest(t0 + milliseconds(500)));
}

TEST(FailoverPolicy, PlantSafeActionLetsEveryStandbyWrite) {
  FailoverPolicy p("controller/b", "pt-aftsmc", 20, config());
  const Duration now = milliseconds(1000);
  p.on_peer("controller/a", "ftsmc", 30, now);
  EXPECT_EQ(p.decide(FailoverPolicy::kSafeAction, Duration{0}, now).reason, WriteReason::kPlantSafe);
}

TEST(FailoverPolicy, StrongestLivePeerAndOwnStatusesIgnored) {
  FailoverPolicy p("controller/b", "pt-aftsmc", 20, config());
  const Duration now = milliseconds(1000);
  EXPECT_EQ(p.strongest_live_peer(now), -1);
  p.on_peer("controller/b", "pt-aftsmc", 99, now);  // its own status, echoed
  EXPECT_TRUE(p.peers().empty());
  p.on_peer("controller/a", "ftsmc", 30, now);
  p.on_peer("controller/c", "aftsmc", 40, now - milliseconds(200));
  EXPECT_EQ(p.strongest_live_peer(now), 30);
  EXPECT_EQ(p.strongest_live_peer(now, milliseconds(150)), 40);
  EXPECT_EQ(p.max_known_strength(), 40);
}

}  // namespace
}  // namespace skyarm::supervision
