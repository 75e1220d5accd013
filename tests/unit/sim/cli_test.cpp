// `skyarm sim` end to end: bad input exits 2 with a message naming file, key and problem;
// a good run writes the CSVs and the summary.

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code;
  std::string output;
};

Result run(const std::string& args) {
  const std::string cmd = std::string(SKYARM_BINARY_DIR) + "/bin/skyarm " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed"};
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class SkyarmSim : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("skyarm_sim_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  fs::path dir_;
};

TEST_F(SkyarmSim, BadScenarioExits2NamingFileKeyAndProblem) {
  const std::string bad = write("bad.yaml", "controller:\n  Tc2: -1\n");
  const Result r = run("sim --scenario " + bad + " --no-plots --out " + (dir_ / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(bad), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("controller.Tc2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("must be > 0"), std::string::npos) << r.output;
}

TEST_F(SkyarmSim, UnknownKeyMissingFileBadLawAndBadDurationExit2) {
  const std::string unknown = write("unknown.yaml", "observr:\n  Tc1: 1\n");
  Result r = run("sim --scenario " + unknown + " --no-plots");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("observr"), std::string::npos) << r.output;
  r = run("sim --scenario " + (dir_ / "missing.yaml").string() + " --no-plots");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const std::string paper = std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml";
  r = run("sim --scenario " + paper + " --law smc --no-plots --out " + (dir_ / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--law"), std::string::npos) << r.output;
  r = run("sim --scenario " + paper + " --duration -3 --no-plots --out " + (dir_ / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("duration"), std::string::npos) << r.output;
  r = run("sim --no-plots");
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST_F(SkyarmSim, GoodRunWritesCsvAndSummary) {
  const std::string paper = std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml";
  const fs::path out = dir_ / "out";
  const Result r = run("sim --scenario " + paper + " --law pt-aftsmc --duration 1 --no-plots --out " +
                       out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("pt-aftsmc"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(out / "pt-aftsmc.csv"));
  ASSERT_TRUE(fs::exists(out / "scenario.yaml"));
  std::ifstream csv(out / "pt-aftsmc.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,eta_x,eta_y,eta_z,eta_phi", 0), 0u) << header;
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 1001);
  std::ifstream js(out / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(js);
  EXPECT_EQ(summary["scenario"]["duration"], 1.0);
  EXPECT_TRUE(summary["runs"].contains("pt-aftsmc"));
  // The run ends before Tc1 = 8 s: the guarantees cannot be checked, and say so.
  EXPECT_EQ(summary["runs"]["pt-aftsmc"]["guarantees"][0]["verdict"], "not evaluated");
  EXPECT_EQ(summary["runs"]["pt-aftsmc"]["diverged"], false);
  EXPECT_TRUE(summary.contains("units"));
}

TEST_F(SkyarmSim, ADivergingLoopIsReportedAndStrictExitsOne) {
  // h = 0.05 s: the discrete loop of the paper's gains diverges.
  std::string text;
  {
    std::ifstream in(std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml");
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string key = "control_period:";
  const auto at = text.find("\n" + key);
  ASSERT_NE(at, std::string::npos);
  const auto eol = text.find('\n', at + 1);
  text.replace(at + 1, eol - at - 1, key + " 0.05");
  const std::string scenario = write("diverge.yaml", text);
  const fs::path out = dir_ / "out";
  const std::string args = "sim --scenario " + scenario + " --law pt-aftsmc --duration 10 --no-plots --out " + out.string();
  const Result lenient = run(args);
  ASSERT_EQ(lenient.exit_code, 0) << lenient.output;
  EXPECT_NE(lenient.output.find("pt-aftsmc: DIVERGED at t = "), std::string::npos) << lenient.output;
  EXPECT_EQ(lenient.output.find("nan"), std::string::npos) << lenient.output;
  std::ifstream js(out / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(js);
  EXPECT_EQ(summary["runs"]["pt-aftsmc"]["diverged"], true);
  EXPECT_TRUE(summary["runs"]["pt-aftsmc"]["diverged_at"].is_number());
  EXPECT_TRUE(summary["runs"]["pt-aftsmc"]["overall"]["chattering"].is_number());
  const Result strict = run(args + " --strict");
  EXPECT_EQ(strict.exit_code, 1) << strict.output;
}

}  // namespace
