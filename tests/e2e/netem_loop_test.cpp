/// @file
/// End to end, latency injection: GIVEN plant, observer, reference and a PT-AFTSMC
/// controller as separate processes over Fast DDS in realtime on loopback WHEN the same short
/// run (4 s on the plant's 1 kHz timer) is made twice, once as is and once with
/// `--netem delay=10ms` given to the controller process only, THEN the loop latency the plant
/// measures (state published -> command computed from that state received, its summary line)
/// rises by about the injected delay on p50, and a bad spec exits 2 naming the field.
///
/// The delayed link is controller -> plant (the controller's every outgoing datagram, so also
/// its discovery traffic), which lies on the loop once: the expected rise is 10 ms. The bounds
/// are loose (+7 ms .. +25 ms): the p50 of several thousand samples is stable, but the 2-core
/// machine is shared, so a loaded baseline can be a few ms slower or faster than the shaped run
/// would suggest. The without-netem run also guards the premise: no latency injection when the
/// flag is absent (the test clears SKYARM_NETEM so a caller's environment cannot shape it).
///
/// Label e2e. Each run takes a domain from tests/common/test_domain.h (the bad-spec cases exit
/// before any participant exists but still get one). Processes are started with tests/e2e/process_group.h
/// and killed by its destructor if an assertion fails; the temp dir is removed.

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tests/common/test_domain.h"
#include "tests/e2e/process_group.h"

namespace skyarm {
namespace {

constexpr double kInjectedDelayMs = 10.0;
constexpr double kMinRiseMs = 7.0;   // p50 rise bounds (see the file comment)
constexpr double kMaxRiseMs = 25.0;
constexpr const char* kRunSeconds = "4";
constexpr std::uint64_t kMinLoopSamples = 1000;  // of ~4000 steps: enough for a stable p50

std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Sets (value) or clears (nullopt) SKYARM_NETEM for the children started in this scope, and
/// restores the caller's value at scope exit.
class NetemEnvironment {
 public:
  explicit NetemEnvironment(const std::optional<std::string>& value) {
    if (const char* old = std::getenv("SKYARM_NETEM")) saved_ = old;
    if (value) {
      ::setenv("SKYARM_NETEM", value->c_str(), 1);
    } else {
      ::unsetenv("SKYARM_NETEM");
    }
  }
  ~NetemEnvironment() {
    if (saved_) {
      ::setenv("SKYARM_NETEM", saved_->c_str(), 1);
    } else {
      ::unsetenv("SKYARM_NETEM");
    }
  }
  NetemEnvironment(const NetemEnvironment&) = delete;
  NetemEnvironment& operator=(const NetemEnvironment&) = delete;

 private:
  std::optional<std::string> saved_;
};

struct LoopRun {
  std::uint64_t samples = 0;
  double p50_ms = -1.0;
  double p99_ms = -1.0;
  std::string controller_log;
  std::string report;  // every process's exit status and log tail, for failure messages
};

/// One realtime run of the loop on `domain`; `controller_extra` goes to the controller only.
/// Fails the current test (non-fatally) if a process does not exit 0 or the plant's summary
/// lacks the loop latency; the caller checks `samples`.
LoopRun run_loop(int domain, const std::vector<std::string>& controller_extra) {
  testing::TempDir tmp;
  const std::string plant_cfg = tmp.path() + "/plant.yaml";
  // The plant starts its timer only once the observer and the controller read its state.
  std::ofstream(plant_cfg) << "plant:\n  min_state_readers: 2\n";
  const std::vector<std::string> common{
      "--mode", "realtime", "--domain", std::to_string(domain), "--profiles",
      std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml", "--scenario",
      std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml", "--startup-timeout", "20",
      "--log-level", "info"};
  auto args = [&](const char* name, const std::vector<std::string>& extra) {
    std::vector<std::string> a{bin(name)};
    a.insert(a.end(), common.begin(), common.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  std::vector<std::string> controller{"--law", "pt-aftsmc"};
  controller.insert(controller.end(), controller_extra.begin(), controller_extra.end());

  LoopRun run;
  testing::ProcessGroup group;
  group.start("observer", args("observer", {}), tmp.path() + "/observer.log");
  group.start("reference", args("reference", {}), tmp.path() + "/reference.log");
  group.start("controller", args("controller", controller), tmp.path() + "/controller.log");
  group.start("plant", args("plant", {"--config", plant_cfg, "--duration", kRunSeconds}),
              tmp.path() + "/plant.log");
  const bool finished = group.wait_all(std::chrono::seconds(35));
  if (!finished) group.kill_all();
  run.report = group.report();
  EXPECT_TRUE(finished) << "the run did not finish in 35 s\n" << run.report;
  for (const auto& p : group.processes()) EXPECT_EQ(p.status, 0) << p.name << "\n" << run.report;

  const std::string plant_log = read_file(tmp.path() + "/plant.log");
  run.controller_log = read_file(tmp.path() + "/controller.log");
  std::smatch m;
  const std::regex re(R"(loop latency n=(\d+) p50=([0-9.]+) ms p99=([0-9.]+) ms)");
  if (std::regex_search(plant_log, m, re)) {
    run.samples = std::stoull(m[1]);
    run.p50_ms = std::stod(m[2]);
    run.p99_ms = std::stod(m[3]);
  } else {
    ADD_FAILURE() << "no loop latency in the plant's summary\n" << run.report;
  }
  return run;
}

TEST(NetemLoop, DelayOnTheControllerRaisesThePlantsLoopLatencyByTheInjectedDelay) {
  const NetemEnvironment no_env(std::nullopt);
  const LoopRun base = run_loop(testing::acquire_test_domain(), {});
  ASSERT_GE(base.samples, kMinLoopSamples) << base.report;
  EXPECT_EQ(base.controller_log.find("netem:"), std::string::npos)
      << "latency injection active without --netem\n" << base.report;

  const LoopRun shaped = run_loop(testing::acquire_test_domain(), {"--netem", "delay=10ms"});
  ASSERT_GE(shaped.samples, kMinLoopSamples) << shaped.report;
  // The process says what it applies at start, and what the decorator did at the end.
  EXPECT_NE(shaped.controller_log.find("netem: latency injection on UDPv4 sends: delay=10ms"),
            std::string::npos)
      << shaped.report;
  EXPECT_NE(shaped.controller_log.find("netem: closed;"), std::string::npos) << shaped.report;

  const double rise = shaped.p50_ms - base.p50_ms;
  RecordProperty("loop_latency_p50_ms_without_netem", std::to_string(base.p50_ms));
  RecordProperty("loop_latency_p50_ms_with_netem", std::to_string(shaped.p50_ms));
  std::cout << "plant loop latency p50 " << base.p50_ms << " ms (p99 " << base.p99_ms << ", n "
            << base.samples << ") without netem, " << shaped.p50_ms << " ms (p99 " << shaped.p99_ms
            << ", n " << shaped.samples << ") with delay=" << kInjectedDelayMs
            << "ms on the controller: rise " << rise << " ms\n";
  EXPECT_GE(rise, kMinRiseMs) << shaped.report;
  EXPECT_LE(rise, kMaxRiseMs) << shaped.report;
}

/// Runs `controller --domain <a test domain> extra...` and returns (exit status, log).
std::pair<int, std::string> run_controller(const std::vector<std::string>& extra) {
  testing::TempDir tmp;
  std::vector<std::string> a{bin("controller"), "--domain", std::to_string(testing::acquire_test_domain()),
                             "--startup-timeout", "5"};
  a.insert(a.end(), extra.begin(), extra.end());
  testing::ProcessGroup group;
  group.start("controller", a, tmp.path() + "/controller.log");
  const bool finished = group.wait_all(std::chrono::seconds(20));
  if (!finished) group.kill_all();
  EXPECT_TRUE(finished) << group.report();
  return {group.processes().front().status, read_file(tmp.path() + "/controller.log")};
}

TEST(NetemLoop, BadSpecExitsTwoNamingTheField) {
  {
    const NetemEnvironment no_env(std::nullopt);
    const auto [status, log] = run_controller({"--netem", "delay=10ms,jiter=1ms"});
    EXPECT_EQ(status, 2) << log;
    EXPECT_NE(log.find("--netem: jiter: unknown field"), std::string::npos) << log;
    EXPECT_EQ(log.find("netem: latency injection"), std::string::npos) << log;
  }
  {
    // The environment variable is the fallback, and its errors name it.
    const NetemEnvironment env(std::string("delay=10"));
    const auto [status, log] = run_controller({});
    EXPECT_EQ(status, 2) << log;
    EXPECT_NE(log.find("SKYARM_NETEM: delay: value '10' has no unit"), std::string::npos) << log;
  }
  {
    // --check validates the spec too, and the flag wins over the environment.
    const NetemEnvironment env(std::string("delay=10"));
    const auto [status, log] = run_controller({"--check", "--netem", "loss=1.5"});
    EXPECT_EQ(status, 2) << log;
    EXPECT_NE(log.find("--netem: loss"), std::string::npos) << log;
    const auto [ok_status, ok_log] = run_controller({"--check", "--netem", "delay=10ms,jitter=1ms"});
    EXPECT_EQ(ok_status, 0) << ok_log;
  }
}

}  // namespace
}  // namespace skyarm
