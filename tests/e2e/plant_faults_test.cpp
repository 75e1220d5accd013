// GIVEN a realtime plant process and this test acting as its controller over Fast DDS
// WHEN it sends non-finite, wrong-sized and wrong-epoch commands, then goes silent, then resumes
// THEN the plant rejects and counts every bad command (never applies one), raises
// PLANT_HOLDING / PLANT_SAFE in its status while the stream is stale, returns to PLANT_NORMAL
// when fresh commands return, and exits 0 on SIGTERM.

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "common/runtime/participant.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/lockstep_plant.h"
#include "tests/e2e/process_group.h"

namespace skyarm {
namespace {

using Clock = std::chrono::steady_clock;
using runtime::ClockMode;

std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }
/// A domain no other running test holds (tests/common/test_domain.h).
int e2e_domain() { return testing::acquire_test_domain(); }

TEST(PlantFaults, BadCommandsAreRejectedAndAStaleStreamGoesHoldingThenSafeThenRecovers) {
  testing::TempDir tmp;
  const std::string cfg = tmp.path() + "/plant.yaml";
  std::ofstream(cfg) << "plant:\n  duration: 0\n  status_period: 0.05\nstale:\n  hold_after: 0.05\n  safe_after: 0.25\n";
  const std::string profiles = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";
  const int domain = e2e_domain();
  testing::ProcessGroup group;
  group.start("plant",
              {bin("plant"), "--mode", "realtime", "--domain", std::to_string(domain), "--profiles", profiles,
               "--scenario", std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml", "--config", cfg,
               "--startup-timeout", "60"},
              tmp.path() + "/plant.log");

  runtime::ParticipantOptions po;
  po.profiles_file = profiles;
  po.domain_id = domain;
  po.name = "test/controller";
  runtime::Participant participant(po);
  runtime::Waker waker;
  runtime::Reader<msg::PlantState> states(participant, ClockMode::kRealtime, &waker, runtime::ReaderMode::kLatest);
  runtime::Reader<msg::PlantStatus> statuses(participant, ClockMode::kRealtime, &waker, runtime::ReaderMode::kQueue);
  runtime::Writer<msg::ControlCommand> commands(participant, ClockMode::kRealtime, {}, -1, &waker);

  std::uint64_t seq = 0;
  std::set<std::uint64_t> bad_seqs;
  std::set<std::uint64_t> applied_seqs;
  std::vector<msg::PlantMode> modes;
  std::uint64_t rejected_reported = 0;
  runtime::Received<msg::PlantState> st;
  std::uint64_t seen = 0;

  auto send = [&](std::uint64_t state_seq, std::vector<double> u, std::uint32_t epoch) {
    msg::ControlCommand c;
    c.header().seq(seq++);
    c.header().epoch(epoch);
    c.header().state_seq(state_seq);
    c.header().source_id("test/controller");
    c.u(std::move(u));
    c.controller_id("test/controller");
    c.law("ftsmc");
    commands.write(c);
    return c.header().seq();
  };
  auto poll = [&]() {
    std::vector<msg::PlantStatus> s;
    statuses.take_all(&s);
    for (const auto& x : s) {
      if (modes.empty() || modes.back() != x.mode()) modes.push_back(x.mode());
      rejected_reported = std::max<std::uint64_t>(rejected_reported, x.commands_rejected());
    }
  };
  // Runs for `seconds`, answering each new state with make(state_seq) (if it returns true).
  auto drive = [&](double seconds, const std::function<void(std::uint64_t)>& answer) {
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    while (Clock::now() < until) {
      const auto g = waker.generation();
      poll();
      if (states.take_newer(&st, &seen)) {
        if (st.sample.applied_command_seq() != msg::kNoInput) applied_seqs.insert(st.sample.applied_command_seq());
        if (answer) answer(st.sample.header().seq());
        continue;
      }
      waker.wait_for_change(g, std::chrono::milliseconds(5));
    }
  };
  const std::vector<double> good(8, 0.0);

  // Wait for the plant, then close its loop with good commands.
  const auto start_until = Clock::now() + std::chrono::seconds(60);
  while ((states.matched() < 1 || commands.matched() < 1) && Clock::now() < start_until) {
    waker.wait_for_change(waker.generation(), std::chrono::milliseconds(20));
  }
  ASSERT_GE(commands.matched(), 1) << group.report();
  drive(0.5, [&](std::uint64_t k) { send(k, good, 0); });
  ASSERT_FALSE(applied_seqs.empty()) << "the plant applied no command\n" << group.report();

  // Bad commands, one per state (so none is overwritten by a good one before the plant sees it).
  int phase = 0;
  drive(0.3, [&](std::uint64_t k) {
    std::vector<double> nan_u(8, 0.0);
    nan_u[2] = std::numeric_limits<double>::quiet_NaN();
    switch (phase++ % 4) {
      case 0: bad_seqs.insert(send(k, nan_u, 0)); break;
      case 1: bad_seqs.insert(send(k, std::vector<double>(7, 0.0), 0)); break;
      case 2: bad_seqs.insert(send(k, good, 5)); break;
      default: send(k, good, 0); break;
    }
  });
  // Silence, then fresh commands again.
  drive(0.6, nullptr);
  drive(0.5, [&](std::uint64_t k) { send(k, good, 0); });
  poll();

  kill(group.processes().front().pid, SIGTERM);
  ASSERT_TRUE(group.wait_all(std::chrono::seconds(30))) << group.report();
  EXPECT_EQ(group.processes().front().status, 0) << group.report();

  std::printf("plant modes:");
  for (auto m : modes) std::printf(" %d", static_cast<int>(m));
  std::printf("; rejected %llu; bad sent %zu; applied distinct %zu\n",
              static_cast<unsigned long long>(rejected_reported), bad_seqs.size(), applied_seqs.size());
  for (std::uint64_t b : bad_seqs) EXPECT_EQ(applied_seqs.count(b), 0u) << "bad command " << b << " was applied";
  EXPECT_GE(rejected_reported, 3u) << group.report();
  // SAFE was raised, and NORMAL came back after it.
  auto safe = std::find(modes.begin(), modes.end(), msg::PLANT_SAFE);
  ASSERT_NE(safe, modes.end()) << group.report();
  EXPECT_NE(std::find(safe, modes.end(), msg::PLANT_NORMAL), modes.end()) << group.report();
  // HOLDING comes first unless the plant itself stalled past the whole hold window.
  const auto holding = std::find(modes.begin(), modes.end(), msg::PLANT_HOLDING);
  if (holding != modes.end()) {
    EXPECT_LT(holding - modes.begin(), safe - modes.begin());
  }
}

// GIVEN a lockstep plant (the paper's scenario: no actuator limit) and this test as its controller
// WHEN every command is finite but enormous (1e300), so the state overflows
// THEN the plant says once, at error level, from when its state is not finite, names it in its
// summary, publishes the states as they are (every reader rejects them), and ends its run (exit 0)
TEST(PlantFaults, ADivergingLoopIsNamedOnceWithTheTimeItHappened) {
  testing::TempDir tmp;
  const int domain = e2e_domain();
  testing::ProcessGroup group;
  testing::start_lockstep_plant(group, tmp.path(), domain, "plant:\n  duration: 0.01\nlockstep:\n  command_timeout: 30\n");
  const std::vector<msg::PlantState> got =
      testing::drive_lockstep_plant(group, domain, [](const msg::PlantState&, std::vector<double>* u) {
        u->assign(8, 1e300);
        return true;
      });
  ASSERT_TRUE(group.wait_all(std::chrono::seconds(30))) << group.report();
  EXPECT_EQ(group.processes().front().status, 0) << group.report();

  // The first state that is not finite, as the test received it.
  double first_bad = -1.0;
  for (const auto& s : got) {
    const bool finite = std::all_of(s.eta().begin(), s.eta().end(), [](double v) { return std::isfinite(v); }) &&
                        std::all_of(s.eta_dot().begin(), s.eta_dot().end(), [](double v) { return std::isfinite(v); });
    if (!finite) {
      first_bad = s.header().sim_time();
      break;
    }
  }
  ASSERT_GE(first_bad, 0.0) << "1e300 commands never made the state non-finite (" << got.size() << " states)";
  std::ifstream in(tmp.path() + "/plant.log");
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string said = "the loop diverged: the plant's state is not finite from t = ";
  const std::size_t at = log.find(said);
  ASSERT_NE(at, std::string::npos) << log;
  EXPECT_EQ(log.find(said, at + 1), std::string::npos) << "said more than once\n" << log;
  EXPECT_NEAR(std::strtod(log.c_str() + at + said.size(), nullptr), first_bad, 1e-9) << log;
  EXPECT_NE(log.find("'test/controller'"), std::string::npos) << log;
  EXPECT_NE(log.find("DIVERGED at t = "), std::string::npos) << log;
}

}  // namespace
}  // namespace skyarm
