/// @file
/// End to end, the guarantee monitor (docs/monitor.md): plant, reference, observer, PT-AFTSMC
/// controller and monitor as separate processes over Fast DDS in realtime on loopback (the
/// paper's scenario, shortened with the plant's --duration), started with
/// tests/e2e/process_group.h (killed on failure), each run on its own domain from
/// tests/common/test_domain.h, temp dirs removed. The monitor exits on the plant's
/// SIM_SHUTDOWN and writes its JSON report, which the tests read.
///
///   NoInjectedDelay...      11 s run: no promise lost (the operational level; observer by
///                           Tc1 = 8 s, PT-AFTSMC by Tc2 + Tc3 = 10 s), every deadline-miss
///                           alarm with a measured gap above the deadline; a promise broken
///                           against the paper's band only (degraded: the loaded VM) must name
///                           its cause. Guard: when the plant's
///                           own summary shows the host starved the loop (skipped timer ticks,
///                           or timer lateness p99 > 5 ms: another build on the 2-core VM), a
///                           broken promise is the right answer, and the test instead requires
///                           that every broken promise names a timing cause (and says so).
///   LargeDelay...           11 s run with --netem delay=15ms on the plant and the controller
///                           (state and command path; loop latency >= 30 ms against a 5 ms
///                           budget): a broken-promise alarm with cause latency.
///   PausedObserver...       SIGSTOP the observer for 100 ms (20 deadline periods) 1 s after it armed:
///                           a deadline-miss alarm on the estimate topic naming the observer,
///                           raised at most two deadline periods (10 ms) after the last
///                           estimate arrived, during the pause, cause host_timing (the
///                           observer's own publish times have the gap); after SIGCONT it is cleared
///                           and estimates flow to the end of the run.
///   StartWatchdog...        a controller that never starts (here: a command writer in the
///                           test process that is matched but never writes; the plant, which
///                           waits for a command writer, then publishes state 0 and waits for
///                           its command, and observer and reference follow): ALARM_START_TIMEOUT
///                           (CAUSE_NOT_STARTED) for the command topic (any other topic late
///                           on a loaded host must have started after), on the DDS alarm
///                           topic too (read back here with alarm_reader), and
///                           start_watchdog.missing = [command].
/// The whole file takes about 50 s. Label e2e, RUN_SERIAL (realtime loops).

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <iostream>
#include <iterator>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/runtime/clock.h"
#include "common/runtime/participant.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/process_group.h"

namespace skyarm {
namespace {

using nlohmann::json;

std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

struct LoopOptions {
  double duration = 11.0;       // s of sim time (the plant's --duration)
  bool with_controller = true;
  std::vector<std::string> plant_extra, controller_extra;
  /// Called once the plant has started (the test's fault injection).
  std::function<void(testing::ProcessGroup&)> during;
};

struct LoopResult {
  json report;
  std::string monitor_log, plant_log, group_report;
  bool starved = false;  // the plant's summary: the host starved its timer
  std::string plant_timer;
};

LoopResult run_loop(const LoopOptions& o) {
  ::unsetenv("SKYARM_NETEM");
  testing::TempDir tmp;
  const int domain = testing::acquire_test_domain();
  const std::string plant_cfg = tmp.path() + "/plant.yaml";
  // The plant waits for its state readers: observer, monitor (+ controller).
  std::ofstream(plant_cfg) << "plant:\n  min_state_readers: " << (o.with_controller ? 3 : 2) << "\n";
  const std::string monitor_cfg = std::string(SKYARM_SOURCE_DIR) + "/deploy/config/monitor.yaml";
  const std::string report_path = tmp.path() + "/monitor_report.json";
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
  LoopResult r;
  testing::ProcessGroup group;
  group.start("monitor", args("monitor", {"--config", monitor_cfg, "--report", report_path}),
              tmp.path() + "/monitor.log");
  group.start("observer", args("observer", {}), tmp.path() + "/observer.log");
  group.start("reference", args("reference", {}), tmp.path() + "/reference.log");
  if (o.with_controller) {
    std::vector<std::string> c{"--law", "pt-aftsmc"};
    c.insert(c.end(), o.controller_extra.begin(), o.controller_extra.end());
    group.start("controller", args("controller", c), tmp.path() + "/controller.log");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::vector<std::string> p{"--config", plant_cfg, "--duration", std::to_string(o.duration)};
  p.insert(p.end(), o.plant_extra.begin(), o.plant_extra.end());
  group.start("plant", args("plant", p), tmp.path() + "/plant.log");
  if (o.during) o.during(group);
  const bool finished = group.wait_all(std::chrono::seconds(static_cast<int>(o.duration) + 40));
  if (!finished) group.kill_all();
  r.group_report = group.report();
  EXPECT_TRUE(finished) << "the run did not finish\n" << r.group_report;
  for (const auto& proc : group.processes()) EXPECT_EQ(proc.status, 0) << proc.name << "\n" << r.group_report;
  r.monitor_log = read_text(tmp.path() + "/monitor.log");
  r.plant_log = read_text(tmp.path() + "/plant.log");
  try {
    r.report = json::parse(read_text(report_path));
  } catch (const std::exception& e) {
    ADD_FAILURE() << "no monitor report: " << e.what() << "\n" << r.group_report;
  }
  std::smatch m;
  const std::regex timer_re(R"(timer lateness n=\d+ p50=([0-9.]+) ms p99=([0-9.]+) ms max=([0-9.]+) ms, skipped ticks (\d+))");
  if (std::regex_search(r.plant_log, m, timer_re)) {
    r.plant_timer = m[0];
    r.starved = std::stod(m[2]) > 5.0 || std::stoull(m[4]) > 0;
  }
  return r;
}

std::vector<json> alarms_of(const json& report, const std::string& kind) {
  std::vector<json> out;
  if (!report.contains("alarms")) return out;
  for (const auto& a : report["alarms"])
    if (a["kind"] == kind) out.push_back(a);
  return out;
}

void print_promises(const json& report) {
  if (!report.contains("promises")) return;
  for (const auto& p : report["promises"]) {
    std::cout << "  promise " << p["subject"] << " " << p["kind"] << ": " << p["verdict"] << " (" << p["level"]
              << ") cause " << p["cause"] << ", worst " << p["paper_band"]["worst_after_deadline"] << " vs band "
              << p["paper_band"]["band"] << " (" << p["detail"] << ")\n";
  }
}

TEST(Monitor, NoInjectedDelayNoBrokenPromiseAndEveryPromiseHeld) {
  const LoopResult r = run_loop({});
  ASSERT_TRUE(r.report.is_object()) << r.group_report;
  std::cout << "plant: " << r.plant_timer << "\n";
  print_promises(r.report);
  const auto broken = alarms_of(r.report, "promise_broken");
  // No deadline-miss alarm whose measured gap is below the deadline.
  for (const auto& a : alarms_of(r.report, "deadline_miss")) EXPECT_GE(a["value"].get<double>(), 0.005) << a.dump();
  if (r.starved) {
    std::cout << "the host starved the loop (" << r.plant_timer
              << "): a broken promise is then right, and must be blamed on timing\n";
    for (const auto& a : broken) {
      EXPECT_TRUE(a["cause"] == "latency" || a["cause"] == "host_timing" || a["cause"] == "network") << a.dump();
    }
    return;
  }
  // Both promises were checked after their deadlines (8 s and 10 s < 11 s). (A starved host
  // can make the controller lose and retake the command stream, which re-arms its contract.)
  std::size_t checked = 0;
  for (const auto& p : r.report["promises"]) {
    if (p["superseded"] == true) continue;
    EXPECT_GT(p["checks_after_deadline"].get<std::uint64_t>(), 0u) << p.dump();
    ++checked;
  }
  EXPECT_EQ(checked, 2u) << r.report["promises"].dump(2);
  // The operational level holds; the paper's band may be left by a loaded 2-core host (the
  // tolerances' comment in deploy/config/monitor.yaml): then degraded, with a cause, never lost.
  EXPECT_EQ(r.report["verdicts"]["operational_none_lost"], true) << r.report["promises"].dump(2);
  for (const auto& p : r.report["promises"]) {
    if (p["verdict"] == "broken") {
      EXPECT_EQ(p["level"], "degraded") << p.dump(2);
      EXPECT_NE(p["cause"], "none") << p.dump(2);
      std::cout << "paper band left on this host: " << p["detail"] << "\n";
    }
  }
  EXPECT_EQ(r.report["all_held"], r.report["verdicts"]["paper_band_all_held"]);
  // The link latencies are there, and small.
  for (const char* link : {"state", "estimate", "command", "state_to_command", "state_to_estimate"}) {
    EXPECT_GT(r.report["latency"][link]["count"].get<std::uint64_t>(), 1000u) << link;
  }
  EXPECT_GT(r.report["latency"]["plant_loop"]["count"].get<std::uint64_t>(), 0u);
}

TEST(Monitor, LargeDelayOnTheStateAndCommandPathBreaksAPromiseWithCauseLatency) {
  LoopOptions o;
  o.plant_extra = {"--netem", "delay=15ms"};
  o.controller_extra = {"--netem", "delay=15ms"};
  const LoopResult r = run_loop(o);
  ASSERT_TRUE(r.report.is_object()) << r.group_report;
  print_promises(r.report);
  const auto broken = alarms_of(r.report, "promise_broken");
  ASSERT_FALSE(broken.empty()) << r.report["promises"].dump(2) << "\n" << r.group_report;
  bool controller_broken = false;
  for (const auto& a : broken) {
    EXPECT_EQ(a["cause"], "latency") << a.dump();
    controller_broken = controller_broken || a["subject"] == "controller/pt-aftsmc";
  }
  EXPECT_TRUE(controller_broken) << r.report["alarms"].dump(2);
  EXPECT_NE(r.monitor_log.find("PROMISE BROKEN"), std::string::npos);
  EXPECT_NE(r.monitor_log.find("cause=latency"), std::string::npos);
  EXPECT_EQ(r.report["all_held"], false);
  // The monitor measured the injected delay on the plant's link.
  EXPECT_GT(r.report["latency"]["state"]["p50_ms"].get<double>(), 12.0);
}

TEST(Monitor, PausedObserverRaisesDeadlineMissAlarmsWithinTwoPeriodsAndTheLoopRecovers) {
  constexpr double kPeriodMs = 5.0;
  constexpr auto kPause = std::chrono::milliseconds(100);
  std::int64_t stop_ns = 0, cont_ns = 0;
  LoopOptions o;
  o.duration = 5.0;
  o.during = [&](testing::ProcessGroup& g) {
    pid_t observer = -1;
    for (const auto& p : g.processes())
      if (p.name == "observer") observer = p.pid;
    // Pause 1 s after the observer armed on the plant's first state (estimates flowing: a
    // DEADLINE never fires before the first sample), in mid-run.
    std::string observer_log;
    for (const auto& p : g.processes())
      if (p.name == "observer") observer_log = p.log;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (read_text(observer_log).find("armed at") == std::string::npos && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    stop_ns = runtime::wall_ns();
    ::kill(observer, SIGSTOP);
    std::this_thread::sleep_for(kPause);
    cont_ns = runtime::wall_ns();
    ::kill(observer, SIGCONT);
  };
  const LoopResult r = run_loop(o);
  ASSERT_TRUE(r.report.is_object()) << r.group_report;
  std::uint64_t id = 0;
  double raised_s = 0.0, silence_ms = -1.0;
  bool found = false;
  for (const auto& a : alarms_of(r.report, "deadline_miss")) {
    const double t = a["wall_time_s"].get<double>();
    if (a["subject"] != "skyarm/observer/estimate" || t * 1e9 < static_cast<double>(stop_ns)) continue;
    EXPECT_EQ(a["writer"], "observer");
    EXPECT_EQ(a["cause"], "host_timing") << a.dump();
    id = a["alarm_id"];
    raised_s = t;
    std::smatch m;
    const std::string detail = a["detail"];
    if (std::regex_search(detail, m, std::regex(R"(for ([0-9.]+) ms)"))) silence_ms = std::stod(m[1]);
    found = true;
    break;
  }
  ASSERT_TRUE(found) << "no deadline-miss alarm on the estimate topic after the pause\n" << r.report["alarms"].dump(2);
  const double after_stop_ms = raised_s * 1e3 - static_cast<double>(stop_ns) * 1e-6;
  std::cout << "deadline-miss alarm " << after_stop_ms << " ms after SIGSTOP, " << silence_ms
            << " ms after the last estimate arrived\n";
  // Within two deadline periods of the silence the monitor saw, and while the observer was stopped.
  // (DDS times the deadline from its own reception, a little before the listener's timestamp.)
  EXPECT_GT(silence_ms, 0.0);
  EXPECT_LE(silence_ms, 2 * kPeriodMs);
  EXPECT_LT(raised_s * 1e9, static_cast<double>(cont_ns));
  // Recovery: that alarm is cleared after SIGCONT, and estimates flow to the end of the run.
  bool cleared = false;
  for (const auto& a : alarms_of(r.report, "cleared")) {
    if (a["alarm_id"] == id && a["subject"] == "skyarm/observer/estimate") {
      cleared = true;
      EXPECT_GT(a["wall_time_s"].get<double>() * 1e9, static_cast<double>(cont_ns));
    }
  }
  EXPECT_TRUE(cleared) << r.report["alarms"].dump(2);
  EXPECT_GE(r.report["deadline_misses"]["skyarm/observer/estimate"]["by_writer"]["observer"]["total"].get<std::uint64_t>(),
            10u);
  EXPECT_GE(r.report["deadline_misses"]["skyarm/observer/estimate"]["host_timing"].get<std::uint64_t>(), 10u);
  EXPECT_GT(r.report["last_sample_sim_time_s"]["skyarm/observer/estimate"].get<double>(), o.duration - 0.1);
  EXPECT_GT(r.report["last_sample_sim_time_s"]["skyarm/controller/command"].get<double>(), o.duration - 0.1);
}

TEST(Monitor, StartWatchdogFiresWhenTheControllerNeverStarts) {
  const int domain = testing::acquire_test_domain();
  // Read the alarm topic over DDS as a late-joining tool would (alarm_reader).
  runtime::ParticipantOptions po;
  po.profiles_file = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";
  po.domain_id = domain;
  po.name = "monitor_e2e_test";
  runtime::Participant participant(po);
  runtime::Waker waker;
  runtime::Reader<msg::MonitorAlarm> alarms(participant, runtime::ClockMode::kRealtime, &waker,
                                            runtime::ReaderMode::kQueue);
  // "The controller never starts": a command writer that is matched but never writes (a
  // controller hung before its first command). The plant starts once it sees a command
  // writer, so state and estimate flow (and the reference's segment is there); only the command
  // topic stays silent, and DEADLINE never fires before a first sample: the start watchdog is
  // what reports it.
  runtime::Writer<msg::ControlCommand> silent_controller(participant, runtime::ClockMode::kRealtime);
  ::unsetenv("SKYARM_NETEM");
  testing::TempDir tmp;
  const std::string plant_cfg = tmp.path() + "/plant.yaml";
  std::ofstream(plant_cfg) << "plant:\n  min_state_readers: 2\n";  // observer, monitor
  const std::string monitor_cfg = tmp.path() + "/monitor.yaml";
  {
    std::string text = read_text(std::string(SKYARM_SOURCE_DIR) + "/deploy/config/monitor.yaml");
    text = std::regex_replace(text, std::regex(R"(\n  start_timeout_s:[^\n]*)"), "\n  start_timeout_s: 4");
    std::ofstream(monitor_cfg) << text;
  }
  const std::string report_path = tmp.path() + "/report.json";
  const std::vector<std::string> common{
      "--mode", "realtime", "--domain", std::to_string(domain), "--profiles", po.profiles_file, "--scenario",
      std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml", "--startup-timeout", "20"};
  auto args = [&](const char* name, const std::vector<std::string>& extra) {
    std::vector<std::string> a{bin(name)};
    a.insert(a.end(), common.begin(), common.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  testing::ProcessGroup group;
  group.start("monitor", args("monitor", {"--config", monitor_cfg, "--report", report_path}),
              tmp.path() + "/monitor.log");
  group.start("observer", args("observer", {}), tmp.path() + "/observer.log");
  group.start("reference", args("reference", {}), tmp.path() + "/reference.log");
  group.start("plant", args("plant", {"--config", plant_cfg}), tmp.path() + "/plant.log");
  // The plant publishes state 0 and waits for its command (which never comes), the observer
  // and the reference follow it; the watchdog fires 2.5 s after the monitor started. Then stop
  // everything with SIGTERM (the monitor writes its report on it).
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while ((read_text(tmp.path() + "/monitor.log").find("start_timeout") == std::string::npos ||
          read_text(tmp.path() + "/observer.log").find("armed at") == std::string::npos) &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  group.kill_all();
  for (const auto& p : group.processes()) EXPECT_EQ(p.status, 0) << p.name << "\n" << group.report();
  const std::string log = read_text(tmp.path() + "/monitor.log");
  // The console line of the command topic (aggregated: one per topic per second).
  EXPECT_TRUE(std::regex_search(log, std::regex(R"(ALARM skyarm/controller/command: .*start_timeout)"))) << log;
  const json report = json::parse(read_text(report_path));
  // The command topic is missing and never starts. On a quiet host nothing else is missing at
  // 4 s; on a loaded one the others may start later than that, and then they are reported as
  // started late (their alarm cleared), which the command topic never is.
  const json missing = report["start_watchdog"]["missing"];
  const json late = report["start_watchdog"]["started_late"];
  EXPECT_NE(std::find(missing.begin(), missing.end(), "skyarm/controller/command"), missing.end()) << report.dump(2);
  EXPECT_EQ(std::find(late.begin(), late.end(), "skyarm/controller/command"), late.end()) << report.dump(2);
  for (const auto& t : missing) {
    if (t != "skyarm/controller/command") {
      EXPECT_NE(std::find(late.begin(), late.end(), t), late.end()) << t;
    }
  }
  const auto timeouts = alarms_of(report, "start_timeout");
  ASSERT_EQ(timeouts.size(), missing.size()) << report["alarms"].dump(2);
  for (const auto& a : timeouts) {
    EXPECT_EQ(a["cause"], "not_started");
    EXPECT_DOUBLE_EQ(a["bound"].get<double>(), 4.0);
  }
  EXPECT_EQ(report["all_held"], false);  // no controller: nothing held
  EXPECT_GT(report["samples"]["skyarm/plant/state"].get<std::uint64_t>(), 0u);
  // The same alarm went out on skyarm/monitor/alarm (reliable): read it back.
  std::vector<msg::MonitorAlarm> got;
  for (int i = 0; i < 50 && got.empty(); ++i) {
    alarms.take_all(&got);
    if (got.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  bool on_dds = false;
  for (const auto& a : got) {
    if (a.kind() == msg::ALARM_START_TIMEOUT) {
      on_dds = true;
      EXPECT_EQ(a.cause(), msg::CAUSE_NOT_STARTED);
      EXPECT_EQ(a.subject().to_string(), "skyarm/controller/command");
      EXPECT_EQ(a.header().source_id().to_string(), "monitor");
    }
  }
  EXPECT_TRUE(on_dds) << got.size() << " alarms read from the DDS topic";
}

}  // namespace
}  // namespace skyarm
