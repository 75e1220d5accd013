/// @file
/// End to end, several hosts on one machine: deploy/netns/skyarm-netns.sh puts the
/// plant, reference, observer and logger in network namespace "flight" and the PT-AFTSMC
/// controller in namespace "ground", joined by one veth link, every process on the UDPv4-only
/// participant profile. Label e2e, RUN_SERIAL (realtime loops); about 45 s in all.
///
///   PaperScenarioAcrossTwoHosts: the paper scenario for 12 s (Tc2 + Tc3 = 10 s plus 2 s):
///     - the loop converges within the promise, judged on the logger's summary.json: after
///       t0 + Tc2 + Tc3 the worst max_i |w_i| (and the final one) is within the band (1e-2)
///       plus 20 m/s times the largest applied-command age the plant measured (the paper's
///       reference moves at up to 20 m/s, so a command tau old costs about 20 tau of position
///       error; on this shared 2-core VM a tick is sometimes several ms late and the
///       controller goes silent 100 ms after a stall: see distributed_realtime_test.cpp); and,
///       tightly, the MEDIAN over the logger's CSV rows after the deadline is within the band
///       plus 20 m/s times the median applied-command age (~1 ms: 0.03 m). A diverging or
///       mis-wired loop is off by metres;
///     - the state and estimate (flight -> ground) and the command (ground -> flight) really
///       cross the link: the veth counters (/sys/class/net/<veth>/statistics, read inside the
///       namespaces by the script) grow by at least the payload the run must have carried:
///       ground rx >= 90 % of the plant's steps x (state 4 x 8 doubles + estimate 2 x 8
///       doubles) = 384 B per step, ground tx >= the plant's applied commands x 64 B (8
///       doubles), far above what discovery alone sends (tens of kB);
///     - every process exits 0, the namespaces are gone afterwards and nothing is left running.
///   LatencyInjectedOnTheLinkShowsUpInTheLoop: two 4 s runs, without and with
///     `--link-netem delay=5ms` (each process delays only its datagrams to the OTHER host's
///     address, so the link is slowed in both directions and nothing else). Checked on the
///     plant's own loop-latency report (state published -> command computed from it received,
///     its summary line): the state crosses the link once and the command once, so p50 must
///     rise by about 2 x 5 ms; bounds +7 .. +25 ms (loose: the machine is shared). When
///     <build>/bin/monitor exists (optional: the link check above does not need it) the monitor
///     runs on flight too, and its report's per-link latency (receive - publish, one clock)
///     must show the command link rising by about 5 ms (+3.5 .. +12.5) and the flight-local
///     state link by less than 2.5 ms.
///   InterruptRemovesEverything: SIGINT to the script mid-run: exit 130, no namespace and no
///     component process left.
///   BadOptionsExitTwoNamingTheProblemAndCreateNothing: a bad netem spec (parsed by the real
///     parser), a dst= the script must add itself, a bad duration, an unknown option.
///   LeftoversOfAKilledRunAreRemoved: SIGKILL of the script's whole process group (no trap
///     runs) leaves its namespaces behind; `--cleanup-stale` (also run by every start) removes
///     them because their owner is dead, and leaves a live run's namespaces alone.
///
/// Skips (with the reason) only when not root or when `ip netns` is unavailable. Each run
/// takes its DDS domain from tests/common/test_domain.h and uses a prefix unique to this test
/// process (t<pid>), so parallel test runs never collide; a guard stops the script with SIGTERM
/// (its trap removes everything) if an assertion fails, and runs --cleanup-stale on that prefix
/// after a SIGKILL as a last resort. Temp dirs are removed.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/common/test_domain.h"
#include "tests/e2e/subprocess.h"

namespace skyarm::test {
namespace {

constexpr double kTrackingBand = 1e-2;       // docs/algorithm.md §7
constexpr double kMaxReferenceSpeed = 20.0;  // m/s, |d/dt 20 cos t|
constexpr double kStateBytes = 4 * 8 * 8;    // eta, eta_dot, eta_ddot, u_applied: 8 doubles each
constexpr double kEstimateBytes = 2 * 8 * 8; // delta_hat, s
constexpr double kCommandBytes = 8 * 8;      // u
constexpr double kInjectedDelayMs = 5.0;
constexpr double kMinRiseMs = 7.0;           // expected 2 x 5 ms
constexpr double kMaxRiseMs = 25.0;

std::string script() { return std::string(SKYARM_SOURCE_DIR) + "/deploy/netns/skyarm-netns.sh"; }
std::string bin_dir() { return std::string(SKYARM_BINARY_DIR) + "/bin"; }
std::string prefix() { return "t" + std::to_string(::getpid()); }

std::string shell(const std::string& cmd) {
  std::string out;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[4096];
    std::size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    ::pclose(p);
  }
  return out;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Namespaces whose name starts with `name_prefix`.
std::vector<std::string> namespaces_with(const std::string& name_prefix) {
  std::vector<std::string> found;
  std::istringstream in(shell("ip netns list 2>/dev/null"));
  std::string name, rest;
  while (in >> name) {
    std::getline(in, rest);
    if (name.rfind(name_prefix, 0) == 0) found.push_back(name);
  }
  return found;
}

/// Why this machine cannot run the test, or "" if it can.
std::string skip_reason() {
  if (::geteuid() != 0) return "not root: network namespaces need root (CI runs as root)";
  if (std::system("ip netns list >/dev/null 2>&1") != 0) return "'ip netns' is unavailable";
  return "";
}
#define SKIP_UNLESS_NETNS()                                   \
  do {                                                        \
    const std::string why = skip_reason();                    \
    if (!why.empty()) GTEST_SKIP() << why;                    \
  } while (0)

/// One run of the script; if the test leaves early, SIGTERM (the script's trap cleans up),
/// then SIGKILL of its group and --cleanup-stale on this test's prefix.
class NetnsRun {
 public:
  NetnsRun(const std::string& run_id, const std::string& out, const std::vector<std::string>& extra)
      : run_(prefix() + "-" + run_id) {
    std::vector<std::string> argv{"/bin/bash", script(), "--bin", bin_dir(), "--out", out,
                                  "--prefix", prefix(), "--run-id", run_id, "--domain",
                                  std::to_string(skyarm::testing::acquire_test_domain())};
    argv.insert(argv.end(), extra.begin(), extra.end());
    proc_ = std::make_unique<Subprocess>(argv);
  }
  ~NetnsRun() {
    if (proc_ && !exited_) {
      proc_->signal(SIGTERM);
      proc_->wait(15);
    }
    proc_.reset();  // SIGKILLs the group if it is still there
    if (!namespaces_with(run_ + "-").empty()) {
      shell("/bin/bash " + script() + " --cleanup-stale --prefix " + prefix() + " 2>&1");
    }
  }
  NetnsRun(const NetnsRun&) = delete;
  NetnsRun& operator=(const NetnsRun&) = delete;

  /// Exit code, or -1 on timeout, 128+sig if killed by a signal.
  int wait(double timeout_s) {
    const auto st = proc_->wait(timeout_s);
    if (!st) return -1;
    exited_ = true;
    return WIFEXITED(*st) ? WEXITSTATUS(*st) : 128 + WTERMSIG(*st);
  }
  Subprocess& proc() { return *proc_; }
  const std::string& run() const { return run_; }
  void forget() { exited_ = true; }  // the test killed it on purpose

 private:
  std::string run_;
  std::unique_ptr<Subprocess> proc_;
  bool exited_ = false;
};

struct PlantSummary {
  long steps = -1;
  long commands_applied = -1;
  double loop_p50_ms = -1.0;
  double age_p50_ms = -1.0;
  double age_p99_ms = -1.0;
  double age_max_ms = -1.0;
};

PlantSummary plant_summary(const std::string& log) {
  PlantSummary s;
  std::smatch m;
  if (std::regex_search(log, m, std::regex(R"(summary: steps (\d+) .*commands applied (\d+))"))) {
    s.steps = std::stol(m[1]);
    s.commands_applied = std::stol(m[2]);
  }
  if (std::regex_search(log, m, std::regex(R"(loop latency n=\d+ p50=([0-9.]+) ms)"))) {
    s.loop_p50_ms = std::stod(m[1]);
  }
  if (std::regex_search(log, m,
                        std::regex(R"(applied command age n=\d+ p50=([0-9.]+) ms p99=([0-9.]+) ms max=([0-9.]+) ms)"))) {
    s.age_p50_ms = std::stod(m[1]);
    s.age_p99_ms = std::stod(m[2]);
    s.age_max_ms = std::stod(m[3]);
  }
  return s;
}

/// Sorted max_i |eta_i - eta_d_i| of the logger's CSV rows with t >= t_from, leaving out the
/// rows the logger filled with the previous value (eta or eta_d identical to the previous
/// row's: on this trajectory both change every step), as distributed_realtime_test.cpp does.
std::vector<double> tracking_errors_after(const std::string& csv_path, double t_from) {
  std::ifstream csv(csv_path);
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> names;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) names.push_back(name);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const char* c : {"x", "y", "z", "phi", "theta", "psi", "q1", "q2"}) {
    const auto eta = std::find(names.begin(), names.end(), std::string("eta_") + c);
    const auto eta_d = std::find(names.begin(), names.end(), std::string("eta_d_") + c);
    if (eta == names.end() || eta_d == names.end()) return {};
    pairs.emplace_back(eta - names.begin(), eta_d - names.begin());
  }
  std::vector<double> after, row, previous;
  while (std::getline(csv, line)) {
    row.clear();
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) row.push_back(std::strtod(cell.c_str(), nullptr));
    if (row.size() != names.size()) return {};
    bool same_eta = !previous.empty(), same_eta_d = !previous.empty();
    double worst = 0.0;
    for (const auto& [a, b] : pairs) {
      worst = std::max(worst, std::abs(row[a] - row[b]));
      if (!previous.empty()) {
        same_eta = same_eta && row[a] == previous[a];
        same_eta_d = same_eta_d && row[b] == previous[b];
      }
    }
    previous = row;
    if (!same_eta && !same_eta_d && row[0] >= t_from) after.push_back(worst);
  }
  std::sort(after.begin(), after.end());
  return after;
}

std::string outputs(const std::string& out) {
  std::string text;
  for (const char* name : {"plant", "controller", "observer", "reference", "logger"}) {
    const std::string log = read_text(out + "/logs/" + name + ".log");
    text += std::string("---- ") + name + " (last 1500 chars)\n" +
            (log.size() > 1500 ? log.substr(log.size() - 1500) : log) + "\n";
  }
  return text;
}

TEST(Multihost, PaperScenarioAcrossTwoHostsConvergesWithinThePromiseAndCrossesTheLink) {
  SKIP_UNLESS_NETNS();
  TempDir tmp;
  const std::string out = tmp.path() + "/run";
  NetnsRun run("conv", out, {"--duration", "12"});
  const int code = run.wait(75);
  const std::string report = run.proc().all() + outputs(out);
  ASSERT_EQ(code, 0) << report;
  EXPECT_TRUE(namespaces_with(run.run() + "-").empty()) << "namespaces left behind";
  EXPECT_TRUE(wait_until_gone(out, 5).empty()) << "component processes left behind";

  const nlohmann::json net = nlohmann::json::parse(read_text(out + "/netns_run.json"));
  for (const auto& [name, status] : net.at("processes").items()) EXPECT_EQ(status, 0) << name << "\n" << report;
  EXPECT_EQ(net.at("processes").size(), 5u);
  const PlantSummary plant = plant_summary(read_text(out + "/logs/plant.log"));
  ASSERT_EQ(plant.steps, 12000) << report;
  ASSERT_GT(plant.age_max_ms, 0.0) << report;

  // Convergence within the promise, from the logger's metrics.
  const nlohmann::json summary = nlohmann::json::parse(read_text(out + "/logger/summary.json"));
  const auto& law = summary.at("runs").at("pt-aftsmc");
  const nlohmann::json* promise = nullptr;
  for (const auto& g : law.at("guarantees")) {
    if (g.at("name") == "pt-aftsmc") promise = &g;
  }
  ASSERT_NE(promise, nullptr) << law.dump(2);
  // A number from the summary, or a failure that shows the whole entry.
  auto number = [](const nlohmann::json& j, const char* key) {
    if (!j.contains(key) || !j.at(key).is_number()) {
      ADD_FAILURE() << "summary.json: '" << key << "' is not a number in\n" << j.dump(2);
      return std::nan("");
    }
    return j.at(key).get<double>();
  };
  const double tc = number(summary.at("scenario").at("controller"), "Tc2") +
                    number(summary.at("scenario").at("controller"), "Tc3");
  // The promise's deadline is t0 + Tc2 + Tc3, t0 the controller's activation (a few steps in).
  const double deadline = number(*promise, "deadline");
  EXPECT_GE(deadline, tc);
  EXPECT_LE(deadline, tc + 0.5);
  const double worst = number(*promise, "worst_after_deadline");
  const double final_error = number(law.at("overall"), "final_tracking_error");
  const double tolerance = kTrackingBand + kMaxReferenceSpeed * plant.age_max_ms * 1e-3;
  std::cout << "after t = " << deadline << " s: worst max_i |w_i| " << worst << " (verdict against the bare band: "
            << promise->at("verdict") << "), final " << final_error << ", tolerance " << tolerance
            << " (band + 20 m/s x max applied-command age " << plant.age_max_ms << " ms)\n";
  EXPECT_LE(worst, tolerance) << promise->dump(2);
  EXPECT_LE(final_error, tolerance) << law.at("overall").dump(2);
  // The tight criterion: the median error after the deadline, within the band plus the
  // median staleness (about one 1 ms period: ~0.03 m), from the logger's CSV.
  const std::vector<double> after = tracking_errors_after(out + "/logger/pt-aftsmc.csv", deadline);
  ASSERT_GT(after.size(), 1000u) << "too few measured CSV rows after the deadline";
  const double median = after[after.size() / 2];
  const double median_tolerance = kTrackingBand + kMaxReferenceSpeed * plant.age_p50_ms * 1e-3;
  std::cout << "median max_i |w_i| after the deadline " << median << " over " << after.size()
            << " rows (tolerance " << median_tolerance << ")\n";
  RecordProperty("tracking_error_after_deadline_p50", std::to_string(median));
  EXPECT_LE(median, median_tolerance);
  EXPECT_EQ(summary.at("distributed").at("mode"), "realtime");
  EXPECT_GE(summary.at("distributed").at("records").get<long>(), 11000);
  // Best effort across the link: the logger (on flight) misses some, but most must arrive.
  EXPECT_GE(summary.at("distributed").at("samples").at("command").get<long>(), 6000)
      << "the logger (on flight) received too few commands from ground";

  // The traffic crossed the veth link.
  const auto& ground = net.at("links").at("ground");
  const auto& flight = net.at("links").at("flight");
  const double rx = ground.at("rx_bytes").get<double>();
  const double tx = ground.at("tx_bytes").get<double>();
  const double want_rx = 0.9 * static_cast<double>(plant.steps) * (kStateBytes + kEstimateBytes);
  const double want_tx = static_cast<double>(plant.commands_applied) * kCommandBytes;
  std::cout << "veth ground: rx " << rx << " B (>= " << want_rx << "), tx " << tx << " B (>= " << want_tx
            << "); flight: tx " << flight.at("tx_bytes") << " B, rx " << flight.at("rx_bytes") << " B\n";
  RecordProperty("ground_rx_bytes", std::to_string(static_cast<long long>(rx)));
  RecordProperty("ground_tx_bytes", std::to_string(static_cast<long long>(tx)));
  EXPECT_GE(rx, want_rx) << net.dump(2);
  EXPECT_GE(tx, want_tx) << net.dump(2);
  EXPECT_GE(plant.commands_applied, 11000) << report;
  // One link: what one end sends, the other receives (the script reads both ends once they are down).
  EXPECT_EQ(flight.at("tx_bytes"), ground.at("rx_bytes"));
  EXPECT_EQ(ground.at("tx_bytes"), flight.at("rx_bytes"));
}

bool have_monitor() { return ::access((bin_dir() + "/monitor").c_str(), X_OK) == 0; }

struct LatencyRun {
  double plant_loop_p50_ms = -1.0;
  double monitor_command_p50_ms = -1.0;  ///< receive (monitor, flight) - publish (controller, ground)
  double monitor_state_p50_ms = -1.0;    ///< receive (monitor) - publish (plant), both on flight
  std::string controller_log;
};

/// One 4 s run (with the monitor on flight when it is built); fails (non-fatally) on a bad run.
LatencyRun latency_run(const std::string& id, const std::vector<std::string>& extra) {
  TempDir tmp;
  const std::string out = tmp.path() + "/run";
  std::vector<std::string> args{"--duration", "4"};
  if (have_monitor()) args.push_back("--monitor");
  args.insert(args.end(), extra.begin(), extra.end());
  NetnsRun run(id, out, args);
  const int code = run.wait(60);
  EXPECT_EQ(code, 0) << run.proc().all() << outputs(out);
  LatencyRun r;
  r.controller_log = read_text(out + "/logs/controller.log");
  const PlantSummary plant = plant_summary(read_text(out + "/logs/plant.log"));
  EXPECT_EQ(plant.steps, 4000) << outputs(out);
  EXPECT_GT(plant.loop_p50_ms, 0.0) << outputs(out);
  r.plant_loop_p50_ms = plant.loop_p50_ms;
  if (have_monitor()) {
    const std::string text = read_text(out + "/monitor_report.json");
    EXPECT_FALSE(text.empty()) << "no monitor report\n" << read_text(out + "/logs/monitor.log");
    if (!text.empty()) {
      const nlohmann::json report = nlohmann::json::parse(text);
      const auto& latency = report.at("latency");
      if (latency.contains("command") && latency.at("command").at("p50_ms").is_number() &&
          latency.contains("state") && latency.at("state").at("p50_ms").is_number()) {
        r.monitor_command_p50_ms = latency.at("command").at("p50_ms").get<double>();
        r.monitor_state_p50_ms = latency.at("state").at("p50_ms").get<double>();
      } else {
        ADD_FAILURE() << "monitor report lacks latency.command/state.p50_ms:\n" << latency.dump(2);
      }
    }
  }
  return r;
}

TEST(Multihost, LatencyInjectedOnTheLinkShowsUpInTheLoopLatency) {
  SKIP_UNLESS_NETNS();
  const LatencyRun base_run = latency_run("base", {});
  const std::string& base_log = base_run.controller_log;
  EXPECT_EQ(base_log.find("netem:"), std::string::npos) << "latency injection without --link-netem";
  const LatencyRun shaped_run = latency_run("shaped", {"--link-netem", "delay=5ms"});
  const std::string& shaped_log = shaped_run.controller_log;
  const double base = base_run.plant_loop_p50_ms;
  const double shaped = shaped_run.plant_loop_p50_ms;
  if (have_monitor()) {
    // The monitor (on flight): the command crosses the link once (+5 ms), the state does not.
    const double command_rise = shaped_run.monitor_command_p50_ms - base_run.monitor_command_p50_ms;
    const double state_rise = shaped_run.monitor_state_p50_ms - base_run.monitor_state_p50_ms;
    std::cout << "monitor per-link latency p50: command " << base_run.monitor_command_p50_ms << " -> "
              << shaped_run.monitor_command_p50_ms << " ms (rise " << command_rise << "), state "
              << base_run.monitor_state_p50_ms << " -> " << shaped_run.monitor_state_p50_ms << " ms (rise "
              << state_rise << ")\n";
    RecordProperty("monitor_command_latency_p50_ms_without_netem", std::to_string(base_run.monitor_command_p50_ms));
    RecordProperty("monitor_command_latency_p50_ms_with_netem", std::to_string(shaped_run.monitor_command_p50_ms));
    EXPECT_GE(command_rise, 0.7 * kInjectedDelayMs);
    EXPECT_LE(command_rise, 0.5 * kMaxRiseMs);
    EXPECT_LE(state_rise, 0.5 * kInjectedDelayMs) << "the flight-local state link was slowed too";
  } else {
    std::cout << "NOTE: no monitor binary in " << bin_dir() << ": the injected latency is checked on the "
              << "plant's loop latency only\n";
  }
  EXPECT_NE(shaped_log.find("netem: latency injection on UDPv4 sends: delay=5ms"), std::string::npos)
      << shaped_log;
  EXPECT_NE(shaped_log.find("dst=[10.201.0.1]"), std::string::npos) << shaped_log;
  const double rise = shaped - base;
  RecordProperty("loop_latency_p50_ms_without_netem", std::to_string(base));
  RecordProperty("loop_latency_p50_ms_with_netem", std::to_string(shaped));
  std::cout << "plant loop latency p50 " << base << " ms without, " << shaped << " ms with delay="
            << kInjectedDelayMs << "ms each way on the flight-ground link: rise " << rise << " ms\n";
  EXPECT_GE(rise, kMinRiseMs);
  EXPECT_LE(rise, kMaxRiseMs);
}

TEST(Multihost, InterruptRemovesEverything) {
  SKIP_UNLESS_NETNS();
  TempDir tmp;
  const std::string out = tmp.path() + "/run";
  NetnsRun run("intr", out, {"--duration", "30"});
  ASSERT_TRUE(run.proc().wait_for_output("started plant", 30)) << run.proc().all();
  EXPECT_EQ(namespaces_with(run.run() + "-").size(), 2u);
  ::sleep(2);
  run.proc().signal(SIGINT);
  EXPECT_EQ(run.wait(20), 130) << run.proc().all();
  EXPECT_NE(run.proc().err().find("interrupted (INT)"), std::string::npos) << run.proc().all();
  EXPECT_TRUE(namespaces_with(run.run() + "-").empty());
  EXPECT_TRUE(wait_until_gone(out, 5).empty()) << "component processes left behind";
}

TEST(Multihost, LeftoversOfAKilledRunAreRemoved) {
  SKIP_UNLESS_NETNS();
  TempDir tmp;
  const std::string out = tmp.path() + "/run";
  std::string cleanup_out;
  {
    NetnsRun live("live", tmp.path() + "/live", {"--duration", "30"});
    ASSERT_TRUE(live.proc().wait_for_output("started plant", 30)) << live.proc().all();
    {
      NetnsRun killed("dead", out, {"--duration", "30"});
      ASSERT_TRUE(killed.proc().wait_for_output("started plant", 30)) << killed.proc().all();
      // SIGKILL of the whole group: the script's trap cannot run.
      ::kill(-killed.proc().pid(), SIGKILL);
      EXPECT_EQ(killed.wait(10), 128 + SIGKILL);
      EXPECT_EQ(namespaces_with(killed.run() + "-").size(), 2u) << "the premise: a crash leaves namespaces";
      cleanup_out = shell("/bin/bash " + script() + " --cleanup-stale --prefix " + prefix() + " 2>&1");
      EXPECT_TRUE(namespaces_with(killed.run() + "-").empty()) << cleanup_out;
    }
    // The live run of the same prefix is untouched.
    EXPECT_EQ(namespaces_with(live.run() + "-").size(), 2u) << cleanup_out;
    EXPECT_NE(cleanup_out.find("removing leftover namespace " + prefix() + "-dead-flight"), std::string::npos)
        << cleanup_out;
    EXPECT_EQ(cleanup_out.find("-live-"), std::string::npos) << cleanup_out;
  }
  EXPECT_TRUE(namespaces_with(prefix() + "-").empty());
  EXPECT_TRUE(wait_until_gone(tmp.path(), 5).empty()) << "component processes left behind";
}

TEST(Multihost, BadOptionsExitTwoNamingTheProblemAndCreateNothing) {
  SKIP_UNLESS_NETNS();
  TempDir tmp;
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"--link-netem", "delay=5"}, "--link-netem 'delay=5' is rejected: "},
      {{"--link-netem", "delay=5ms,dst=10.0.0.1"}, "no dst= (the script adds the peer's address)"},
      {{"--duration", "ten"}, "--duration 'ten': a number of seconds"},
      {{"--frobnicate"}, "unknown option '--frobnicate'"},
  };
  for (const auto& [extra, message] : cases) {
    NetnsRun run("bad", tmp.path() + "/out", extra);
    EXPECT_EQ(run.wait(30), 2) << run.proc().all();
    EXPECT_NE(run.proc().err().find(message), std::string::npos) << run.proc().all();
    EXPECT_TRUE(namespaces_with(run.run() + "-").empty());
  }
}

}  // namespace
}  // namespace skyarm::test
