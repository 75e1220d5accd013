// `skyarm verify` end to end (the real binary): bad input exits 2 naming the problem; a batch's
// worst runs replay with `skyarm sim` to the same metrics; four shards run by the CLI and
// merged give the same report as one run; the plots are written.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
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

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

const char* kScenario = "scenario: short\nduration: 2.5\nobserver: {Tc1: 1.5}\ncontroller: {Tc2: 1.0, Tc3: 1.0}\n";
const char* kBatch =
    "name: cli\nscenario: short.yaml\nruns: 8\nseed: 5\nworst: 2\n"
    "dimensions:\n"
    "  eta.position: {distribution: uniform, min: -10, max: 10}\n"
    "  delay.state: {distribution: grid, min: 0, max: 0.003, points: 4}\n"
    "  delay.command: {distribution: uniform, min: 0, max: 0.002}\n"
    "  actuator.limit_scale: {distribution: uniform, min: 0.2, max: 2}\n"
    "actuator_limit_base: [40, 40, 60, 5, 5, 5, 2, 2]\n"
    "search: {restarts: 2, iterations: 2}\n";

class SkyarmVerify : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("skyarm_verify_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    write("short.yaml", kScenario);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  std::string out(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(SkyarmVerify, BadInputExits2NamingTheProblem) {
  struct Case {
    std::string body, flags, expect;
  };
  const Case cases[] = {
      {"scenario: short.yaml\nruns: 4\ndimensions:\n  eta.x: {distribution: uniform, min: 3, max: -3}\n", "",
       "min > max"},
      {"scenario: short.yaml\nruns: 4\ndimensions:\n  eta.x: {distribution: beta, min: 0, max: 1}\n", "",
       "unknown distribution 'beta'"},
      {"scenario: short.yaml\nruns: 0\n", "", "runs"},
      {"scenario: short.yaml\nruns: 4\n", "--runs 0", "N = 0"},
      {"scenario: short.yaml\nruns: 4\n", "--shard 4/4", "out of range"},
      {"scenario: short.yaml\nruns: 4\n", "--shard 2/x", "--shard"},
      {"scenario: short.yaml\nruns: 4\n", "--jobs -1", "--jobs"},
      {"scenario: missing.yaml\nruns: 4\n", "", "missing.yaml"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const std::string cfg = write("bad" + std::to_string(k++) + ".yaml", c.body);
    const Result r = run("verify --config " + cfg + " " + c.flags + " --no-plots --out " + out("o"));
    EXPECT_EQ(r.exit_code, 2) << c.body << c.flags << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.body << c.flags << "\n" << r.output;
  }
  Result r = run("verify --no-plots --out " + out("o"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--config"), std::string::npos) << r.output;

  // Shards of different configurations.
  const std::string a = write("a.yaml", "scenario: short.yaml\nruns: 2\nseed: 1\n");
  const std::string b = write("b.yaml", "scenario: short.yaml\nruns: 2\nseed: 2\n");
  ASSERT_EQ(run("verify --config " + a + " --shard 0/2 --out " + out("s0")).exit_code, 0);
  ASSERT_EQ(run("verify --config " + b + " --shard 1/2 --out " + out("s1")).exit_code, 0);
  r = run("verify merge --no-plots --out " + out("m") + " " + out("s0") + " " + out("s1"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("different configurations"), std::string::npos) << r.output;
  r = run("verify merge --no-plots --out " + out("m") + " " + out("s0"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("missing"), std::string::npos) << r.output;
}

TEST_F(SkyarmVerify, WorstRunsReplayWithSkyarmSimToTheSameMetrics) {
  const std::string cfg = write("batch.yaml", kBatch);
  const Result r = run("verify --config " + cfg + " --jobs 2 --no-plots --out " + out("v"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json report = nlohmann::json::parse(read(dir_ / "v" / "report.json"));
  ASSERT_EQ(report["worst"].size(), 2u);
  bool some_delay = false;
  for (const auto& w : report["worst"]) {
    std::string cmd = w["replay"].get<std::string>();
    ASSERT_EQ(cmd.rfind("skyarm sim ", 0), 0u) << cmd;
    some_delay = some_delay || cmd.find("--delay-") != std::string::npos;
    // Run it where the scenario file is (the command's paths are relative to the batch dir).
    const std::string full = "cd " + (dir_ / "v").string() + " && " + SKYARM_BINARY_DIR + "/bin/" + cmd + " 2>&1";
    ASSERT_EQ(std::system(full.c_str()), 0) << full;
    const std::string replay_dir = (dir_ / "v" / cmd.substr(cmd.find("--out ") + 6, cmd.find(' ', cmd.find("--out ") + 6) - cmd.find("--out ") - 6)).string();
    const nlohmann::json summary = nlohmann::json::parse(read(fs::path(replay_dir) / "summary.json"));
    const nlohmann::json& m = summary["runs"][w["law"].get<std::string>()];
    EXPECT_EQ(m["overall"]["tracking_settling_time"], w["settling_s"]) << cmd;
    EXPECT_EQ(m["overall"]["final_tracking_error"], w["final_tracking_error"]) << cmd;
    EXPECT_EQ(m["overall"]["saturated_steps"], w["saturated_steps"]) << cmd;
    EXPECT_EQ(m["overall"]["peak_abs_u"], w["peak_abs_u"]) << cmd;
    for (const auto& g : m["guarantees"]) {
      if (g["name"] == "pt-aftsmc") {
        EXPECT_EQ(g["worst_after_deadline"], w["pt_worst_after_deadline"]) << cmd;
      }
      if (g["name"] == "observer") {
        EXPECT_EQ(g["worst_after_deadline"], w["observer_worst_after_deadline"]) << cmd;
      }
    }
  }
  (void)some_delay;  // which worst runs carry a delay depends on the draw; the flags are tested either way
  // replay.sh lists the same commands.
  const std::string script = read(dir_ / "v" / "worst" / "replay.sh");
  EXPECT_NE(script.find("worst-1.yaml"), std::string::npos) << script;
  EXPECT_NE(script.find("worst-2.yaml"), std::string::npos) << script;
}

TEST_F(SkyarmVerify, FourCliShardsMergeToTheSameReportAsOneRunAndPlotsAreWritten) {
  const std::string cfg = write("batch.yaml", kBatch);
  Result r = run("verify --config " + cfg + " --jobs 1 --no-plots --out " + out("one"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string shards;
  for (int k = 0; k < 4; ++k) {
    r = run("verify --config " + cfg + " --jobs 2 --shard " + std::to_string(k) + "/4 --out " + out("s" + std::to_string(k)));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_FALSE(fs::exists(dir_ / ("s" + std::to_string(k)) / "report.json")) << "a shard wrote a report";
    shards += " " + out("s" + std::to_string(k));
  }
  const bool plots = fs::exists("/usr/bin/python3") &&
                     std::system("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") == 0;
  r = run("verify merge " + std::string(plots ? "" : "--no-plots ") + "--out " + out("merged") + shards);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"report.json", "report.md", "runs.csv", "search.csv", "worst/worst-1.yaml"}) {
    EXPECT_EQ(read(dir_ / "one" / f), read(dir_ / "merged" / f)) << f;
  }
  if (plots) {
    for (const char* png : {"settling_hist.png", "settling_cdf.png", "envelope_delay_state.png",
                            "envelope_actuator_limit_scale.png"}) {
      EXPECT_GT(fs::file_size(dir_ / "merged" / png), 1000u) << png;
    }
  }
}

}  // namespace
