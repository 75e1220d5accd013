// `skyarm info` and `skyarm export` end to end (the real binary, on files made by
// mcap_interop_fixture): reports, CSV output, and the exit codes for foreign, missing and
// truncated files, unknown topics and an unwritable output directory.

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/unit/mcap/mcap_test_util.h"

namespace {

namespace fs = std::filesystem;
using skyarm::mcap::test::TempDir;

struct Result {
  int exit_code;
  std::string output;
};

Result run(const std::string& cmd) {
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed"};
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

const std::string kBin = std::string(SKYARM_BINARY_DIR) + "/bin/";

class McapCli : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = dir_.file("run.mcap");
    const Result r = run(kBin + "mcap_interop_fixture " + file_ + " --zstd --count 30");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  TempDir dir_;
  std::string file_;
};

TEST_F(McapCli, InfoDescribesTopicsCountsRatesAndCleanClose) {
  const Result r = run(kBin + "skyarm info " + file_);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("closed cleanly: yes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("read:           to the end"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("statistics agree with the data"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skyarm/fixture/PlantState"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skyarm/msg/PlantState"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("duration:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(zstd)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("attachment:     fixture.txt"), std::string::npos) << r.output;
}

TEST_F(McapCli, TruncatedFileInfoSaysWhereItStoppedAndExportIsPartial) {
  std::string b = skyarm::mcap::test::read_file(file_);
  const std::string cut = dir_.file("cut.mcap");
  skyarm::mcap::test::write_file(cut, b.substr(0, b.size() * 2 / 3));
  Result r = run(kBin + "skyarm info " + cut);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("closed cleanly: no"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stopped at byte"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("truncated"), std::string::npos) << r.output;

  r = run(kBin + "skyarm export " + cut + " --out " + dir_.file("csv"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("partial read of " + cut), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_.file("csv/skyarm_fixture_PlantState.csv")));
  r = run(kBin + "skyarm export " + cut + " --out " + dir_.file("csv2") + " --allow-partial");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("partial read"), std::string::npos) << r.output;  // still said
}

TEST_F(McapCli, ExportWritesOneCsvPerTopicAndHonoursTopicFilters) {
  Result r = run(kBin + "skyarm export " + file_ + " --out " + dir_.file("all"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_.file("all/skyarm_fixture_PlantState.csv")));
  EXPECT_TRUE(fs::exists(dir_.file("all/skyarm_fixture_MonitorAlarm.csv")));
  EXPECT_FALSE(fs::exists(dir_.file("all/chatter.csv")));  // foreign type: skipped, and said
  EXPECT_NE(r.output.find("skipped chatter (std_msgs/msg/String)"), std::string::npos) << r.output;
  const std::string csv = skyarm::mcap::test::read_file(dir_.file("all/skyarm_fixture_PlantState.csv"));
  EXPECT_EQ(csv.rfind("mcap.log_time_ns,mcap.publish_time_ns,mcap.sequence,header.seq,header.epoch,", 0), 0u)
      << csv.substr(0, 200);
  EXPECT_NE(csv.find(",eta_0,eta_1,"), std::string::npos);

  r = run(kBin + "skyarm export " + file_ + " --out " + dir_.file("one") + " --topics skyarm/fixture/PlantState");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir_.file("one"))) n += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(n, 1u);

  r = run(kBin + "skyarm export " + file_ + " --out " + dir_.file("x") + " --topics no/such/topic");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'no/such/topic' is not in " + file_), std::string::npos) << r.output;

  r = run(kBin + "skyarm export " + file_ + " --out /proc/skyarm-no-such-dir");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("/proc/skyarm-no-such-dir"), std::string::npos) << r.output;
}

TEST_F(McapCli, ForeignAndMissingFilesExit2NamingTheFile) {
  const std::string text = dir_.file("notes.txt");
  skyarm::mcap::test::write_file(text, "not an mcap file at all\n");
  for (const char* cmd : {"info", "export"}) {
    SCOPED_TRACE(cmd);
    std::string extra = std::string(cmd) == "export" ? " --out " + dir_.file("o") : "";
    Result r = run(kBin + "skyarm " + cmd + " " + text + extra);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(text + " is not an MCAP file"), std::string::npos) << r.output;
    r = run(kBin + "skyarm " + cmd + " " + dir_.file("missing.mcap") + extra);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("missing.mcap: No such file or directory"), std::string::npos) << r.output;
  }
}

}  // namespace
