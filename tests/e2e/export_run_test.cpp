// `skyarm export FILE --out DIR` writes, besides one CSV per topic, the simulator's outputs
// rebuilt from a recorded loop (tools/mcap/export_run.h) by the recorder's own code:
//
//   GIVEN a 2 s lockstep run of the paper scenario recorded by the logger with --mcap
//   THEN `skyarm export --no-plots` writes <law>.csv byte-identical to the logger's own
//        <law>.csv of the same run, the same scenario.yaml, a summary.json with the same
//        metrics and sample accounting that says it was rebuilt from the file, and no figure;
//    AND without --no-plots it writes fig2..fig5 (when python3-matplotlib is installed, which
//        the test asks /usr/bin/python3; when it is not, export exits 1 saying so and naming
//        --no-plots, with the CSV and summary written). One test: under ctest every test runs
//        in its own process, so each test of the fixture would record a run of its own.
//   GIVEN a file with plant states but no controller status THEN per-topic CSVs, a one-line
//        note why there are no plots, exit 0.
//   GIVEN a loop without the scenario attachment and mode metadata THEN exit 2 naming both and
//        the options that supply them, per-topic CSVs written; with --scenario and --mode
//        given, the simulator CSV is written.

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/mcap/mcap.h"
#include "common/runtime/topics.h"
#include "common/recording/raw_topic.h"
#include "common/recording/recorder_schemas.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/lockstep_loop.h"
#include "tests/e2e/process_group.h"
#include "tests/e2e/subprocess.h"

namespace skyarm {
namespace {

namespace fs = std::filesystem;

// The run setup of tests/e2e/recorder_test.cpp (same arguments, same loop).
std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }
const std::string kScenario = std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml";
const std::string kProfiles = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";

using testing::lockstep_args;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct ExportResult {
  int code = -1;
  std::string all;
};

/// Runs `skyarm export ...`; exit code and output.
ExportResult export_(const std::vector<std::string>& extra) {
  std::vector<std::string> a{bin("skyarm"), "export"};
  a.insert(a.end(), extra.begin(), extra.end());
  test::Subprocess p(a);
  const auto status = p.wait(120);
  ExportResult r;
  r.all = p.all();
  if (status && WIFEXITED(*status)) r.code = WEXITSTATUS(*status);
  return r;
}

bool have_matplotlib() { return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0; }

class ExportRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new testing::TempDir();
    const int domain = testing::acquire_test_domain();
    const std::string dir = tmp_->path();
    testing::ProcessGroup group;
    group.start("logger", lockstep_args("logger", domain, {"--out", dir + "/out", "--no-plots", "--mcap", dir + "/run.mcap"}),
                dir + "/logger.log");
    testing::start_lockstep_loop(group, domain, dir, 2.0);
    ok_ = group.wait_all(std::chrono::seconds(300));
    report_ = group.report();
    for (const auto& p : group.processes()) ok_ = ok_ && p.status == 0;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(ok_) << "the recorded lockstep run failed\n" << report_; }
  static std::string dir() { return tmp_->path(); }

  static testing::TempDir* tmp_;
  static bool ok_;
  static std::string report_;
};
testing::TempDir* ExportRun::tmp_ = nullptr;
bool ExportRun::ok_ = false;
std::string ExportRun::report_;

TEST_F(ExportRun, RebuildsTheLoggersCsvByteForByteItsSummaryAndTheFigures) {
  const std::string out = dir() + "/export";
  const ExportResult r = export_({dir() + "/run.mcap", "--out", out, "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.all;
  EXPECT_NE(r.all.find("the simulator's CSV, lockstep"), std::string::npos) << r.all;
  // Per-topic CSVs as before.
  EXPECT_TRUE(fs::exists(out + "/skyarm_plant_state.csv")) << r.all;
  EXPECT_TRUE(fs::exists(out + "/skyarm_controller_status.csv")) << r.all;
  // The simulator's CSV: the same bytes as the logger's.
  const std::string logger_csv = read_file(dir() + "/out/pt-aftsmc.csv");
  const std::string export_csv = read_file(out + "/pt-aftsmc.csv");
  ASSERT_GT(logger_csv.size(), 1000u);
  EXPECT_GT(std::count(export_csv.begin(), export_csv.end(), '\n'), 1000) << "2 s at 1 kHz";
  EXPECT_TRUE(export_csv == logger_csv) << "exported " << export_csv.size() << " bytes, logger " << logger_csv.size();
  EXPECT_EQ(read_file(out + "/scenario.yaml"), read_file(dir() + "/out/scenario.yaml"));
  // summary.json: the same metrics and accounting; says where it came from.
  const auto logger = nlohmann::json::parse(read_file(dir() + "/out/summary.json"));
  const auto exported = nlohmann::json::parse(read_file(out + "/summary.json"));
  ASSERT_TRUE(exported.contains("runs")) << exported.dump(2).substr(0, 2000);
  auto metrics = [](nlohmann::json runs) {
    for (auto& [law, m] : runs.items()) m.erase("real_time_factor");
    return runs;
  };
  EXPECT_EQ(metrics(exported["runs"]), metrics(logger["runs"]));
  for (const char* key : {"mode", "records", "samples", "missing", "rejected_samples", "recording_restarts",
                          "reference_lead_s"}) {
    EXPECT_EQ(exported["distributed"][key], logger["distributed"][key]) << key;
  }
  EXPECT_EQ(exported["distributed"]["missing"], nlohmann::json::object());
  EXPECT_EQ(exported["rebuilt_from"]["file"], dir() + "/run.mcap");
  EXPECT_EQ(exported["rebuilt_from"]["tool"], "skyarm export");
  EXPECT_EQ(exported["rebuilt_from"]["closed_cleanly"], true);
  EXPECT_EQ(exported["scenario_yaml"], logger["scenario_yaml"]);
  EXPECT_FALSE(fs::exists(out + "/fig3_position.png"));

  // With plots (one test: every test of the fixture would record its own run under ctest).
  {
    const std::string plots = dir() + "/plots";
    const ExportResult p = export_({dir() + "/run.mcap", "--out", plots});
    EXPECT_TRUE(fs::exists(plots + "/pt-aftsmc.csv")) << p.all;
    EXPECT_TRUE(fs::exists(plots + "/summary.json")) << p.all;
    if (have_matplotlib()) {
      ASSERT_EQ(p.code, 0) << p.all;
      for (const char* f : {"fig2_disturbance.png", "fig3_position.png", "fig4_attitude.png", "fig5_joints.png"}) {
        ASSERT_TRUE(fs::exists(plots + "/" + f)) << f << "\n" << p.all;
        EXPECT_GT(fs::file_size(plots + "/" + f), 10000u) << f;
      }
    } else {
      std::printf("python3-matplotlib is not installed: checking the export says so\n");
      EXPECT_EQ(p.code, 1) << p.all;
      EXPECT_NE(p.all.find("matplotlib"), std::string::npos) << p.all;
      EXPECT_NE(p.all.find("--no-plots"), std::string::npos) << p.all;
    }
    std::printf("%s", p.all.c_str());
  }
}

// ---- synthetic files (no DDS) ----------------------------------------------------------------

/// A small recording: `steps` plant states, with controller statuses if `statuses`, with the
/// recorder's run configuration if `configuration`.
void write_recording(const std::string& path, int steps, bool statuses, bool configuration) {
  mcap::Writer w(path);
  auto channel = [&](const runtime::TopicDescription& t) {
    const recording::RecorderSchema s = recording::recorder_schema(t);
    return w.add_channel(w.add_schema(s.name, s.encoding, s.data), t.name, "cdr", {{"dds_type", t.type_name}});
  };
  const std::uint16_t state_ch = channel(*runtime::find_topic(runtime::topic::kPlantState));
  const std::uint16_t status_ch = channel(*runtime::find_topic(runtime::topic::kControllerStatus));
  if (configuration) {
    w.add_metadata("skyarm.run", {{"mode", "lockstep"}});
    w.add_attachment("scenario.yaml", "application/yaml", read_file(kScenario), 0, 0);
  }
  const std::vector<double> zero(8, 0.0);
  for (int k = 0; k < steps; ++k) {
    msg::PlantState s;
    s.header().seq(k);
    s.header().sim_time(k * 1e-3);
    s.eta(zero);
    s.eta_dot(zero);
    s.u_applied(zero);
    s.applied_controller("controller/pt-aftsmc");
    mcap::Message m;
    m.channel_id = state_ch;
    m.sequence = static_cast<std::uint32_t>(k + 1);
    m.log_time = m.publish_time = 1000000000ull + static_cast<std::uint64_t>(k) * 1000000ull;
    m.data = recording::encode(s);
    w.write(m);
    if (!statuses) continue;
    msg::ControllerStatus c;
    c.header().seq(k);
    c.header().state_seq(k);
    c.header().reference_seq(msg::kNoInput);
    c.controller_id("controller/pt-aftsmc");
    c.law("pt-aftsmc");
    c.rho(0.5);
    c.u(zero);
    m.channel_id = status_ch;
    m.data = recording::encode(c);
    w.write(m);
  }
  w.close();
}

class ExportRunFiles : public ::testing::Test {
 protected:
  testing::TempDir tmp_;
};

TEST_F(ExportRunFiles, ARecordingWithoutALoopGetsTheTopicCsvsAndANote) {
  const std::string file = tmp_.path() + "/states.mcap";
  write_recording(file, 5, /*statuses=*/false, /*configuration=*/true);
  const ExportResult r = export_({file, "--out", tmp_.path() + "/o"});
  ASSERT_EQ(r.code, 0) << r.all;
  EXPECT_NE(r.all.find("no simulator CSV or plots: " + file + " holds no control loop (5 decodable skyarm/plant/state and 0 "
                       "skyarm/controller/status samples"),
            std::string::npos)
      << r.all;
  EXPECT_TRUE(fs::exists(tmp_.path() + "/o/skyarm_plant_state.csv"));
  EXPECT_FALSE(fs::exists(tmp_.path() + "/o/summary.json"));
}

TEST_F(ExportRunFiles, ALoopWithoutItsConfigurationExits2NamingWhatIsMissing) {
  const std::string file = tmp_.path() + "/bare.mcap";
  write_recording(file, 5, /*statuses=*/true, /*configuration=*/false);
  ExportResult r = export_({file, "--out", tmp_.path() + "/o"});
  EXPECT_EQ(r.code, 2) << r.all;
  EXPECT_NE(r.all.find("cannot rebuild <law>.csv, summary.json and the plots: " + file +
                       " has no the attachment \"scenario.yaml\""),
            std::string::npos)
      << r.all;
  EXPECT_NE(r.all.find("--scenario FILE"), std::string::npos) << r.all;
  EXPECT_NE(r.all.find("\"skyarm.run\" key \"mode\""), std::string::npos) << r.all;
  EXPECT_NE(r.all.find("the per-topic CSVs are written"), std::string::npos) << r.all;
  EXPECT_TRUE(fs::exists(tmp_.path() + "/o/skyarm_plant_state.csv"));
  EXPECT_TRUE(fs::exists(tmp_.path() + "/o/skyarm_controller_status.csv"));
  EXPECT_FALSE(fs::exists(tmp_.path() + "/o/pt-aftsmc.csv"));

  // Supplied on the command line: written (gaps: no truth/estimate/reference recorded -> 2
  // unless --allow-partial, in lockstep).
  r = export_({file, "--out", tmp_.path() + "/p", "--scenario", kScenario, "--mode", "realtime", "--no-plots"});
  EXPECT_EQ(r.code, 0) << r.all;
  EXPECT_TRUE(fs::exists(tmp_.path() + "/p/pt-aftsmc.csv")) << r.all;
  EXPECT_NE(r.all.find("5 step(s) without a truth sample"), std::string::npos) << r.all;
  r = export_({file, "--out", tmp_.path() + "/q", "--scenario", kScenario, "--mode", "lockstep", "--no-plots"});
  EXPECT_EQ(r.code, 2) << r.all;
  EXPECT_NE(r.all.find("the lockstep loop has"), std::string::npos) << r.all;
  r = export_({file, "--out", tmp_.path() + "/q", "--mode", "sometimes", "--no-plots"});
  EXPECT_EQ(r.code, 2) << r.all;
  EXPECT_NE(r.all.find("--mode 'sometimes' is not lockstep or realtime"), std::string::npos) << r.all;
}

}  // namespace
}  // namespace skyarm
