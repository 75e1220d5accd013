// The profiles file is data the code relies on: every profile topics.h names exists, each
// topic's writer and reader profiles are compatible, and the timing/ownership choices the
// docs state are what Fast DDS actually parsed (it ignores XML mistakes silently).

#include <fastdds/rtps/transport/SocketTransportDescriptor.h>
#include <gtest/gtest.h>

#include "common/recording/raw_topic.h"
#include "common/runtime/participant.h"
#include "tests/integration/test_domain.h"

namespace skyarm {
namespace {

namespace dds = eprosima::fastdds::dds;
using runtime::ClockMode;
using runtime::Participant;

double seconds(const eprosima::fastrtps::Duration_t& d) { return d.seconds + d.nanosec * 1e-9; }

class Profiles : public ::testing::Test {
 protected:
  Participant p_{testing::test_participant(testing::unique_domain(), "profiles")};
};

TEST(Topics, EveryTopicIsFoundByNameAndBoundsItsSerializedSize) {
  for (const auto& t : runtime::kAllTopics) {
    EXPECT_EQ(runtime::find_topic(t.name), &t) << t.name;
    EXPECT_GT(t.max_serialized_size(), 64u) << t.name;  // a header at least
  }
  EXPECT_EQ(runtime::find_topic("skyarm/plant/stat"), nullptr);
  EXPECT_EQ(runtime::find_topic(""), nullptr);
  // What the generated type support allocates: the bound plus the 4-byte encapsulation,
  // rounded up to 4 bytes.
  runtime::Topic<msg::PlantState>::PubSubType state;
  const std::uint32_t state_bound = runtime::find_topic(runtime::topic::kPlantState)->max_serialized_size() + 4;
  EXPECT_LE(state_bound, state.m_typeSize);
  EXPECT_GT(state_bound + 4, state.m_typeSize);
  runtime::Topic<msg::EffectiveConfig>::PubSubType config;
  const std::uint32_t config_bound = runtime::find_topic(runtime::topic::kConfig)->max_serialized_size() + 4;
  EXPECT_LE(config_bound, config.m_typeSize);
  EXPECT_GT(config_bound + 4, config.m_typeSize);
}

TEST_F(Profiles, EveryTopicsProfilesExistAndWriterOffersWhatReaderRequests) {
  for (const auto& t : runtime::kAllTopics) {
    for (auto [w, r] : {std::pair{t.realtime_writer, t.realtime_reader},
                        std::pair{t.lockstep_writer, t.lockstep_reader}}) {
      SCOPED_TRACE(std::string(t.name) + " " + w + " / " + r);
      const dds::DataWriterQos wq = p_.writer_qos(w);
      const dds::DataReaderQos rq = p_.reader_qos(r);
      EXPECT_GE(wq.reliability().kind, rq.reliability().kind);
      EXPECT_GE(wq.durability().kind, rq.durability().kind);
      EXPECT_LE(seconds(wq.deadline().period), seconds(rq.deadline().period));
      EXPECT_EQ(wq.ownership().kind, rq.ownership().kind);
      EXPECT_LE(seconds(wq.liveliness().lease_duration), seconds(rq.liveliness().lease_duration));
    }
  }
}

TEST_F(Profiles, PeriodicDataIsBestEffortKeepLastOneWithA5msDeadline) {
  for (const char* name : {"periodic_writer", "command_writer"}) {
    SCOPED_TRACE(name);
    const auto q = p_.writer_qos(name);
    EXPECT_EQ(q.reliability().kind, dds::BEST_EFFORT_RELIABILITY_QOS);
    EXPECT_EQ(q.history().kind, dds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(q.history().depth, 1);
    EXPECT_DOUBLE_EQ(seconds(q.deadline().period), 0.005);
  }
  for (const char* name : {"periodic_reader", "command_reader"}) {
    SCOPED_TRACE(name);
    const auto q = p_.reader_qos(name);
    EXPECT_EQ(q.history().kind, dds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(q.history().depth, 1);
  }
  // Only the command reader requests the deadline (EXCLUSIVE ownership hands over on it); the
  // periodic reader checks the offered one on arrival (detail::arrival_deadline_ns).
  EXPECT_DOUBLE_EQ(seconds(p_.reader_qos("command_reader").deadline().period), 0.005);
  EXPECT_EQ(p_.reader_qos("periodic_reader").deadline().period, eprosima::fastrtps::c_TimeInfinite);
}

// The loop's topics offer the DEADLINE; the per-step telemetry that only the monitor and the
// recorders read (controller status, truth) offers none: in Fast DDS 2.9.1 each write on a
// deadline writer wakes the event thread (docs/architecture.md, "Deadlines").
TEST_F(Profiles, TheLoopsTopicsOfferTheDeadlineAndTheTelemetryNone) {
  const auto offered = [&](const char* profile) { return p_.writer_qos(profile).deadline().period; };
  EXPECT_DOUBLE_EQ(seconds(offered(runtime::Topic<msg::PlantState>::kRealtimeWriter)), 0.005);
  EXPECT_DOUBLE_EQ(seconds(offered(runtime::Topic<msg::DisturbanceEstimate>::kRealtimeWriter)), 0.005);
  EXPECT_DOUBLE_EQ(seconds(offered(runtime::Topic<msg::ControlCommand>::kRealtimeWriter)), 0.005);
  EXPECT_EQ(offered(runtime::Topic<msg::PlantTruth>::kRealtimeWriter), eprosima::fastrtps::c_TimeInfinite);
  EXPECT_EQ(offered(runtime::Topic<msg::ControllerStatus>::kRealtimeWriter), eprosima::fastrtps::c_TimeInfinite);
  const auto truth = p_.writer_qos(runtime::Topic<msg::PlantTruth>::kRealtimeWriter);
  EXPECT_EQ(truth.reliability().kind, dds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(truth.history().depth, 1);
}

TEST_F(Profiles, CommandsAreExclusiveWithNoLivelinessLeaseAndAKeepLastOneReader) {
  const auto w = p_.writer_qos("command_writer");
  EXPECT_EQ(w.ownership().kind, dds::EXCLUSIVE_OWNERSHIP_QOS);
  EXPECT_EQ(w.ownership_strength().value, 10u);
  // The DEADLINE hands ownership over; a lease would restart a timer per command (2.9.1).
  EXPECT_EQ(w.liveliness().lease_duration, eprosima::fastrtps::c_TimeInfinite);
  EXPECT_DOUBLE_EQ(seconds(w.deadline().period), 0.005);
  for (const char* name : {"command_reader", "lockstep_command_reader"}) {
    const auto r = p_.reader_qos(name);
    EXPECT_EQ(r.ownership().kind, dds::EXCLUSIVE_OWNERSHIP_QOS) << name;
    EXPECT_EQ(r.history().kind, dds::KEEP_LAST_HISTORY_QOS) << name;
    EXPECT_EQ(r.history().depth, 1) << name;
  }
}

TEST_F(Profiles, StatusIsReliableTransientLocalWithAShortHeartbeat) {
  const auto q = p_.writer_qos("status_writer");
  EXPECT_EQ(q.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(q.durability().kind, dds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_LE(seconds(q.reliable_writer_qos().times.heartbeatPeriod), 0.010);
}

// The reference's trajectory segments are sent when the plan changes and must reach a reader
// that matches later (a standby controller, the monitor, a recorder): the status profiles.
TEST_F(Profiles, TheReferenceSegmentsAreReliableTransientLocalInBothModes) {
  using Tp = runtime::Topic<msg::ReferenceSegment>;
  for (ClockMode m : {ClockMode::kRealtime, ClockMode::kLockstep}) {
    const auto w = p_.writer_qos(Tp::writer_profile(m));
    const auto r = p_.reader_qos(Tp::reader_profile(m));
    EXPECT_EQ(w.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(w.durability().kind, dds::TRANSIENT_LOCAL_DURABILITY_QOS);
    EXPECT_EQ(r.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(r.durability().kind, dds::TRANSIENT_LOCAL_DURABILITY_QOS);
    EXPECT_EQ(w.deadline().period, eprosima::fastrtps::c_TimeInfinite);
    // The recorders read it with the topic's own profile, not a best-effort recorder one.
    EXPECT_EQ(recording::recorder_profile(*runtime::find_topic(Tp::kName), m), Tp::reader_profile(m));
  }
}

TEST_F(Profiles, LockstepIsLosslessAndHasNoWallClockTiming) {
  for (const char* name : {"lockstep_writer", "lockstep_command_writer"}) {
    SCOPED_TRACE(name);
    const auto q = p_.writer_qos(name);
    EXPECT_EQ(q.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(q.history().kind, dds::KEEP_ALL_HISTORY_QOS);
    EXPECT_EQ(q.deadline().period, eprosima::fastrtps::c_TimeInfinite);
    EXPECT_EQ(q.liveliness().lease_duration, eprosima::fastrtps::c_TimeInfinite);
  }
  const auto r = p_.reader_qos("lockstep_reader");
  EXPECT_EQ(r.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(r.history().kind, dds::KEEP_ALL_HISTORY_QOS);
}

TEST_F(Profiles, RecordersDoNotUseDataSharingSoTheyKeepTheirOwnDeepHistory) {
  for (const char* name : {"recorder_reader", "recorder_command_reader"}) {
    const auto q = p_.reader_qos(name);
    EXPECT_EQ(q.data_sharing().kind(), dds::OFF) << name;
    EXPECT_GE(q.history().depth, 1000) << name;
  }
}

// Events written once (status, sim control, switch requests, alarms, the configuration) travel
// over a transport, whose late-match heartbeat repairs a lost sample: a data-sharing reader in
// Fast DDS 2.9.1 could miss one for good (the profile's comment, docs/decisions.md).
TEST_F(Profiles, EventWritersAreReliableAndDoNotUseDataSharing) {
  for (const char* name : {"status_writer", "request_writer", "alarm_writer", "config_writer"}) {
    const auto q = p_.writer_qos(name);
    EXPECT_EQ(q.reliability().kind, dds::RELIABLE_RELIABILITY_QOS) << name;
    EXPECT_EQ(q.data_sharing().kind(), dds::OFF) << name;
  }
}

// The guarantee monitor (components/monitor) reads state, estimate and command (and the truth,
// on the telemetry profile, below): each of its readers must match the writer profile of its
// topic (offered deadline <= requested, equal ownership kinds, reliability and durability no
// stronger than offered). The loop's writers offer 5 ms; none of these readers requests it: the
// monitor decides misses on its own clock, and its EXCLUSIVE command reader follows the plant's
// owner by re-creation (common/supervision/owner_follow.h), not by a per-sample DEADLINE timer.
TEST_F(Profiles, MonitorReadersMatchTheirWritersThatOfferTheFiveMillisecondDeadline) {
  for (auto [w, r] : {std::pair{"periodic_writer", "monitor_periodic_reader"},
                      std::pair{"command_writer", "monitor_command_reader"}}) {
    SCOPED_TRACE(std::string(w) + " / " + r);
    const dds::DataWriterQos wq = p_.writer_qos(w);
    const dds::DataReaderQos rq = p_.reader_qos(r);
    EXPECT_DOUBLE_EQ(seconds(wq.deadline().period), 0.005);
    EXPECT_EQ(rq.deadline().period, eprosima::fastrtps::c_TimeInfinite);
    EXPECT_GE(wq.reliability().kind, rq.reliability().kind);
    EXPECT_GE(wq.durability().kind, rq.durability().kind);
    EXPECT_EQ(wq.ownership().kind, rq.ownership().kind);
    EXPECT_LE(seconds(wq.liveliness().lease_duration), seconds(rq.liveliness().lease_duration));
    if (std::string(r).rfind("monitor_", 0) == 0) {
      EXPECT_EQ(rq.data_sharing().kind(), dds::OFF);
    }
  }
  EXPECT_EQ(p_.reader_qos("monitor_command_reader").history().depth, 1);  // upstream #5182
  {
    // The controller's per-step status and the plant's truth reach the monitor on the periodic
    // reader too (UDP, its own history: no data-sharing listener thread woken a thousand times
    // a second).
    const dds::DataWriterQos wq = p_.writer_qos("telemetry_writer");
    const dds::DataReaderQos rq = p_.reader_qos("monitor_periodic_reader");
    EXPECT_GE(wq.reliability().kind, rq.reliability().kind);
    EXPECT_GE(wq.durability().kind, rq.durability().kind);
    EXPECT_EQ(wq.ownership().kind, rq.ownership().kind);
  }
  const auto alarm = p_.writer_qos("alarm_writer");
  EXPECT_EQ(alarm.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(alarm.durability().kind, dds::TRANSIENT_LOCAL_DURABILITY_QOS);
}

TEST(ProfileErrors, AMissingProfileOrFileIsAProfileErrorNamingIt) {
  Participant p(testing::test_participant(testing::unique_domain(), "errors"));
  try {
    (void)p.writer_qos("no_such_profile");
    FAIL() << "expected ProfileError";
  } catch (const runtime::ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_profile"), std::string::npos) << e.what();
  }
  auto o = testing::test_participant(testing::unique_domain(), "x");
  o.profiles_file = "/nonexistent/profiles.xml";
  EXPECT_THROW(Participant{o}, runtime::ProfileError);
  o = testing::test_participant(testing::unique_domain(), "x");
  o.participant_profile = "no_such_participant";
  EXPECT_THROW(Participant{o}, runtime::ProfileError);
  o = testing::test_participant(999, "x");
  EXPECT_THROW(Participant{o}, runtime::ProfileError);
}

TEST(ProfileErrors, TheUdpOnlyParticipantProfileWorks) {
  auto o = testing::test_participant(testing::unique_domain(), "udp");
  o.participant_profile = runtime::profile::kParticipantUdp;
  Participant p(o);
  dds::DomainParticipantQos q = p.native()->get_qos();
  EXPECT_FALSE(q.transport().use_builtin_transports);
  ASSERT_EQ(q.transport().user_transports.size(), 1u);
}

TEST(ProfileErrors, TheRecorderParticipantProfileIsUdpOnlyWithLargeReceiveBuffers) {
  auto o = testing::test_participant(testing::unique_domain(), "recorder");
  o.participant_profile = runtime::profile::kParticipantRecorder;
  Participant p(o);
  dds::DomainParticipantQos q = p.native()->get_qos();
  EXPECT_FALSE(q.transport().use_builtin_transports);
  ASSERT_EQ(q.transport().user_transports.size(), 1u);
  const auto* udp = dynamic_cast<const eprosima::fastdds::rtps::SocketTransportDescriptor*>(
      q.transport().user_transports[0].get());
  ASSERT_NE(udp, nullptr);
  EXPECT_EQ(udp->receiveBufferSize, 4u * 1024 * 1024);
}

}  // namespace
}  // namespace skyarm
