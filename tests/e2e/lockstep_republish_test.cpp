/// End to end: lockstep's repair of a missed sample (components/plant/node.h, "Clock modes").
///
/// In lockstep every sample is written once and the loop waits for the answer, so one sample a
/// reader never gets stops the run. Fast DDS 2.9.1's data-sharing can drop the first sample
/// after a match (docs/decisions.md). The repair: the plant writes state k again after
/// lockstep.republish_after without its command, and each stage answers a repeated state by
/// resending what it computed from it, computing nothing twice.
///
/// Test 1: GIVEN a lockstep plant and this test as its controller, WHEN the test ignores the
/// first copy of states 0 and 5, THEN the plant sends each again, unchanged, and the run ends.
/// Test 2: GIVEN reference, observer and controller processes and this test as their plant,
/// WHEN state 0 arrives again after they answered it, THEN the observer and the controller each
/// resend the same sample (same seq, same values), state 1's answers are their next samples
/// (nothing was computed twice), and the reference sent its one trajectory segment and nothing
/// per state.
/// Test 3: a republish interval not shorter than the command timeout is a configuration error.

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/convert/convert.h"
#include "common/runtime/participant.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/lockstep_loop.h"
#include "tests/e2e/lockstep_plant.h"
#include "tests/e2e/process_group.h"

namespace skyarm {
namespace {

using Clock = std::chrono::steady_clock;
using runtime::ClockMode;
using runtime::ReaderMode;

const std::string kProfiles = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";

using testing::lockstep_args;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

runtime::Participant make_participant(int domain, const char* name) {
  runtime::ParticipantOptions po;
  po.profiles_file = kProfiles;
  po.domain_id = domain;
  po.name = name;
  return runtime::Participant(po);
}

/// Waits until `ready()` or `timeout`; false on timeout.
template <class F>
bool wait_until(runtime::Waker& waker, std::chrono::seconds timeout, F&& ready) {
  const auto until = Clock::now() + timeout;
  while (!ready()) {
    if (Clock::now() >= until) return false;
    waker.wait_for_change(waker.generation(), std::chrono::milliseconds(20));
  }
  return true;
}

TEST(LockstepRepublish, APlantWhoseStateWasMissedSendsItAgainUnchangedAndTheRunEnds) {
  testing::TempDir tmp;
  const int domain = testing::acquire_test_domain();
  testing::ProcessGroup group;
  // 10 steps of 1 ms; the test is the only state reader.
  testing::start_lockstep_plant(group, tmp.path(), domain,
                                "plant:\n  duration: 0.01\nlockstep:\n  command_timeout: 30\n  republish_after: 0.2\n");
  std::map<std::uint64_t, std::vector<msg::PlantState>> copies;
  testing::drive_lockstep_plant(group, domain, [&](const msg::PlantState& s, std::vector<double>* u) {
    const std::uint64_t k = s.header().seq();
    copies[k].push_back(s);
    u->assign(8, 0.0);
    return !((k == 0 || k == 5) && copies[k].size() == 1);  // the first copy of 0 and 5: "missed"
  });
  ASSERT_TRUE(group.wait_all(std::chrono::seconds(30))) << group.report();
  EXPECT_EQ(group.processes().front().status, 0) << group.report();

  for (std::uint64_t k = 0; k <= 10; ++k) EXPECT_EQ(copies.count(k), 1u) << "state " << k << " never arrived";
  for (std::uint64_t k : {0u, 5u}) {
    ASSERT_GE(copies[k].size(), 2u) << "state " << k << " was not sent again\n" << group.report();
  }
  // Every copy of a state is the same sample (only its publish time differs).
  for (const auto& [k, v] : copies) {
    for (const auto& s : v) {
      EXPECT_EQ(s.header().sim_time(), v.front().header().sim_time()) << "state " << k;
      EXPECT_EQ(s.eta(), v.front().eta()) << "state " << k;
      EXPECT_EQ(s.eta_dot(), v.front().eta_dot()) << "state " << k;
      EXPECT_EQ(s.eta_ddot(), v.front().eta_ddot()) << "state " << k;
      EXPECT_EQ(s.u_applied(), v.front().u_applied()) << "state " << k;
      EXPECT_EQ(s.applied_command_seq(), v.front().applied_command_seq()) << "state " << k;
    }
  }
  const std::string log = read_text(tmp.path() + "/plant.log");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex("states republished (\\d+)"))) << log;
  EXPECT_GE(std::stoul(m[1].str()), 2u) << log;
  EXPECT_NE(log.find("republishing it"), std::string::npos) << log;
}

TEST(LockstepRepublish, ARepublishIntervalNotShorterThanTheCommandTimeoutExitsTwoNamingTheKey) {
  testing::TempDir tmp;
  const std::string cfg = tmp.path() + "/plant.yaml";
  std::ofstream(cfg) << "lockstep:\n  command_timeout: 1\n  republish_after: 1\n";
  testing::ProcessGroup group;
  group.start("plant", lockstep_args("plant", testing::acquire_test_domain(), {"--config", cfg}), tmp.path() + "/plant.log");
  ASSERT_TRUE(group.wait_all(std::chrono::seconds(30))) << group.report();
  EXPECT_EQ(group.processes().front().status, 2) << group.report();
  const std::string log = read_text(tmp.path() + "/plant.log");
  EXPECT_NE(log.find("lockstep.republish_after"), std::string::npos) << log;
  EXPECT_NE(log.find("must be < lockstep.command_timeout"), std::string::npos) << log;
}

/// Received samples computed from state `k`.
template <class T>
std::vector<T> for_state(const std::vector<T>& all, std::uint64_t k) {
  std::vector<T> out;
  for (const auto& s : all) {
    if (s.header().state_seq() == k) out.push_back(s);
  }
  return out;
}

TEST(LockstepRepublish, EachStageAnswersARepeatedStateWithTheSameSampleAndComputesNothingTwice) {
  testing::TempDir tmp;
  const int domain = testing::acquire_test_domain();
  testing::ProcessGroup group;
  group.start("reference", lockstep_args("reference", domain, {}), tmp.path() + "/reference.log");
  group.start("observer", lockstep_args("observer", domain, {}), tmp.path() + "/observer.log");
  group.start("controller", lockstep_args("controller", domain, {"--law", "pt-aftsmc"}), tmp.path() + "/controller.log");

  runtime::Participant participant = make_participant(domain, "test/plant");
  runtime::Waker waker;
  runtime::Writer<msg::PlantState> state_writer(participant, ClockMode::kLockstep, {}, -1, &waker);
  runtime::Reader<msg::ReferenceSegment> references(participant, ClockMode::kLockstep, &waker, ReaderMode::kQueue);
  runtime::Reader<msg::DisturbanceEstimate> estimates(participant, ClockMode::kLockstep, &waker, ReaderMode::kQueue);
  runtime::Reader<msg::ControlCommand> commands(participant, ClockMode::kLockstep, &waker, ReaderMode::kQueue);
  ASSERT_TRUE(wait_until(waker, std::chrono::seconds(60), [&] {
    return state_writer.matched() >= 2 && references.matched() >= 1 && estimates.matched() >= 1 &&
           commands.matched() >= 1;
  })) << "the three processes did not match\n" << group.report();

  std::vector<msg::ReferenceSegment> refs;
  std::vector<msg::DisturbanceEstimate> ests;
  std::vector<msg::ControlCommand> cmds;
  auto poll = [&] {
    references.take_all(&refs);
    estimates.take_all(&ests);
    commands.take_all(&cmds);
  };
  auto state = [](std::uint64_t k, const std::vector<double>& u) {
    convert::PlantStateData d;
    d.t = 0.001 * static_cast<double>(k);
    d.has_eta_ddot = true;
    for (int i = 0; i < 8; ++i) d.u_applied[i] = u.empty() ? 0.0 : u[static_cast<std::size_t>(i)];
    d.eta[2] = 0.01 * static_cast<double>(k);
    msg::PlantState s;
    convert::to_msg(d, &s);
    s.header().seq(k);
    s.header().epoch(0);
    s.header().sim_time(d.t);
    s.header().source_id("test/plant");
    s.header().state_seq(msg::kNoInput);
    s.header().reference_seq(msg::kNoInput);
    s.header().estimate_seq(msg::kNoInput);
    s.header().command_seq(msg::kNoInput);
    s.applied_command_seq(k == 0 ? msg::kNoInput : k - 1);
    s.applied_controller(k == 0 ? "" : "controller");
    return s;
  };
  // Writes `s` (again every 0.3 s, as the plant would) until `done()`; false after 20 s.
  auto publish_until = [&](msg::PlantState s, auto&& done) {
    const auto until = Clock::now() + std::chrono::seconds(20);
    while (Clock::now() < until) {
      EXPECT_TRUE(state_writer.write(s));
      const auto again = Clock::now() + std::chrono::milliseconds(300);
      while (Clock::now() < again) {
        poll();
        if (done()) return true;
        waker.wait_for_change(waker.generation(), std::chrono::milliseconds(10));
      }
    }
    return false;
  };
  auto answered = [&](std::uint64_t k, std::size_t n) {
    return !refs.empty() && for_state(ests, k).size() >= n && for_state(cmds, k).size() >= n;
  };

  ASSERT_TRUE(publish_until(state(0, {}), [&] { return answered(0, 1); })) << "state 0 unanswered\n" << group.report();
  const std::size_t first = std::min(for_state(ests, 0).size(), for_state(cmds, 0).size());
  ASSERT_TRUE(publish_until(state(0, {}), [&] { return answered(0, first + 1); }))
      << "a repeated state 0 was not answered again\n" << group.report();

  const auto e0 = for_state(ests, 0);
  const auto c0 = for_state(cmds, 0);
  for (const auto& e : e0) {
    EXPECT_EQ(e.header().seq(), e0.front().header().seq());
    EXPECT_EQ(e.delta_hat(), e0.front().delta_hat());
    EXPECT_EQ(e.s(), e0.front().s());
  }
  for (const auto& c : c0) {
    EXPECT_EQ(c.header().seq(), c0.front().header().seq());
    EXPECT_EQ(c.u(), c0.front().u());
  }

  // State 1: each stage's next sample (the repeat advanced nothing).
  ASSERT_TRUE(publish_until(state(1, c0.front().u()), [&] { return answered(1, 1); }))
      << "state 1 unanswered\n" << group.report();
  EXPECT_EQ(for_state(ests, 1).front().header().seq(), e0.front().header().seq() + 1);
  EXPECT_EQ(for_state(cmds, 1).front().header().seq(), c0.front().header().seq() + 1);

  for (const auto& p : group.processes()) kill(p.pid, SIGTERM);
  ASSERT_TRUE(group.wait_all(std::chrono::seconds(30))) << group.report();
  for (const auto& p : group.processes()) EXPECT_EQ(p.status, 0) << p.name << "\n" << group.report();
  ASSERT_EQ(refs.size(), 1u) << "the reference answers no state: it sends its segment once";
  EXPECT_EQ(refs.front().header().seq(), 0u);
  EXPECT_EQ(refs.front().t_start(), 0.0);
  EXPECT_FALSE(refs.front().terms().empty());
}

}  // namespace
}  // namespace skyarm
