// GIVEN the lockstep loop (plant, observer, reference, controller; docs/architecture.md
//   "Configuration consistency") where the controller loads a scenario with another control
//   period or another Tc2 than the others
// WHEN the plant starts with plant.config_mismatch = refuse (the default)
// THEN it exits 2 before closing the loop, naming the controller and every differing key with
//   both values;
// WHEN it starts with plant.config_mismatch = warn, with the monitor watching
// THEN the loop runs to its end, and the monitor's report says the configuration is not
//   consistent, names the controller and the key, and holds a config_mismatch alarm; a loop
//   whose processes agree reports it consistent.

#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/common/test_domain.h"
#include "tests/e2e/lockstep_loop.h"
#include "tests/e2e/process_group.h"

namespace skyarm {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The paper's scenario file with each (from, to) text replaced, written to dir/name.
std::string scenario_with(const std::string& dir, const std::string& name,
                          const std::vector<std::pair<std::string, std::string>>& replacements) {
  std::string text = slurp(std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml");
  for (const auto& [from, to] : replacements) {
    const std::size_t at = text.find(from);
    if (at == std::string::npos) throw std::runtime_error("paper.yaml has no '" + from + "'");
    text.replace(at, from.size(), to);
  }
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

/// lockstep_args with the scenario file replaced by `scenario` (when not empty).
std::vector<std::string> args_with_scenario(const char* name, int domain, const std::string& scenario,
                                            const std::vector<std::string>& extra = {}) {
  std::vector<std::string> a = testing::lockstep_args(name, domain, extra);
  if (scenario.empty()) return a;
  for (std::size_t i = 0; i + 1 < a.size(); ++i) {
    if (a[i] == "--scenario") a[i + 1] = scenario;
  }
  return a;
}

class ConfigConsistency : public ::testing::Test {
 public:
  testing::TempDir tmp;
  int domain = testing::acquire_test_domain();
  testing::ProcessGroup group;
  std::vector<std::string> args(const char* name, const std::vector<std::string>& extra) {
    return testing::lockstep_args(name, domain, extra);
  }
  /// `readers`: the state readers to wait for (observer, controller, and a monitor).
  std::string plant_config(const std::string& mismatch, int readers) {
    const std::string path = tmp.path() + "/plant.yaml";
    std::ofstream(path) << "plant:\n  min_state_readers: " << readers << "\n  config_mismatch: " << mismatch
                        << "\nlockstep:\n  command_timeout: 60\n";
    return path;
  }
};

TEST_F(ConfigConsistency, ThePlantRefusesToCloseTheLoopWithAControllerOnAnotherPeriodAndTc2) {
  const std::string other = scenario_with(tmp.path(), "h.yaml",
                                          {{"control_period: 0.001", "control_period: 0.002"}, {"Tc2: 8.0", "Tc2: 9"}});
  group.start("observer", args("observer", {}), tmp.path() + "/observer.log");
  group.start("reference", args("reference", {}), tmp.path() + "/reference.log");
  group.start("controller", args_with_scenario("controller", domain, other, {"--law", "pt-aftsmc"}),
              tmp.path() + "/controller.log");
  group.start("plant", args("plant", {"--config", plant_config("refuse", 2), "--duration", "2"}), tmp.path() + "/plant.log");
  // Only the plant: the others wait for its state.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  int status = -1;
  while (std::chrono::steady_clock::now() < until) {
    int st = 0;
    const pid_t pid = group.processes().back().pid;
    if (waitpid(pid, &st, WNOHANG) == pid) {
      status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const std::string log = slurp(tmp.path() + "/plant.log");
  EXPECT_EQ(status, 2) << log;
  EXPECT_NE(log.find("configuration mismatch, the loop is not closed"), std::string::npos) << log;
  EXPECT_NE(log.find("'controller/pt-aftsmc'"), std::string::npos) << log;
  EXPECT_NE(log.find("control_period = 0.002 (here 0.001)"), std::string::npos) << log;
  EXPECT_NE(log.find("controller.Tc2 = 9 (here 8)"), std::string::npos) << log;
  // Observer and reference load the plant's file: not named.
  EXPECT_EQ(log.find("'observer' runs with"), std::string::npos) << log;
  EXPECT_EQ(log.find("'reference' runs with"), std::string::npos) << log;
  EXPECT_EQ(log.find("steps "), std::string::npos) << "the loop ran:\n" << log;
  EXPECT_TRUE(group.processes()[2].status == -1) << "the controller exited:\n" << group.report();
}

nlohmann::json run_with_monitor(ConfigConsistency* t, testing::ProcessGroup& group, const std::string& dir,
                                const std::string& controller_scenario, const std::string& plant_cfg,
                                std::string* report_text) {
  const std::string report = dir + "/monitor_report.json";
  group.start("monitor", testing::lockstep_args("monitor", t->domain, {"--report", report}), dir + "/monitor.log");
  group.start("observer", testing::lockstep_args("observer", t->domain), dir + "/observer.log");
  group.start("reference", testing::lockstep_args("reference", t->domain), dir + "/reference.log");
  group.start("controller", args_with_scenario("controller", t->domain, controller_scenario, {"--law", "pt-aftsmc"}),
              dir + "/controller.log");
  group.start("plant", testing::lockstep_args("plant", t->domain, {"--config", plant_cfg, "--duration", "1"}),
              dir + "/plant.log");
  if (!group.wait_all(std::chrono::seconds(150))) ADD_FAILURE() << "the loop did not end\n" << group.report();
  for (const auto& p : group.processes()) EXPECT_EQ(p.status, 0) << p.name << "\n" << group.report();
  *report_text = slurp(report);
  return nlohmann::json::parse(*report_text, nullptr, false);
}

TEST_F(ConfigConsistency, UnderWarnTheLoopFliesAndTheMonitorReportsTheMismatchedKey) {
  const std::string other = scenario_with(tmp.path(), "tc2.yaml", {{"Tc2: 8.0", "Tc2: 9"}});
  std::string text;
  const nlohmann::json r = run_with_monitor(this, group, tmp.path(), other, plant_config("warn", 3), &text);
  ASSERT_FALSE(r.is_discarded()) << text;
  const auto& c = r.at("configuration");
  EXPECT_EQ(c.at("reference"), "plant") << c.dump(2);
  EXPECT_FALSE(c.at("consistent").get<bool>()) << c.dump(2);
  const auto& ctl = c.at("processes").at("controller/pt-aftsmc");
  EXPECT_FALSE(ctl.at("matches_plant").get<bool>()) << c.dump(2);
  ASSERT_EQ(ctl.at("differences").size(), 1u) << c.dump(2);
  EXPECT_EQ(ctl.at("differences")[0].at("key"), "controller.Tc2");
  EXPECT_EQ(ctl.at("differences")[0].at("plant"), "8");
  EXPECT_EQ(ctl.at("differences")[0].at("process"), "9");
  for (const char* same : {"observer", "reference", "monitor"}) {
    EXPECT_TRUE(c.at("processes").at(same).at("matches_plant").get<bool>()) << same << "\n" << c.dump(2);
  }
  EXPECT_EQ(r.at("alarm_counts").value("config_mismatch", 0), 1) << r.at("alarm_counts").dump();
  EXPECT_NE(slurp(tmp.path() + "/plant.log").find("configuration mismatch: 'controller/pt-aftsmc'"), std::string::npos);
}

TEST_F(ConfigConsistency, ALoopWhoseProcessesAgreeIsReportedConsistent) {
  std::string text;
  const nlohmann::json r = run_with_monitor(this, group, tmp.path(), "", plant_config("refuse", 3), &text);
  ASSERT_FALSE(r.is_discarded()) << text;
  const auto& c = r.at("configuration");
  EXPECT_TRUE(c.at("consistent").get<bool>()) << c.dump(2);
  // Every process of the loop that publishes one: observer, reference, controller, monitor, plant.
  EXPECT_EQ(c.at("processes").size(), 5u) << c.dump(2);
  EXPECT_EQ(r.at("alarm_counts").value("config_mismatch", 0), 0);
}

}  // namespace
}  // namespace skyarm
