// Runtime pieces without the network: histogram percentiles, the timer's bookkeeping, the waker,
// the startup wait's timeout message, message conversion checks.

#include <sched.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <atomic>
#include <future>
#include <limits>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include <fastdds/rtps/resources/TimedEvent.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <gtest/gtest.h>

#include "common/convert/convert.h"
#include "common/runtime/clock.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/startup.h"
#include "tests/integration/test_domain.h"

namespace skyarm {
namespace {

TEST(PeriodicTimer, TicksAreConsecutiveAndLatenessIsRecordedForEach) {
  runtime::PeriodicTimer timer(1'000'000);
  timer.start();
  for (int i = 0; i < 20; ++i) EXPECT_EQ(timer.wait_next(), i);
  EXPECT_EQ(timer.lateness().count(), 20u);
  EXPECT_GE(runtime::monotonic_ns(), timer.due_ns(19));
  EXPECT_THROW(runtime::PeriodicTimer(0), std::invalid_argument);
}

TEST(Clock, ConfiguredSecondsBecomeTheNearestNanosecondAndBack) {
  EXPECT_EQ(runtime::from_seconds(0.001).count(), 1'000'000);
  EXPECT_EQ(runtime::from_seconds(0.2).count(), 200'000'000);
  EXPECT_EQ(runtime::from_seconds(0.0000000016).count(), 2);  // rounded, not truncated
  EXPECT_EQ(runtime::from_seconds(-0.5).count(), -500'000'000);
  EXPECT_DOUBLE_EQ(runtime::to_seconds(1'500'000), 0.0015);
  EXPECT_DOUBLE_EQ(runtime::to_seconds(runtime::from_seconds(2.5).count()), 2.5);
}

TEST(PeriodicTimer, AStallLongerThanTheCatchUpLimitSkipsTicksAndCountsThem) {
  runtime::PeriodicTimer timer(1'000'000, 5);
  timer.start_at(runtime::monotonic_ns() - 50'000'000);  // 50 periods behind
  const auto first = timer.wait_next();
  EXPECT_GE(first, 45);
  EXPECT_GE(timer.skipped_ticks(), 45u);
}

namespace {
int priority_of(pid_t tid) {
  sched_param sp{};
  if (sched_getscheduler(tid) != SCHED_FIFO || sched_getparam(tid, &sp) != 0) return 0;
  return sp.sched_priority;
}
}  // namespace

// scheduling.dds_priority: a participant's own threads (its event thread, where every timer
// runs, among them) run at dds_priority; the thread that created it is back at the process's
// priority, and the thread that delivers a best-effort reader's samples (here UDPv4's receive
// thread, created with the participant) is raised to it on the first sample.
TEST(DdsThreadPriority, FastDdsThreadsRunBelowTheProcessAndTheLoopsDeliveryThreadIsRaised) {
  // Both participants are in this process: without intraprocess delivery the state crosses
  // UDPv4 as between two processes (the writer's thread would deliver it otherwise).
  using eprosima::fastrtps::xmlparser::XMLProfileManager;
  const eprosima::fastrtps::LibrarySettingsAttributes library = XMLProfileManager::library_settings();
  eprosima::fastrtps::LibrarySettingsAttributes no_intraprocess = library;
  no_intraprocess.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  XMLProfileManager::library_settings(no_intraprocess);
  runtime::SchedulingOptions o;
  o.policy = runtime::SchedPolicy::kFifo;
  o.priority = 3;
  o.dds_priority = 2;
  std::string refused, applied;
  int event_priority = -1, creator_after = -1, delivery_priority = -1, at_2 = 0;
  std::thread t([&] {  // the test's own thread stays SCHED_OTHER
    const auto r = runtime::apply_scheduling(o);
    if (!r.refused.empty()) {
      refused = r.refused[0];
      return;
    }
    {
      const int domain = testing::unique_domain();
      auto udp = [&](const char* name) {
        auto po = testing::test_participant(domain, name);
        po.shared_memory = false;  // UDPv4 only: samples arrive on a receive thread
        return po;
      };
      runtime::Participant p(udp("dds-threads/reader"));
      creator_after = priority_of(0);
      std::promise<void> ran;
      eprosima::fastrtps::rtps::TimedEvent probe(
          p.native()->get_resource_event(),
          [&] {
            event_priority = priority_of(0);
            ran.set_value();
            return false;
          },
          0.0);
      probe.restart_timer();
      ASSERT_EQ(ran.get_future().wait_for(std::chrono::seconds(5)), std::future_status::ready);
      for (const auto& entry : std::filesystem::directory_iterator("/proc/self/task")) {
        at_2 += priority_of(static_cast<pid_t>(std::stoi(entry.path().filename().string()))) == 2;
      }
      applied = runtime::applied_scheduling();

      runtime::Participant q(udp("dds-threads/writer"));
      runtime::Waker waker;
      std::atomic<int> seen_priority{-1};
      runtime::Reader<msg::PlantState> reader(p, runtime::ClockMode::kRealtime, &waker,
                                              runtime::ReaderMode::kLatest, {},
                                              [&] { seen_priority = priority_of(0); });
      runtime::Writer<msg::PlantState> writer(q, runtime::ClockMode::kRealtime);
      runtime::StartupWait wait(p);
      wait.require_writer_for(reader, "the writer");
      wait.require_readers_of(writer, "the reader");
      ASSERT_TRUE(wait.wait(10.0, waker));
      msg::PlantState state;
      for (int i = 0; i < 200 && seen_priority < 0; ++i) {
        writer.write(state);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      delivery_priority = seen_priority;
    }
    runtime::leave_realtime();
  });
  t.join();
  XMLProfileManager::library_settings(library);
  if (!refused.empty()) GTEST_SKIP() << "realtime refused here: " << refused;
  EXPECT_EQ(event_priority, 2) << "the event thread";
  EXPECT_GE(at_2, 3) << "the event, flow-controller and receive threads";
  EXPECT_EQ(creator_after, 3) << "the creating thread is back at the process's priority";
  EXPECT_EQ(delivery_priority, 3) << "the thread that delivered the state";
  EXPECT_NE(applied.find("SCHED_FIFO 3, memory not locked, every CPU, Fast DDS threads SCHED_FIFO 2; kernel RT"),
            std::string::npos)
      << applied;
}

TEST(StartupWait, TimeoutNamesWhatIsMissing) {
  runtime::Participant p(testing::test_participant(testing::unique_domain(), "lonely"));
  runtime::Waker waker;
  runtime::Reader<msg::PlantState> reader(p, runtime::ClockMode::kRealtime, &waker,
                                          runtime::ReaderMode::kLatest);
  runtime::StartupWait wait(p);
  wait.require_writer_for(reader, "the plant");
  try {
    wait.wait(0.2, waker);
    FAIL() << "expected a timeout";
  } catch (const runtime::StartupTimeout& e) {
    EXPECT_NE(std::string(e.what()).find("skyarm/plant/state (the plant): 0 of 1"), std::string::npos)
        << e.what();
  }
}

// A process reads its own configuration back through a reader created after its writer: the
// plant's startup counts its own sample among the matched writers' (intraprocess delivery, not
// data-sharing, in Fast DDS 2.9.1). Several rounds, since a lost sample would be intermittent.
TEST(ConfigCheck, AProcessAlwaysHearsItsOwnAnnouncement) {
  const int domain = testing::unique_domain();
  const config::EffectiveConfig own({{"control_period", "0.001"}, {"mode", "realtime"}});
  for (int round = 0; round < 20; ++round) {
    runtime::Participant p(testing::test_participant(domain, "config-self"));
    runtime::Waker waker;
    runtime::ConfigAnnouncement announcement(p, runtime::ClockMode::kRealtime, "plant", own);
    runtime::ConfigCheck check(p, runtime::ClockMode::kRealtime, "plant", own, &waker);
    runtime::StartupWait wait(p);
    wait.require("the configuration of every process", [&check] {
      check.poll();
      return check.complete() && check.received() > 0 ? 1 : 0;
    }, 1, [&check] { return check.progress(); });
    try {
      ASSERT_TRUE(wait.wait(3.0, waker));
    } catch (const runtime::StartupTimeout& e) {
      FAIL() << "round " << round << ": " << e.what();
    }
    EXPECT_EQ(check.progress(), "1 sample(s) from 1 matched writer(s); heard from 'plant'");
    EXPECT_TRUE(check.verdicts().empty());
  }
}

// ConfigCheck::reread: a new reader gets every process's configuration again (the plant's
// remedy for a sample its first reader never got); the verdicts are kept, not reported twice.
TEST(ConfigCheck, ReadingAgainGetsEveryConfigurationAnewAndKeepsTheVerdicts) {
  const int domain = testing::unique_domain();
  const config::EffectiveConfig own({{"control_period", "0.001"}, {"mode", "realtime"}});
  const config::EffectiveConfig other({{"control_period", "0.002"}, {"mode", "realtime"}});
  runtime::Participant p(testing::test_participant(domain, "plant"));
  runtime::Participant q(testing::test_participant(domain, "controller/x"));
  runtime::Waker waker;
  runtime::ConfigAnnouncement mine(p, runtime::ClockMode::kRealtime, "plant", own);
  runtime::ConfigAnnouncement theirs(q, runtime::ClockMode::kRealtime, "controller/x", other);
  runtime::ConfigCheck check(p, runtime::ClockMode::kRealtime, "plant", own, &waker);
  std::vector<runtime::ConfigVerdict> fresh;
  auto wait_complete = [&] {
    runtime::StartupWait wait(p);
    wait.require("both configurations", [&] {
      for (auto& v : check.poll()) fresh.push_back(std::move(v));
      return check.complete() && check.received() >= 2 ? 1 : 0;
    }, 1, [&check] { return check.progress(); });
    return wait.wait(10.0, waker);
  };
  ASSERT_TRUE(wait_complete());
  ASSERT_EQ(fresh.size(), 1u);
  EXPECT_FALSE(fresh[0].matches);
  EXPECT_EQ(fresh[0].source, "controller/x");
  check.reread();
  EXPECT_EQ(check.received(), 0u);
  fresh.clear();
  ASSERT_TRUE(wait_complete());
  EXPECT_TRUE(fresh.empty()) << "a configuration heard before is not reported again";
  ASSERT_NE(check.find("controller/x"), nullptr);
  EXPECT_FALSE(check.find("controller/x")->matches);
  EXPECT_EQ(check.progress(), "2 sample(s) from 2 matched writer(s); heard from 'plant', 'controller/x'");
}

// Two writers share a topic (the controllers' statuses): the reader's latch keeps only the
// newest sample, most often the one written last, while the per-sample hook sees every writer's.
TEST(ReaderSampleHook, SeesEveryWritersSamplesWhereTheLatchKeepsOnlyTheNewest) {
  const int domain = testing::unique_domain();
  runtime::Participant p(testing::test_participant(domain, "controller/own"));
  runtime::Participant q(testing::test_participant(domain, "controller/peer"));
  runtime::Waker waker;
  std::mutex m;
  std::map<std::string, int> hooked;
  runtime::Reader<msg::ControllerStatus> reader(
      p, runtime::ClockMode::kRealtime, &waker, runtime::ReaderMode::kLatest, {}, {},
      [&](const msg::ControllerStatus& s, std::int64_t receive_ns) {
        EXPECT_GT(receive_ns, 0);
        std::lock_guard<std::mutex> lock(m);
        ++hooked[s.controller_id().to_string()];
      });
  runtime::Writer<msg::ControllerStatus> own(p, runtime::ClockMode::kRealtime);
  runtime::Writer<msg::ControllerStatus> peer(q, runtime::ClockMode::kRealtime);
  runtime::StartupWait wait(p);
  wait.require_writer_for(reader, "both controllers", 2);
  wait.require_readers_of(peer, "the reader");
  ASSERT_TRUE(wait.wait(10.0, waker));
  msg::ControllerStatus a, b;
  a.controller_id("controller/own");
  b.controller_id("controller/peer");
  constexpr int kRounds = 200;
  int latched_peer = 0;
  runtime::Received<msg::ControllerStatus> rx;
  std::uint64_t seen = 0;
  for (int i = 0; i < kRounds; ++i) {
    peer.write(b);
    std::this_thread::sleep_for(std::chrono::microseconds(300));
    own.write(a);
    std::this_thread::sleep_for(std::chrono::microseconds(700));
    if (reader.take_newer(&rx, &seen) && rx.sample.controller_id().to_string() == "controller/peer") ++latched_peer;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::lock_guard<std::mutex> lock(m);
  std::cout << "hook: own " << hooked["controller/own"] << ", peer " << hooked["controller/peer"]
            << "; the latch showed the peer " << latched_peer << " times in " << kRounds << " rounds\n";
  EXPECT_EQ(hooked["controller/own"], kRounds);  // intraprocess: synchronous, never lost
  EXPECT_GE(hooked["controller/peer"], kRounds * 9 / 10);  // best-effort across participants
}

TEST(Convert, WrongSizeAndNonFiniteEntriesAreRejectedWithTheFieldName) {
  msg::ControlCommand cmd;
  cmd.u(std::vector<double>(7, 1.0));
  dynamics::VectorN u;
  std::string err;
  EXPECT_FALSE(convert::from_msg(cmd, &u, &err));
  EXPECT_EQ(err, "ControlCommand.u has 7 entries, expected 8");
  std::vector<double> v(8, 0.0);
  v[3] = std::numeric_limits<double>::infinity();
  cmd.u(v);
  EXPECT_FALSE(convert::from_msg(cmd, &u, &err));
  EXPECT_EQ(err, "ControlCommand.u[3] is not finite (inf)");
  v[3] = 2.5;
  cmd.u(v);
  EXPECT_TRUE(convert::from_msg(cmd, &u, &err));
  EXPECT_EQ(u[3], 2.5);
}

TEST(Convert, AReferenceSegmentIsCheckedByTheSignalsRulesAndRejectedWithTheFieldName) {
  msg::ReferenceSegment m;
  m.t_start(0.5);
  m.constant(std::vector<double>(8, 1.0));
  msg::ReferenceTerm term;
  term.coordinate(1);
  term.amplitude(20);
  term.omega(1);
  m.terms().push_back(term);
  sim::ReferenceSegment seg;
  std::string err;
  ASSERT_TRUE(convert::from_msg(m, &seg, &err)) << err;
  EXPECT_EQ(seg.t_start, 0.5);
  EXPECT_EQ(seg.signal.value(0.0)[1], 21.0);
  m.terms()[0].decay(-1.0);
  EXPECT_FALSE(convert::from_msg(m, &seg, &err));
  EXPECT_NE(err.find("ReferenceSegment.coordinate[1].terms[0].decay"), std::string::npos) << err;
  m.terms()[0].decay(0.0);
  m.terms()[0].coordinate(8);
  EXPECT_FALSE(convert::from_msg(m, &seg, &err));
  EXPECT_EQ(err, "ReferenceSegment.terms[0].coordinate is 8, expected < 8");
  m.terms()[0].coordinate(0);
  m.t_start(std::nan(""));
  EXPECT_FALSE(convert::from_msg(m, &seg, &err));
  EXPECT_NE(err.find("ReferenceSegment.t_start"), std::string::npos) << err;
}

TEST(Convert, StateWithoutAccelerationIsAcceptedAndFlagged) {
  convert::PlantStateData d;
  d.eta.setConstant(1.0);
  d.has_eta_ddot = false;
  msg::PlantState m;
  convert::to_msg(d, &m);
  EXPECT_TRUE(m.eta_ddot().empty());
  convert::PlantStateData back;
  std::string err;
  ASSERT_TRUE(convert::from_msg(m, &back, &err)) << err;
  EXPECT_FALSE(back.has_eta_ddot);
  EXPECT_EQ(back.eta, d.eta);
}

}  // namespace
}  // namespace skyarm
