/// @file
/// End to end, the realtime demo launch (deploy/launch/demo.yaml: plant, reference, observer,
/// PT-AFTSMC controller, monitor, logger) run by `skyarm launch`, shortened to 11 s of the
/// paper's scenario (a copy with `duration: 11`), on its own test domain:
///
///   RealtimeRunRechecksAsLive   the recording starts at step 0 (state seq 0 and the first
///                               sample of every loop topic, seq 0 of each writer, are in
///                               run.mcap: the plant waits
///                               for the logger's and the monitor's readers), and `skyarm
///                               recheck` of it, with the live monitor's configuration taken
///                               from monitor_report.json beside it, gives the live verdicts:
///                               the same promise verdicts, levels and causes (deadline misses
///                               per topic: the late-sender counts, which header times decide,
///                               agree; the arrival totals are printed), every
///                               deadline-miss alarm with a
///                               measured gap above the deadline. A truncated copy is re-checked
///                               as partial (exit 3, "partial: stopped at byte").
///   CtrlCLeavesEveryOutput      SIGINT to the launcher mid-run: exit 0, and every output the
///                               demo lists is there (MCAP, CSV, summary.json, scenario.yaml,
///                               the six figures, monitor_report.json).
/// Label e2e, RUN_SERIAL (realtime loops). About 60 s.

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/mcap/mcap.h"
#include "common/recording/raw_topic.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/process_group.h"
#include "tests/e2e/subprocess.h"

namespace skyarm {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }
std::string src(const char* path) { return std::string(SKYARM_SOURCE_DIR) + "/" + path; }

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// The paper's scenario with another duration, in `dir`.
std::string short_scenario(const std::string& dir, double duration) {
  std::string text = read_text(src("deploy/scenarios/paper.yaml"));
  text = std::regex_replace(text, std::regex(R"((^|\n)duration:[^\n]*)"), "$1duration: " + std::to_string(duration));
  const std::string path = dir + "/paper_short.yaml";
  std::ofstream(path) << text;
  return path;
}

std::vector<std::string> launch_args(const std::string& out, const std::string& scenario, int domain) {
  return {bin("skyarm"), "launch", src("deploy/launch/demo.yaml"), "--out", out, "--domain", std::to_string(domain),
          "--set", "scenario=" + scenario};
}

int exit_code(std::optional<int> status) {
  if (!status) return -1;
  return WIFEXITED(*status) ? WEXITSTATUS(*status) : 128 + WTERMSIG(*status);
}

/// Current (not superseded) promise records by subject.
std::map<std::string, json> current_promises(const json& report) {
  std::map<std::string, json> out;
  for (const auto& p : report.at("promises")) {
    if (!p.at("superseded").get<bool>()) out[p.at("subject").get<std::string>()] = p;
  }
  return out;
}

TEST(MonitorRecheck, RealtimeRunRechecksAsLive) {
  testing::TempDir tmp;
  const int domain = testing::acquire_test_domain();
  const std::string out = tmp.path() + "/demo";
  {
    test::Subprocess launch(launch_args(out, short_scenario(tmp.path(), 11.0), domain));
    const int rc = exit_code(launch.wait(90.0));
    ASSERT_EQ(rc, 0) << launch.all();
  }
  const std::string mcap_path = out + "/run.mcap";
  ASSERT_TRUE(fs::exists(mcap_path));
  const json live = json::parse(read_text(out + "/monitor_report.json"));

  // The recording holds the run from step 0: state seq 0, and every loop topic's first sample
  // (the first estimate, command and reference are computed from state 0).
  std::map<std::string, std::uint64_t> first_seq, first_state_seq;
  {
    mcap::Reader reader(mcap_path);
    while (auto m = reader.next()) {
      const auto& channels = reader.summary().channels;
      const auto it = channels.find(m->channel_id);
      if (it == channels.end()) continue;
      msg::SampleHeader h;
      if (!recording::decode(m->data, &h)) continue;
      const std::string& topic = it->second.topic;
      if (!first_seq.count(topic)) {
        first_seq[topic] = h.seq();
        first_state_seq[topic] = h.state_seq();
      }
      first_seq[topic] = std::min(first_seq[topic], static_cast<std::uint64_t>(h.seq()));
      first_state_seq[topic] = std::min(first_state_seq[topic], static_cast<std::uint64_t>(h.state_seq()));
    }
  }
  EXPECT_EQ(first_seq["skyarm/plant/state"], 0u);
  EXPECT_EQ(first_seq["skyarm/plant/truth"], 0u);
  EXPECT_EQ(first_seq["skyarm/observer/estimate"], 0u);
  EXPECT_EQ(first_seq["skyarm/controller/command"], 0u);
  EXPECT_EQ(first_seq["skyarm/reference/trajectory"], 0u);
  std::cout << "first estimate from state " << first_state_seq["skyarm/observer/estimate"]
            << ", first command from state " << first_state_seq["skyarm/controller/command"] << "\n";

  // Re-check with the live monitor's configuration (monitor_report.json beside the file).
  const std::string recheck_json = tmp.path() + "/recheck.json";
  test::Subprocess recheck({bin("skyarm"), "recheck", mcap_path, "--json", recheck_json});
  const int rc = exit_code(recheck.wait(60.0));
  ASSERT_TRUE(rc == 0 || rc == 1) << recheck.all();
  EXPECT_NE(recheck.out().find("the live monitor's configuration"), std::string::npos) << recheck.all();
  const json again = json::parse(read_text(recheck_json));
  EXPECT_EQ(again.at("config"), live.at("config"));
  EXPECT_EQ(rc, live.at("all_held").get<bool>() ? 0 : 1) << recheck.all();
  EXPECT_EQ(again.at("verdicts"), live.at("verdicts")) << recheck.all();

  const auto lp = current_promises(live), rp = current_promises(again);
  ASSERT_EQ(lp.size(), rp.size()) << live.at("promises").dump(2) << "\n" << again.at("promises").dump(2);
  for (const auto& [subject, p] : lp) {
    ASSERT_TRUE(rp.count(subject)) << subject;
    const json& q = rp.at(subject);
    EXPECT_EQ(p.at("verdict"), q.at("verdict")) << subject << "\n" << p.dump(2) << "\n" << q.dump(2);
    EXPECT_EQ(p.at("level"), q.at("level")) << subject;
    EXPECT_EQ(p.at("cause"), q.at("cause")) << subject;
    EXPECT_EQ(p.at("checks_after_deadline").get<std::uint64_t>() > 0, q.at("checks_after_deadline").get<std::uint64_t>() > 0);
  }
  // Deadline misses per topic. The late-sender count is decided by the senders' publish times
  // alone, so both count the same (up to the run's last samples: each stops at the
  // SIM_SHUTDOWN it received, and a recorder may lose a sample). The totals apply the same
  // rule to two receivers' arrival times, which are scheduled differently: printed, not
  // asserted (docs/monitor.md, "Re-check").
  for (const auto& [topic, m] : live.at("deadline_misses").items()) {
    const json& n = again.at("deadline_misses").at(topic);
    const double a = m.at("total").get<double>(), b = n.at("total").get<double>();
    const double la = m.at("late_sender").get<double>(), lb = n.at("late_sender").get<double>();
    std::cout << topic << ": live " << a << " (late sender " << la << "), recheck " << b << " (late sender " << lb
              << ")\n";
    EXPECT_LE(std::abs(la - lb), 1.0 + 0.02 * std::max(la, lb)) << topic;
    RecordProperty("misses_live_" + topic, std::to_string(a));
    RecordProperty("misses_recheck_" + topic, std::to_string(b));
  }
  // Every deadline-miss alarm measured a gap above the deadline on the monitor's clock.
  const double period = live.at("config").at("deadline_period_s").get<double>();
  for (const json* r : {&live, &again}) {
    for (const auto& a : r->at("alarms")) {
      if (a.at("kind") == "deadline_miss") {
        EXPECT_GE(a.at("value").get<double>(), period) << a.dump();
      }
    }
  }
  std::cout << "live: misses " << live.at("deadline_miss_causes").dump() << ", alarms " << live.at("alarm_counts").dump()
            << "\nrecheck: misses " << again.at("deadline_miss_causes").dump() << ", alarms "
            << again.at("alarm_counts").dump() << "\n";

  // A truncated copy: partial, exit 3; with --allow-partial, the verdicts' exit code.
  const std::string cut = tmp.path() + "/cut.mcap";
  {
    std::ifstream in(mcap_path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  test::Subprocess partial({bin("skyarm"), "recheck", cut, "--live-report", out + "/monitor_report.json"});
  EXPECT_EQ(exit_code(partial.wait(60.0)), 3) << partial.all();
  EXPECT_TRUE(std::regex_search(partial.out(), std::regex(R"(partial: stopped at byte \d+ of \d+, verdicts cover t <= [0-9.]+ s)")))
      << partial.all();
  test::Subprocess allowed({bin("skyarm"), "recheck", cut, "--allow-partial", "--live-report", out + "/monitor_report.json"});
  const int allowed_rc = exit_code(allowed.wait(60.0));
  EXPECT_TRUE(allowed_rc == 0 || allowed_rc == 1) << allowed.all();
}

TEST(MonitorRecheck, CtrlCLeavesEveryOutput) {
  testing::TempDir tmp;
  const int domain = testing::acquire_test_domain();
  const std::string out = tmp.path() + "/demo";
  test::Subprocess launch(launch_args(out, short_scenario(tmp.path(), 30.0), domain));
  // Mid-run: once the plant's loop is closed (its first command), 4 s more.
  ASSERT_TRUE(launch.wait_for_output("loop closed", 60.0)) << launch.all();
  std::this_thread::sleep_for(std::chrono::seconds(4));
  launch.signal(SIGINT);
  const int rc = exit_code(launch.wait(120.0));  // the logger's stop_grace is 60 s
  EXPECT_EQ(rc, 0) << launch.all();
  EXPECT_EQ(launch.all().find("killed (SIGKILL)"), std::string::npos) << launch.all();
  for (const char* f : {"run.mcap", "pt-aftsmc.csv", "summary.json", "scenario.yaml", "fig2_disturbance.png",
                        "fig3_position.png", "fig4_attitude.png", "fig5_joints.png", "tracking_error.png",
                        "observer_error.png", "monitor_report.json"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f << "\n" << launch.all();
  }
}

}  // namespace
}  // namespace skyarm
