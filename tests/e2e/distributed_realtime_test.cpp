/// @file
/// End to end, realtime: `skyarm launch deploy/launch/demo.yaml` (plant, reference, observer,
/// PT-AFTSMC controller, logger as separate processes over Fast DDS on loopback, the plant on
/// its 1 kHz wall-clock timer) for the paper scenario. Label: e2e. Domains from tests/common/test_domain.h.
///
/// Every test runs the launcher as a child (tests/e2e/subprocess.h): its own process group,
/// SIGKILLed with everything under it if the test fails or times out; temp dirs are removed.
///
/// Convergence check (PT-AFTSMC promises w = 0 for t >= t0 + Tc2 + Tc3 = 10 s) and its
/// tolerance. The in-process simulator checks max_i |w_i| <= 1e-2 after the deadline
/// (docs/algorithm.md §7's band). In realtime the controller acts on a state one loop latency old
/// and compares it with eta_d at its own, later, time (docs/algorithm.md §4 "Timing inputs"), and
/// the plant applies a command that is one "applied command age" old; on the paper's
/// reference (x_d = 20 cos t, y_d = 20 sin t, |eta_dot_d| <= 20 m/s) a staleness tau shows as
/// a tracking error of about 20 m/s * tau. On a shared 2-core machine a tick is sometimes
/// several ms late, so the WORST sample is a property of the machine, not of the law. So,
/// over the samples after the deadline (max_i |w_i|, from the logger's CSV):
///   - median <= 1e-2 + 20 m/s * (median applied-command age the plant measured in this run;
///     about one 1 ms period, since a command computed from state k is applied at tick k+1).
///     On a quiet machine the median is ~3e-3, inside the band itself; with the two cores also
///     busy with other tests it was seen at 1.09e-2 with the loop healthy,
///   - 99th percentile <= 1e-2 + 20 m/s * max(5 ms, p99 of the applied-command age the plant
///     measured in this run) (5 ms: the state/command DEADLINE, the staleness beyond which the
///     system itself reports a fault; 0.11 on a quiet machine),
///   - worst <= 1e-2 + 20 m/s * (the largest applied-command age the plant measured in this
///     run, from its summary): every excursion is explained by a measured delay,
/// A diverging or mis-wired loop is off by metres and fails all three.
/// Rows the logger filled in (a best-effort sample it did not receive is "filled with the
/// previous step's value", components/logger/node.h) are not measurements: a filled state next
/// to a fresh reference reads as 20 m/s * 1 ms of error per missing step. They are recognised
/// exactly (eta, or eta_d, identical to the previous row's: on this trajectory eta and eta_d
/// change every step) and left out; the test also requires that they are under 10 % of the
/// rows.

#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/common/test_domain.h"
#include "tests/e2e/subprocess.h"

namespace skyarm::test {
namespace {

constexpr double kTrackingBand = 1e-2;        // docs/algorithm.md §7
constexpr double kMaxReferenceSpeed = 20.0;   // m/s, |d/dt 20 cos t|
constexpr double kStalenessBudget = 5e-3;     // s, the command/state DEADLINE

/// max_i |eta_i - eta_d_i| per CSV row for rows with t >= t_from, and the last row's value.
struct TrackingErrors {
  std::vector<double> after;  // sorted, measured rows only
  std::size_t rows = 0;
  std::size_t filled = 0;
};

TrackingErrors tracking_errors(const std::string& csv_path, double t_from) {
  std::ifstream csv(csv_path);
  if (!csv) throw std::runtime_error("cannot read " + csv_path);
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> names;
  {
    std::stringstream header(line);
    std::string name;
    while (std::getline(header, name, ',')) names.push_back(name);
  }
  const char* coords[] = {"x", "y", "z", "phi", "theta", "psi", "q1", "q2"};
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const char* c : coords) {
    const auto eta = std::find(names.begin(), names.end(), std::string("eta_") + c);
    const auto eta_d = std::find(names.begin(), names.end(), std::string("eta_d_") + c);
    if (eta == names.end() || eta_d == names.end()) throw std::runtime_error("CSV lacks eta/eta_d columns");
    pairs.emplace_back(eta - names.begin(), eta_d - names.begin());
  }
  TrackingErrors out;
  std::vector<double> row, previous;
  while (std::getline(csv, line)) {
    row.clear();
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    if (row.size() != names.size()) throw std::runtime_error("ragged CSV row: " + line.substr(0, 80));
    ++out.rows;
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
    if (same_eta || same_eta_d) {
      ++out.filled;
      continue;
    }
    if (row[0] >= t_from) out.after.push_back(worst);
  }
  std::sort(out.after.begin(), out.after.end());
  return out;
}

double quantile(const std::vector<double>& sorted, double q) {
  return sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
}

struct CommandAge {
  double p50 = -1.0;  ///< s; -1 if the plant's summary has no such line
  double p99 = -1.0;
  double max = -1.0;
};

/// The plant's "applied command age n=.. p50=A ms p99=P ms max=M ms" from its summary line.
CommandAge command_age(const std::string& launch_out) {
  std::smatch m;
  const std::regex re(R"(applied command age n=\d+ p50=([0-9.]+) ms p99=([0-9.]+) ms max=([0-9.]+) ms)");
  if (!std::regex_search(launch_out, m, re)) return {};
  return {std::stod(m[1]) * 1e-3, std::stod(m[2]) * 1e-3, std::stod(m[3]) * 1e-3};
}

/// The processes' summary, warning and error lines of a launch's output: what a failed
/// tracking bound needs to be explained (which process was late, what the controller did).
std::string diagnostics(const std::string& launch_output) {
  std::istringstream in(launch_output);
  std::string line, out;
  int n = 0;
  while (std::getline(in, line) && n < 80) {
    if (line.find("summary:") != std::string::npos || line.find("[warning]") != std::string::npos ||
        line.find("[error]") != std::string::npos || line.find("promise ") != std::string::npos) {
      out += line + "\n";
      ++n;
    }
  }
  return out;
}

std::string demo_file() { return std::string(SKYARM_SOURCE_DIR) + "/deploy/launch/demo.yaml"; }

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

/// The pids the launcher reported starting ("started NAME (pid N)").
std::vector<pid_t> started_pids(const std::string& launcher_err) {
  std::vector<pid_t> pids;
  const std::regex re(R"(started [A-Za-z0-9_.-]+ \(pid (\d+)\))");
  for (auto it = std::sregex_iterator(launcher_err.begin(), launcher_err.end(), re);
       it != std::sregex_iterator(); ++it) {
    pids.push_back(static_cast<pid_t>(std::stol((*it)[1])));
  }
  return pids;
}

pid_t started_pid(const std::string& launcher_err, const std::string& name) {
  std::smatch m;
  const std::regex re("started " + name + R"( \(pid (\d+)\))");
  return std::regex_search(launcher_err, m, re) ? static_cast<pid_t>(std::stol(m[1])) : -1;
}

bool alive(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const auto paren = line.rfind(')');
  return paren != std::string::npos && paren + 2 < line.size() && line[paren + 2] != 'Z';
}

void expect_all_gone(const std::vector<pid_t>& pids) {
  for (pid_t pid : pids) {
    for (int i = 0; i < 100 && alive(pid); ++i) ::usleep(50 * 1000);
    EXPECT_FALSE(alive(pid)) << "process " << pid << " outlived the launch";
    if (alive(pid)) ::kill(pid, SIGKILL);
  }
}

TEST(DistributedRealtime, PaperScenarioConvergesWithinThePtAftsmcGuarantee) {
  TempDir dir;
  const std::string out = dir.path() + "/out";
  const std::string domain = std::to_string(skyarm::testing::acquire_test_domain());
  Subprocess launch({skyarm_binary(), "launch", demo_file(), "--domain", domain, "--out", out,
                     "--set", "law=pt-aftsmc"});
  // While it runs, the topic tools must see the system.
  ASSERT_TRUE(launch.wait_for_output("started plant", 30)) << launch.all();
  {
    Subprocess echo({skyarm_binary(), "topic", "echo", "skyarm/plant/state", "--count", "2",
                     "--domain", domain, "--wait", "20"});
    const auto st = echo.wait(40);
    ASSERT_TRUE(st) << echo.all();
    EXPECT_EQ(exit_code(*st), 0) << echo.all();
    EXPECT_NE(echo.out().find("eta: ["), std::string::npos) << echo.all();
    EXPECT_NE(echo.out().find("source_id: \"plant\""), std::string::npos) << echo.all();
  }
  {
    Subprocess hz({skyarm_binary(), "topic", "hz", "skyarm/controller/command", "--duration", "2",
                   "--domain", domain, "--wait", "20"});
    const auto st = hz.wait(40);
    ASSERT_TRUE(st) << hz.all();
    EXPECT_EQ(exit_code(*st), 0) << hz.all();
    EXPECT_NE(hz.out().find("skyarm/controller/command: summary:"), std::string::npos) << hz.all();
    EXPECT_EQ(hz.out().find("summary: 0 samples"), std::string::npos) << hz.all();
  }
  {
    Subprocess list({skyarm_binary(), "topic", "list", "--domain", domain, "--wait", "2"});
    const auto st = list.wait(30);
    ASSERT_TRUE(st) << list.all();
    EXPECT_EQ(exit_code(*st), 0) << list.all();
    EXPECT_NE(list.out().find("skyarm/plant/state"), std::string::npos) << list.all();
    EXPECT_NE(list.out().find("skyarm::msg::ControlCommand"), std::string::npos) << list.all();
  }
  const auto status = launch.wait(180);
  ASSERT_TRUE(status) << "launch did not finish\n" << launch.all();
  ASSERT_EQ(exit_code(*status), 0) << launch.all();
  expect_all_gone(started_pids(launch.err()));

  std::ifstream file(out + "/summary.json");
  ASSERT_TRUE(file) << "no summary.json\n" << launch.all();
  const nlohmann::json summary = nlohmann::json::parse(file);
  const auto& run = summary.at("runs").at("pt-aftsmc");
  const nlohmann::json* guarantee = nullptr;
  for (const auto& g : run.at("guarantees")) {
    if (g.at("name") == "pt-aftsmc") guarantee = &g;
  }
  ASSERT_NE(guarantee, nullptr) << run.dump(2);
  const double deadline = guarantee->at("deadline").get<double>();
  const TrackingErrors errors = tracking_errors(out + "/pt-aftsmc.csv", deadline);
  ASSERT_GT(errors.after.size(), 9000u) << "too few samples after the deadline " << deadline;
  const double p50 = quantile(errors.after, 0.5);
  const double p99 = quantile(errors.after, 0.99);
  const double worst = errors.after.back();
  const CommandAge ages = command_age(launch.out() + launch.err());
  const double age = ages.max;
  ASSERT_GT(age, 0.0) << "no applied-command age in the plant's summary\n" << launch.all();
  RecordProperty("tracking_error_after_deadline_p50", std::to_string(p50));
  RecordProperty("tracking_error_after_deadline_p99", std::to_string(p99));
  RecordProperty("tracking_error_after_deadline_max", std::to_string(worst));
  RecordProperty("max_applied_command_age_s", std::to_string(age));
  std::cout << "after t = " << deadline << " s: max_i |w_i| p50 " << p50 << ", p99 " << p99 << ", max "
            << worst << " over " << errors.after.size() << " measured rows (" << errors.filled << " of "
            << errors.rows << " rows filled by the logger); max applied command age " << age << " s\n";
  EXPECT_LE(p50, kTrackingBand + kMaxReferenceSpeed * ages.p50) << diagnostics(launch.all());
  EXPECT_LE(p99, kTrackingBand + kMaxReferenceSpeed * std::max(kStalenessBudget, ages.p99));
  EXPECT_LE(worst, kTrackingBand + kMaxReferenceSpeed * age);
  EXPECT_LE(errors.filled * 10, errors.rows) << "the logger missed too much to judge the run";
  // It really was the distributed realtime loop: the plant stepped the whole scenario on its
  // timer, applying commands (its summary), and the logger recorded it.
  EXPECT_EQ(summary.at("distributed").at("mode"), "realtime");
  EXPECT_NE((launch.out() + launch.err()).find("summary: steps 20000 (t = 20.000 s)"), std::string::npos)
      << launch.all();
  EXPECT_GE(summary.at("distributed").at("records").get<long>(), 18000) << summary.at("distributed").dump(2);
}

TEST(DistributedRealtime, KillingAComponentFailsTheLaunchNamingIt) {
  TempDir dir;
  const std::string domain = std::to_string(skyarm::testing::acquire_test_domain());
  Subprocess launch({skyarm_binary(), "launch", demo_file(), "--domain", domain, "--out",
                     dir.path() + "/out", "--grace", "3"});
  ASSERT_TRUE(launch.wait_for_output("started plant", 30)) << launch.all();
  const pid_t observer = started_pid(launch.err(), "observer");
  ASSERT_GT(observer, 0) << launch.all();
  // Let the loop close, then kill the observer outright.
  ::sleep(3);
  ASSERT_TRUE(alive(observer)) << launch.all();
  ::kill(observer, SIGKILL);
  const auto status = launch.wait(60);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 1) << launch.all();
  EXPECT_NE(launch.err().find("failed: observer (pid " + std::to_string(observer) +
                              ") was killed by signal 9 (SIGKILL)"),
            std::string::npos)
      << launch.all();
  expect_all_gone(started_pids(launch.err()));
}

TEST(DistributedRealtime, BadLaunchFileExitsTwoAndStartsNothing) {
  TempDir dir;
  std::ifstream demo(demo_file());
  std::string text((std::istreambuf_iterator<char>(demo)), std::istreambuf_iterator<char>());
  const auto at = text.find("executable: controller");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("executable: controller").size(), "executable: controler");
  const std::string file = dir.file("demo-typo.yaml", text);
  const std::string domain = std::to_string(skyarm::testing::acquire_test_domain());
  // The copy lives elsewhere: its ${launch_dir}-relative inputs are pointed back at the tree, so
  // the typo is the only thing wrong with it.
  const std::string deploy = std::string(SKYARM_SOURCE_DIR) + "/deploy";
  Subprocess launch({skyarm_binary(), "launch", file, "--domain", domain, "--out", dir.path(), "--set",
                     "scenario=" + deploy + "/scenarios/paper.yaml", "--set",
                     "profiles=" + deploy + "/qos/skyarm_profiles.xml", "--set", "config_dir=" + deploy + "/config"});
  const auto status = launch.wait(30);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 2) << launch.all();
  EXPECT_NE(launch.err().find("executable: 'controler' is not an executable file"),
            std::string::npos)
      << launch.all();
  EXPECT_EQ(launch.err().find("started"), std::string::npos) << launch.all();
}

}  // namespace
}  // namespace skyarm::test
