// GIVEN two participants on a private domain WHEN a sample of each SkyArm type is written with
// every field set THEN the reader receives an equal sample, with both the realtime and the
// lockstep profiles of its topic. And: deadline misses are counted on both sides when a
// periodic publisher stops, and never before its first sample.

#include <algorithm>
#include <chrono>
#include <thread>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <gtest/gtest.h>

#include "common/runtime/contract_filter.h"
#include "common/runtime/decimate_filter.h"
#include "common/runtime/participant.h"
#include "tests/integration/test_domain.h"

namespace skyarm {
namespace {

using runtime::ClockMode;
using runtime::Participant;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;
using runtime::Waker;
using runtime::Writer;

std::vector<double> ramp(double base, std::size_t n = 8) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = base + 0.125 * static_cast<double>(i) - 1e-300;
  return v;
}

void fill(msg::SampleHeader& h, std::uint64_t seq) {
  h.seq(seq);
  h.epoch(7);
  h.sim_time(1.234567890123);
  h.source_id("test/source");
  h.state_seq(seq + 1);
  h.reference_seq(seq + 2);
  h.estimate_seq(msg::kNoInput);
  h.command_seq(seq + 4);
}

void fill(msg::PlantState& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.eta(ramp(1));
  m.eta_dot(ramp(2));
  m.eta_ddot(ramp(3));
  m.u_applied(ramp(4));
  m.applied_command_seq(seq);
  m.applied_controller("controller/pt-aftsmc");
  m.applied_command_age(0.00123);
  m.saturated(true);
}
void fill(msg::PlantTruth& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.delta(ramp(5));
}
void fill(msg::PlantStatus& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.mode(msg::PLANT_SAFE);
  m.steps(12345);
  m.commands_applied(12000);
  m.commands_rejected(3);
  m.command_deadline_misses(2);
  m.loop_latency_p50(1e-4);
  m.loop_latency_p99(2e-4);
  m.loop_latency_max(3e-3);
  m.owner("controller/pt-aftsmc");
  m.owner_changes(2);
  m.commands_rejected_stale(4);
  m.last_switch_from("controller/ftsmc");
  m.last_switch_to("controller/pt-aftsmc");
  m.last_switch_request_id(5);
  m.last_switch_time(2.5e-3);
  m.last_switch_gap(1.5e-3);
  m.last_switch_jump(0.75);
  m.step_change_p50(0.05);
  m.step_change_p99(0.5);
  m.max_command_gap(4e-3);
}
void fill(msg::ReferenceSegment& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.t_start(1.5);
  m.constant(ramp(6));
  for (std::uint16_t i = 0; i < 3; ++i) {
    msg::ReferenceTerm t;
    t.coordinate(i);
    t.amplitude(20.0 + i);
    t.omega(1.0);
    t.phase(-0.5 * i);
    t.decay(0.25 * i);
    m.terms().push_back(t);
  }
}
void fill(msg::DisturbanceEstimate& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.delta_hat(ramp(9));
  m.s(ramp(10));
}
void fill(msg::ObserverStatus& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.tc1(8);
  m.t0(0.5);
  m.sigma(2);
  m.mode("measured");
}
void fill(msg::ControlCommand& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.u(ramp(11));
  m.controller_id("controller/a");
  m.law("pt-aftsmc");
}
void fill(msg::ControllerStatus& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.controller_id("controller/a");
  m.law("aftsmc");
  m.active(true);
  m.strength(20);
  m.rho(1.5);
  m.surface_norm(0.25);
  m.tc2(8);
  m.tc3(2);
  m.t0(0.1);
  m.u(ramp(12));
  m.shadow(true);
  m.computing(true);
  m.switch_request_id(6);
  m.stalls(1);
  m.takeover_time(3.25);
  m.reference_time(0.1015);
}
void fill(msg::SimControl& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.command(msg::SIM_PAUSE);
  m.new_epoch(9);
}
void fill(msg::SwitchRequest& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.request_id(77);
  m.controller_id("controller/pt-aftsmc");
}
void fill(msg::MonitorAlarm& m, std::uint64_t seq) {
  fill(m.header(), seq);
  m.alarm_id(3);
  m.kind(msg::ALARM_PROMISE_BROKEN);
  m.cause(msg::CAUSE_LATENCY);
  m.subject("controller/pt-aftsmc");
  m.writer("plant");
  m.value(0.2);
  m.bound(0.01);
  m.t_check(10.0);
  m.detail("tracking error 0.2 > 0.01 at t0 + Tc2 + Tc3");
}

template <class T>
void expect_round_trip(ClockMode mode) {
  const int domain = testing::unique_domain();
  Participant pub(testing::test_participant(domain, "pub"));
  Participant sub(testing::test_participant(domain, "sub"));
  Waker waker;
  Reader<T> reader(sub, mode, &waker, ReaderMode::kLatest);
  Writer<T> writer(pub, mode);

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while ((writer.matched() < 1 || reader.matched() < 1) && std::chrono::steady_clock::now() < deadline) {
    waker.wait_for_change(waker.generation(), std::chrono::milliseconds(10));
  }
  ASSERT_GE(writer.matched(), 1) << runtime::Topic<T>::kName << " never matched";

  T sent;
  fill(sent, 42);
  Received<T> got;
  std::uint64_t seen = 0;
  bool received = false;
  // Best-effort profiles may drop a sample: resend until one arrives.
  while (!received && std::chrono::steady_clock::now() < deadline) {
    ASSERT_TRUE(writer.write(sent));
    const auto g = waker.generation();
    received = reader.take_newer(&got, &seen);
    if (!received) {
      waker.wait_for_change(g, std::chrono::milliseconds(20));
      received = reader.take_newer(&got, &seen);
    }
  }
  ASSERT_TRUE(received) << runtime::Topic<T>::kName << ": nothing received";
  // write() stamped the publish time on `sent` too.
  EXPECT_GT(got.sample.header().publish_time_ns(), 0);
  EXPECT_TRUE(got.sample == sent) << runtime::Topic<T>::kName << ": received sample differs";
  EXPECT_GT(got.receive_ns, 0);
}

template <class T>
class RoundTrip : public ::testing::Test {};
using MessageTypes =
    ::testing::Types<msg::PlantState, msg::PlantTruth, msg::PlantStatus, msg::ReferenceSegment,
                     msg::DisturbanceEstimate, msg::ObserverStatus, msg::ControlCommand,
                     msg::ControllerStatus, msg::SimControl, msg::SwitchRequest, msg::MonitorAlarm>;
TYPED_TEST_SUITE(RoundTrip, MessageTypes);

TYPED_TEST(RoundTrip, RealtimeProfilesDeliverAnEqualSample) { expect_round_trip<TypeParam>(ClockMode::kRealtime); }
TYPED_TEST(RoundTrip, LockstepProfilesDeliverAnEqualSample) { expect_round_trip<TypeParam>(ClockMode::kLockstep); }

// The writer offers DEADLINE 5 ms and Fast DDS counts its misses; the state reader requests
// none and counts, on its own clock, the offered periods missed between two arrivals
// (detail::arrival_deadline_ns); the command reader requests its own (ownership needs it).
TEST(Deadline, TheWriterCountsMissesAndTheReaderCountsTheOfferedPeriodsMissedBetweenArrivals) {
  const int domain = testing::unique_domain();
  Participant pub(testing::test_participant(domain, "pub"));
  Participant sub(testing::test_participant(domain, "sub"));
  Waker waker;
  Reader<msg::PlantState> reader(sub, ClockMode::kRealtime, &waker, ReaderMode::kLatest);
  Writer<msg::PlantState> writer(pub, ClockMode::kRealtime);
  EXPECT_EQ(reader.arrival_deadline_ns(), 5'000'000);
  EXPECT_EQ(Reader<msg::ControlCommand>(sub, ClockMode::kRealtime, nullptr, ReaderMode::kLatest).arrival_deadline_ns(), 0)
      << "the command reader requests a DDS deadline of its own";
  EXPECT_EQ(Reader<msg::PlantState>(sub, ClockMode::kLockstep, nullptr, ReaderMode::kLatest).arrival_deadline_ns(), 0)
      << "lockstep offers no deadline";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while ((writer.matched() < 1 || reader.matched() < 1) && std::chrono::steady_clock::now() < deadline) {
    waker.wait_for_change(waker.generation(), std::chrono::milliseconds(10));
  }
  ASSERT_GE(reader.matched(), 1);

  // GIVEN matched endpoints and no sample yet: no deadline runs on either side.
  std::this_thread::sleep_for(std::chrono::milliseconds(30));  // 6 deadline periods
  EXPECT_EQ(writer.deadline_missed(), 0u);
  EXPECT_EQ(reader.deadline_missed(), 0u);

  // WHEN the writer publishes, stops for 60 ms (12 periods of 5 ms), then publishes again.
  msg::PlantState s;
  fill(s, 0);
  const auto publish = [&](std::uint64_t seq) {
    s.header().seq(seq);
    writer.write(s);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (reader.received() <= seq && std::chrono::steady_clock::now() < until) {
      waker.wait_for_change(waker.generation(), std::chrono::milliseconds(5));
    }
  };
  publish(0);
  ASSERT_GE(reader.received(), 1u);
  const std::uint64_t before = reader.deadline_missed();
  const auto quiet_until = std::chrono::steady_clock::now() + std::chrono::milliseconds(60);
  while (std::chrono::steady_clock::now() < quiet_until) {
    waker.wait_for_change(waker.generation(), quiet_until);
  }
  // THEN the writer's timer counted misses during the silence (its event thread may run late on
  // a loaded host: up to 1 s more of silence is allowed for it) ...
  const auto writer_until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (writer.deadline_missed() == 0 && std::chrono::steady_clock::now() < writer_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GE(writer.deadline_missed(), 1u);
  EXPECT_EQ(reader.deadline_missed(), before) << "the reader counts a silence when it ends";
  publish(1);
  ASSERT_GE(reader.received(), 2u);
  // ... and the reader, at the next arrival, every whole period of the >= 60 ms gap.
  EXPECT_GE(reader.deadline_missed() - before, 12u);
}

/// What a filtered reader got: the header seq of each sample, and what its DDS counted lost.
struct DecimatedRun {
  std::vector<std::uint64_t> seqs;
  std::int32_t lost = 0;
};
/// Takes what `reader` holds and what its DDS counted lost, then deletes it.
template <class T>
DecimatedRun take_run(Participant& sub, eprosima::fastdds::dds::DataReader* reader) {
  DecimatedRun out;
  T m;
  eprosima::fastdds::dds::SampleInfo info;
  while (reader->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) out.seqs.push_back(m.header().seq());
  }
  eprosima::fastdds::dds::SampleLostStatus lost;
  reader->get_sample_lost_status(lost);
  out.lost = lost.total_count;
  runtime::detail::delete_reader(sub, reader);
  return out;
}

/// Writes 200 states (RTPS sequence numbers 1..200) to a reader of every tenth sample
/// (runtime::kDecimateFilter, as the bridge reads the per-step topics).
DecimatedRun decimated_run(bool over_udp) {
  const int domain = testing::unique_domain();
  runtime::ParticipantOptions po = testing::test_participant(domain, "pub"), so = testing::test_participant(domain, "sub");
  po.shared_memory = so.shared_memory = !over_udp;
  Participant pub(po);
  Participant sub(so);
  Waker waker;
  Writer<msg::PlantState> writer(pub, ClockMode::kRealtime, {}, -1, &waker);
  using Tp = runtime::Topic<msg::PlantState>;
  namespace dds = eprosima::fastdds::dds;
  dds::DataReader* reader = runtime::detail::create_reader(sub, Tp::kName, dds::TypeSupport(new Tp::PubSubType()),
                                                           runtime::profile::kRecorderReader, nullptr,
                                                           runtime::ReaderFilter::every(10));
  EXPECT_EQ(reader->get_topicdescription()->get_name(), std::string(Tp::kName) + "/every_10");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (writer.matched() < 1 && std::chrono::steady_clock::now() < deadline) {
    waker.wait_for_change(waker.generation(), std::chrono::milliseconds(10));
  }
  EXPECT_GE(writer.matched(), 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the reader's side matches too
  msg::PlantState m;
  fill(m, 0);
  for (std::uint64_t i = 0; i < 200; ++i) {
    m.header().seq(i);
    EXPECT_TRUE(writer.write(m));
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return take_run<msg::PlantState>(sub, reader);
}

// Between processes (here: UDP between two participants, intraprocess delivery off) the writer
// evaluates the filter and sends only what passes; in one process Fast DDS 2.9.1 delivers every
// sample and the reader passes every tenth arrival. Either way each writer's tenth writes.
TEST(Decimation, AReaderOfEveryTenthSampleGetsEachWritersTenthWritesAndNothingElse) {
  EXPECT_TRUE(runtime::decimate_passes(30, 10));
  EXPECT_FALSE(runtime::decimate_passes(31, 10));
  EXPECT_TRUE(runtime::decimate_passes(31, 1));
  const DecimatedRun local = decimated_run(false);
  EXPECT_EQ(local.seqs.size(), 20u);
  for (const std::uint64_t seq : local.seqs) EXPECT_EQ((seq + 1) % 10, 0u) << "write " << seq + 1 << " passed";
  EXPECT_EQ(local.lost, 0) << "in one process every sample reaches the reader";

  auto library = eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings();
  const auto saved = library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  const DecimatedRun remote = decimated_run(true);
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(saved);
  for (const std::uint64_t seq : remote.seqs) EXPECT_EQ((seq + 1) % 10, 0u) << "write " << seq + 1 << " passed";
  EXPECT_GE(remote.seqs.size(), 15u) << "of 20 (best effort over UDP: a few may be lost on a loaded host)";
  EXPECT_LE(remote.seqs.size(), 20u);
  EXPECT_GE(remote.lost, 150) << remote.lost << ": the writer filtered: the reader saw the gaps of what it never sent";
}

msg::ControllerStatus contract_status(bool active, std::uint32_t epoch, double t0) {
  msg::ControllerStatus m;
  m.header().epoch(epoch);
  m.controller_id("controller/a");
  m.law("pt-aftsmc");
  m.active(active);
  m.tc2(1.0);
  m.tc3(1.5);
  m.t0(t0);
  return m;
}

// GIVEN the monitor's rule for controller statuses
// THEN a standby's never passes, an active one's passes when its contract (id, epoch, Tc2, Tc3,
// t0) changes, and with a refresh also at every refresh-th sequence number; rho and the rest
// of the per-step telemetry never make a change.
TEST(ContractFilter, TheRuleKeepsTheActiveControllersContractChangesAndTheRefreshes) {
  runtime::ContractChanges changes;
  EXPECT_FALSE(changes(contract_status(false, 1, 0.0)));
  EXPECT_TRUE(changes(contract_status(true, 1, 0.0)));
  msg::ControllerStatus same = contract_status(true, 1, 0.0);
  same.rho(7.0);
  same.surface_norm(0.3);
  EXPECT_FALSE(changes(same, 100));  // no refresh: never a repeat
  EXPECT_TRUE(changes(contract_status(true, 2, 0.0)));    // epoch
  EXPECT_TRUE(changes(contract_status(true, 2, 0.25)));   // t0
  msg::ControllerStatus tc = contract_status(true, 2, 0.25);
  tc.tc3(2.0);
  EXPECT_TRUE(changes(tc));                               // Tc3
  msg::ControllerStatus other = tc;
  other.controller_id("controller/b");
  EXPECT_TRUE(changes(other));                            // another owner, the same contract
  EXPECT_FALSE(changes(other));

  runtime::ContractChanges refreshed(50);
  EXPECT_TRUE(refreshed(contract_status(true, 1, 0.0), 1));
  EXPECT_FALSE(refreshed(contract_status(true, 1, 0.0), 49));
  EXPECT_TRUE(refreshed(contract_status(true, 1, 0.0), 50));
  EXPECT_FALSE(refreshed(contract_status(false, 1, 0.0), 100));  // a standby is never refreshed
}

/// Writes 200 controller statuses (RTPS sequence numbers 1..200): active with contract A for
/// header seq 0..129, contract B (a new epoch) for 130..179, standby for 180..199, to two
/// readers (the monitor's profile) of one filtered topic: the contract's changes with a refresh
/// every 50. Returns, per reader, the header seq of what arrived and what its DDS counted lost.
std::vector<DecimatedRun> contract_run(bool over_udp) {
  const int domain = testing::unique_domain();
  runtime::ParticipantOptions po = testing::test_participant(domain, "controller"),
                              so = testing::test_participant(domain, "monitor");
  po.shared_memory = so.shared_memory = !over_udp;
  Participant pub(po);
  Participant sub(so);
  Waker waker;
  Writer<msg::ControllerStatus> writer(pub, ClockMode::kRealtime, {}, -1, &waker);
  using Tp = runtime::Topic<msg::ControllerStatus>;
  namespace dds = eprosima::fastdds::dds;
  std::vector<dds::DataReader*> readers;
  for (int r = 0; r < 2; ++r) {
    readers.push_back(runtime::detail::create_reader(sub, Tp::kName, dds::TypeSupport(new Tp::PubSubType()),
                                                     "monitor_periodic_reader", nullptr,
                                                     runtime::ReaderFilter::contract_changes(50)));
    EXPECT_EQ(readers.back()->get_topicdescription()->get_name(), std::string(Tp::kName) + "/contract_changes_50");
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (writer.matched() < 2 && std::chrono::steady_clock::now() < deadline) {
    waker.wait_for_change(waker.generation(), std::chrono::milliseconds(10));
  }
  EXPECT_GE(writer.matched(), 2);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the readers' side matches too
  for (std::uint64_t i = 0; i < 200; ++i) {
    msg::ControllerStatus m = contract_status(i < 180, i < 130 ? 1 : 2, i < 130 ? 0.0 : 0.13);
    m.header().seq(i);
    m.rho(static_cast<double>(i));  // per-step telemetry changes every step
    EXPECT_TRUE(writer.write(m));
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::vector<DecimatedRun> out;
  for (dds::DataReader* reader : readers) out.push_back(take_run<msg::ControllerStatus>(sub, reader));
  return out;
}

// Between processes (UDP between two participants, intraprocess delivery off) the controller
// evaluates each of the monitor's readers' filters and sends it only the first status, the new
// contract and the refreshes; in one process each reader applies the same rule on arrival, each
// with its own state although they share the filtered topic.
TEST(ContractFilter, TheMonitorsStatusReaderGetsTheContractsChangesAndRefreshesOnly) {
  const std::vector<std::uint64_t> expected{0, 49, 99, 130, 149};
  for (const DecimatedRun& local : contract_run(false)) {
    EXPECT_EQ(local.seqs, expected);
    EXPECT_EQ(local.lost, 0) << "in one process every status reaches the reader, which filters";
  }

  auto library = eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings();
  const auto saved = library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  const std::vector<DecimatedRun> remote_runs = contract_run(true);
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(saved);
  for (const DecimatedRun& remote : remote_runs) {
    for (const std::uint64_t seq : remote.seqs) {
      EXPECT_NE(std::find(expected.begin(), expected.end(), seq), expected.end()) << "status " << seq << " passed";
    }
    ASSERT_GE(remote.seqs.size(), 3u) << "of 5 (best effort over UDP: one may be lost on a loaded host)";
    // The reader counts as lost the gaps before the last status it got (RTPS seq = header seq
    // + 1): what the writer filtered out, never 0 when it did.
    const std::int32_t last = static_cast<std::int32_t>(remote.seqs.back()) + 1;
    EXPECT_GE(last, 100);
    EXPECT_GE(remote.lost, last - static_cast<std::int32_t>(remote.seqs.size()) - 1)
        << remote.lost << ": the writer filtered: the reader saw the gaps of what it never sent";
  }
}

// A filter of another type, a refresh of 0 or an expression that is not one are refused, each
// with an error before any reader exists.
TEST(ContractFilter, IsRefusedOnAnotherTypeAndForABadRefresh) {
  Participant p(testing::test_participant(testing::unique_domain(), "contract-errors"));
  namespace dds = eprosima::fastdds::dds;
  EXPECT_THROW((void)runtime::ReaderFilter::contract_changes(0), std::invalid_argument);
  using State = runtime::Topic<msg::PlantState>;
  EXPECT_THROW((void)runtime::detail::create_reader(p, State::kName, dds::TypeSupport(new State::PubSubType()),
                                                    "monitor_periodic_reader", nullptr,
                                                    runtime::ReaderFilter::contract_changes(50)),
               runtime::DdsError);
  using Status = runtime::Topic<msg::ControllerStatus>;
  dds::Topic* topic = p.topic(Status::kName, dds::TypeSupport(new Status::PubSubType()));
  for (const char* bad : {"0", "-3", "fifty", "2000000"}) {
    EXPECT_EQ(p.native()->create_contentfilteredtopic(std::string("bad_") + bad, topic, bad, {},
                                                      runtime::kContractFilter),
              nullptr)
        << bad;
  }
}

// GIVEN a participant without shared memory (ParticipantOptions::shared_memory = false, the
// components' --no-shared-memory) and a default one on the same host
// WHEN they exchange states both ways
// THEN every endpoint of the first has data sharing off, its only transport is UDPv4, and
// samples still pass both ways (in one process possibly by intraprocess delivery; the e2e
// hot-swap tests run it across processes).
TEST(NoSharedMemory, UdpOnlyDataSharingOffAndStillTalksToADefaultParticipant) {
  const int domain = testing::unique_domain();
  runtime::ParticipantOptions lone = testing::test_participant(domain, "test/no-shm");
  lone.shared_memory = false;
  Participant a(lone);
  Participant b(testing::test_participant(domain, "test/default"));
  Waker wa, wb;
  Writer<msg::PlantState> wa_state(a, ClockMode::kRealtime, {}, -1, &wa);
  Reader<msg::PlantState> ra_state(a, ClockMode::kRealtime, &wa, ReaderMode::kQueue, runtime::profile::kRecorderReader);
  Writer<msg::PlantState> wb_state(b, ClockMode::kRealtime, {}, -1, &wb);
  Reader<msg::PlantState> rb_state(b, ClockMode::kRealtime, &wb, ReaderMode::kQueue, runtime::profile::kRecorderReader);

  EXPECT_EQ(wa_state.native()->get_qos().data_sharing().kind(), eprosima::fastdds::dds::OFF);
  EXPECT_EQ(ra_state.native()->get_qos().data_sharing().kind(), eprosima::fastdds::dds::OFF);
  EXPECT_NE(wb_state.native()->get_qos().data_sharing().kind(), eprosima::fastdds::dds::OFF);
  const auto transport = a.native()->get_qos().transport();
  EXPECT_FALSE(transport.use_builtin_transports);
  ASSERT_EQ(transport.user_transports.size(), 1u);
  EXPECT_NE(dynamic_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(transport.user_transports[0].get()),
            nullptr);

  // Both ways: a's state reaches b's reader and b's reaches a's (each reader also hears its own
  // participant's writer; the source id tells them apart).
  msg::PlantState sa, sb;
  fill(sa, 1);
  sa.header().source_id("test/no-shm");
  fill(sb, 2);
  sb.header().source_id("test/default");
  bool a_got_b = false, b_got_a = false;
  std::vector<msg::PlantState> got;
  auto heard = [&](Reader<msg::PlantState>& r, const char* from) {
    got.clear();
    r.take_all(&got);
    for (const auto& s : got) {
      if (s.header().source_id().to_string() == from) return true;
    }
    return false;
  };
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!(a_got_b && b_got_a) && std::chrono::steady_clock::now() < until) {
    wa_state.write(sa);
    wb_state.write(sb);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    a_got_b = heard(ra_state, "test/default") || a_got_b;
    b_got_a = heard(rb_state, "test/no-shm") || b_got_a;
  }
  EXPECT_TRUE(a_got_b) << "the participant without shared memory received nothing";
  EXPECT_TRUE(b_got_a) << "the default participant received nothing from the one without shared memory";
}

}  // namespace
}  // namespace skyarm
