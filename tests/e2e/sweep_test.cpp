// `skyarm sweep` end to end (tools/skyarm/sweep_command.cpp): the realtime distributed loop,
// twice, on the state+command round trip.
//
// GIVEN the paper's scenario cut to 11 s (Tc2 + Tc3 = 10 s falls inside the run)
// WHEN `skyarm sweep --link roundtrip --delays 0,20` runs it
// THEN it writes sweep.csv (2 rows), sweep.md, sweep.png and latency_budget.yaml, and the
//      residual error after Tc2 + Tc3 with 20 ms on each of the state and command links is far
//      above the one at 0 ms (in-process, 10 ms + 10 ms already diverges).
// Bad flags exit 2 before anything runs.

#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/common/test_domain.h"
#include "tests/e2e/subprocess.h"

namespace skyarm::test {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cell;
    bool quoted = false;
    for (char c : line) {
      if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        cells.push_back(cell);
        cell.clear();
      } else {
        cell += c;
      }
    }
    cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

double residual(const std::string& text) { return text == "inf" ? INFINITY : std::stod(text); }

TEST(SweepE2E, TwoDelaysOnTheRoundTripWriteTheTablesAndTheResidualGrows) {
  TempDir dir;
  const std::string scenario = std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml";
  const std::string out = dir.path() + "/sweep";
  const std::string domain = std::to_string(skyarm::testing::acquire_test_domain());
  Subprocess sweep({skyarm_binary(), "sweep", "--out", out, "--link", "roundtrip", "--delays", "0,20",
                    "--scenario", scenario, "--duration", "11", "--domain", domain, "--compensation", "off",
                    "--timeout-margin", "40"});
  const auto status = sweep.wait(85);
  ASSERT_TRUE(status.has_value()) << "sweep did not finish within 85 s\n" << sweep.all();
  ASSERT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << sweep.all();
  EXPECT_NE(sweep.out().find("[1/2] roundtrip 0 ms, compensation off"), std::string::npos) << sweep.all();
  EXPECT_NE(sweep.out().find("latency budget (compensation off):"), std::string::npos) << sweep.all();

  const auto rows = csv_rows(read_file(out + "/sweep.csv"));
  ASSERT_EQ(rows.size(), 3u) << read_file(out + "/sweep.csv");
  ASSERT_EQ(rows[0][5], "residual_after_tc23");
  EXPECT_EQ(rows[1][1], "0");
  EXPECT_EQ(rows[2][1], "20");
  EXPECT_EQ(rows[1][3], "0") << "the 0 ms run failed: " << read_file(out + "/sweep.md");
  const double r0 = residual(rows[1][5]);
  const double r20 = residual(rows[2][5]);
  std::printf("residual after Tc2+Tc3: %g at 0 ms, %g at 20 ms + 20 ms\n", r0, r20);
  RecordProperty("residual_0ms", rows[1][5]);
  RecordProperty("residual_20ms", rows[2][5]);
  EXPECT_TRUE(std::isfinite(r0)) << read_file(out + "/sweep.md");
  EXPECT_GT(r20, 10.0 * r0) << read_file(out + "/sweep.md");
  EXPECT_GT(r20, 1e-2) << "20 ms on each link should break the 1e-2 band\n" << read_file(out + "/sweep.md");
  EXPECT_EQ(rows[2][12], "no");

  const std::string md = read_file(out + "/sweep.md");
  EXPECT_NE(md.find("| delay (ms) | compensation |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 20 | off |"), std::string::npos) << md;
  EXPECT_NE(read_file(out + "/latency_budget.yaml").find("# compensation off (the paper's law):"), std::string::npos);
  ASSERT_TRUE(std::filesystem::exists(out + "/sweep.png"));
  EXPECT_GT(std::filesystem::file_size(out + "/sweep.png"), 10000u);
  // Each run kept its own outputs; the round trip put the delay on the plant and the controller.
  const std::string log = read_file(out + "/runs/roundtrip-20ms-comp-off/launch.log");
  EXPECT_NE(log.find("--netem delay=20ms"), std::string::npos) << log.substr(0, 4000);
  EXPECT_TRUE(std::filesystem::exists(out + "/runs/roundtrip-0ms-comp-off/summary.json"));
}

TEST(SweepE2E, BadFlagsExit2WithTheProblemNamed) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases{
      {{"--link", "sensor"}, "--link 'sensor'"},
      {{"--delays", "0,5ms"}, "--delays '0,5ms': element 1"},
      {{"--delays", "5,2"}, "strictly increasing"},
      {{"--compensation", "maybe"}, "--compensation 'maybe'"},
      {{"--duration", "0"}, "--duration 0"},
      {{"--launch", "/nonexistent/launch.yaml"}, "/nonexistent/launch.yaml"},
      {{"--set", "noequals"}, "--set"},
  };
  TempDir dir;
  for (const Case& c : cases) {
    std::vector<std::string> argv{skyarm_binary(), "sweep", "--out", dir.path() + "/out"};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    Subprocess p(argv);
    const auto status = p.wait(30);
    ASSERT_TRUE(status.has_value()) << p.all();
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 2) << c.args[0] << "\n" << p.all();
    EXPECT_NE(p.err().find(c.message), std::string::npos) << "expected '" << c.message << "'\n" << p.all();
  }
}

}  // namespace
}  // namespace skyarm::test
