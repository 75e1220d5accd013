// The recorder (components/logger --mcap) and the recording tools (skyarm play, replay, info),
// end to end over real processes, in lockstep (deterministic, lossless, faster than real time):
//
//   GIVEN a 3 s lockstep run of the paper scenario recorded with --mcap
//   THEN every topic is in the file with zero losses (per writer, its sequence numbers are
//        contiguous), the state payloads decode to exactly the logger's CSV, and the run's
//        configuration is in the file;
//    AND `skyarm replay --law pt-aftsmc` reproduces every recorded command bit for bit (and
//        another law does not);
//    AND `skyarm play --rate 2` into a second recorder delivers every message in the same
//        order per topic, in about half the recorded time.
//   GIVEN a recorder SIGKILLed mid-run THEN the reader and `skyarm info` still read the file,
//        up to at most the last second before the kill, with no hole in the states.
//   GIVEN an unwritable --mcap path THEN the logger exits non-zero naming it, before any DDS.

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/mcap/mcap.h"
#include "common/recording/raw_topic.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/lockstep_loop.h"
#include "tests/e2e/process_group.h"
#include "tests/e2e/subprocess.h"

namespace skyarm {
namespace {

std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }
const std::string kProfiles = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";

using testing::lockstep_args;

struct Recorded {
  std::string topic;
  mcap::Message message;
};

/// Every message of a file, with its topic; the summary after reading.
std::vector<Recorded> read_all(const std::string& path, mcap::FileSummary* summary) {
  mcap::Reader reader(path);
  std::vector<Recorded> out;
  while (auto m = reader.next()) {
    const auto& channels = reader.summary().channels;
    auto it = channels.find(m->channel_id);
    out.push_back({it == channels.end() ? std::string() : it->second.topic, std::move(*m)});
  }
  *summary = reader.read_all();
  return out;
}

/// The header of any SkyArm sample (every type starts with the SampleHeader); seq kNoInput and
/// source "?" if it does not decode.
msg::SampleHeader header_of(const std::string& bytes) {
  msg::SampleHeader h;
  if (!recording::decode(bytes, &h)) {
    h.seq(msg::kNoInput);
    h.source_id("?");
  }
  return h;
}
std::string source_of(const std::string& bytes) { return header_of(bytes).source_id().to_string(); }

/// One lockstep recording shared by the tests of the suite (3 s of the paper scenario).
class RecorderLockstep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new testing::TempDir();
    domain_ = testing::acquire_test_domain();
    const std::string dir = tmp_->path();
    testing::ProcessGroup group;
    group.start("logger",
                lockstep_args("logger", domain_, {"--out", dir + "/out", "--no-plots", "--exact-csv", dir + "/exact.csv",
                                         "--mcap", dir + "/run.mcap"}),
                dir + "/logger.log");
    testing::start_lockstep_loop(group, domain_, dir, 3.0);
    const bool done = group.wait_all(std::chrono::seconds(300));
    report_ = group.report();
    ok_ = done;
    for (const auto& p : group.processes()) ok_ = ok_ && p.status == 0;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(ok_) << "the recorded lockstep run failed\n" << report_; }
  static std::string file() { return tmp_->path() + "/run.mcap"; }

  static testing::TempDir* tmp_;
  static int domain_;
  static bool ok_;
  static std::string report_;
};
testing::TempDir* RecorderLockstep::tmp_ = nullptr;
int RecorderLockstep::domain_ = 0;
bool RecorderLockstep::ok_ = false;
std::string RecorderLockstep::report_;

TEST_F(RecorderLockstep, EveryTopicIsRecordedWithZeroLossesAndTheRunConfiguration) {
  mcap::FileSummary summary;
  const std::vector<Recorded> messages = read_all(file(), &summary);
  EXPECT_TRUE(summary.closed_cleanly);
  EXPECT_TRUE(summary.stopped.empty()) << summary.stopped;
  // A channel per SkyArm topic.
  std::map<std::string, std::uint64_t> count;
  for (const auto& [id, ch] : summary.channels) {
    count[ch.topic] = 0;
    EXPECT_EQ(ch.message_encoding, "cdr");
  }
  for (const auto& t : runtime::kAllTopics) EXPECT_EQ(count.count(t.name), 1u) << t.name << " has no channel";
  // Per topic and writer: the RTPS sequence numbers 1..n, none missing, none repeated.
  std::map<std::pair<std::string, std::string>, std::uint32_t> next;
  for (const auto& r : messages) {
    ++count[r.topic];
    std::uint32_t& expect = next[{r.topic, source_of(r.message.data)}];
    ASSERT_EQ(r.message.sequence, expect + 1) << r.topic << " from " << source_of(r.message.data);
    expect = r.message.sequence;
    EXPECT_GE(r.message.log_time, r.message.publish_time) << r.topic;
  }
  // One sample per step (states 0..3000). A lockstep loop that repaired a lost sample
  // (lockstep.republish_after) holds a repeat too: the same header seq again, counted once.
  std::map<std::string, std::set<std::uint64_t>> distinct;
  for (const auto& r : messages) distinct[r.topic].insert(header_of(r.message.data).seq());
  for (const char* t : {runtime::topic::kPlantState, runtime::topic::kPlantTruth, runtime::topic::kEstimate,
                        runtime::topic::kCommand, runtime::topic::kControllerStatus}) {
    EXPECT_EQ(distinct[t].size(), 3001u) << t;
    EXPECT_EQ(*distinct[t].rbegin(), 3000u) << t;
  }
  EXPECT_EQ(count[runtime::topic::kControllerStatus], 3001u);  // a status is never repeated
  EXPECT_EQ(count[runtime::topic::kSimControl], 1u);  // the plant's SIM_SHUTDOWN
  EXPECT_EQ(count[runtime::topic::kReference], 1u);   // the reference's one trajectory segment
  EXPECT_GE(count[runtime::topic::kPlantStatus], 1u);
  EXPECT_GE(count[runtime::topic::kObserverStatus], 1u);
  // The bytes are the samples: the states decode to exactly what the logger's exact CSV holds.
  std::ifstream csv(tmp_->path() + "/exact.csv");
  std::string line;
  std::getline(csv, line);
  std::size_t k = 0;
  std::uint64_t previous = msg::kNoInput;
  for (const auto& r : messages) {
    if (r.topic != runtime::topic::kPlantState) continue;
    msg::PlantState s;
    ASSERT_TRUE(recording::decode(r.message.data, &s));
    if (s.header().seq() == previous) continue;  // a repeat (the CSV has a row per step)
    previous = s.header().seq();
    ASSERT_TRUE(std::getline(csv, line)) << "CSV shorter than the recording at state " << k;
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');
    EXPECT_EQ(std::strtod(cell.c_str(), nullptr), s.header().sim_time()) << "state " << k;
    std::getline(ss, cell, ',');
    EXPECT_EQ(std::strtod(cell.c_str(), nullptr), s.eta()[0]) << "state " << k;
    ++k;
  }
  EXPECT_EQ(k, 3001u);
  // The logger's own accounting says the same.
  std::ifstream js(tmp_->path() + "/out/summary.json");
  const nlohmann::json rec = nlohmann::json::parse(js).at("distributed").at("recording");
  EXPECT_EQ(rec.at("lost").get<long>(), 0) << rec.dump(2);
  EXPECT_EQ(rec.at("messages_written").get<std::uint64_t>(), messages.size());
  for (const auto& [topic, t] : rec.at("topics").items()) {
    EXPECT_EQ(t.at("lost").get<long>(), 0) << topic;
    EXPECT_EQ(t.at("dds_lost").get<long>(), 0) << topic;
    EXPECT_EQ(t.at("received").get<std::uint64_t>(), count[topic]) << topic;
  }
  // How the run was made.
  std::map<std::string, std::string> run;
  for (const auto& [name, m] : summary.metadata) {
    if (name == "skyarm.run") run = m;
  }
  EXPECT_EQ(run["mode"], "lockstep");
  EXPECT_NE(run["command_line"].find("--mcap"), std::string::npos);
  EXPECT_EQ(run["netem"], "none");
  for (const char* a : {"scenario.yaml", "qos_profiles.xml", "logger.yaml"}) {
    EXPECT_NE(std::find(summary.attachment_names.begin(), summary.attachment_names.end(), a),
              summary.attachment_names.end())
        << a;
  }
}

TEST_F(RecorderLockstep, ControllerReplayWithTheSameLawReproducesEveryCommandBitForBit) {
  test::Subprocess same({bin("skyarm"), "replay", file(), "--law", "pt-aftsmc", "--require-identical"});
  auto st = same.wait(120);
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(WEXITSTATUS(*st), 0) << same.out() << same.err();
  EXPECT_NE(same.out().find("bit-identical: 3001 of 3001 (all)"), std::string::npos) << same.out();
  EXPECT_NE(same.out().find("max 0 "), std::string::npos) << same.out();
  // The controller's own status (how standby controllers are compared) gives the same.
  test::Subprocess status(
      {bin("skyarm"), "replay", file(), "--law", "pt-aftsmc", "--controller", "controller/pt-aftsmc", "--require-identical"});
  st = status.wait(120);
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(WEXITSTATUS(*st), 0) << status.out() << status.err();
  // Another law differs, and is reported as such.
  test::Subprocess other({bin("skyarm"), "replay", file(), "--law", "ftsmc", "--require-identical"});
  st = other.wait(120);
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(WEXITSTATUS(*st), 1) << other.out() << other.err();
  EXPECT_NE(other.out().find("bit-identical: 0 of 3001"), std::string::npos) << other.out();
}

/// Plays the lockstep recording at rate 2 with the REALTIME profiles (best-effort periodic
/// writers that never block, as the live system publishes) into a realtime recorder. A
/// best-effort sample may be lost on this loaded machine, so order is checked as "what arrived
/// is the recording's sequence with at most a few samples missing, never reordered".
TEST_F(RecorderLockstep, PlayAtRate2TakesHalfTheTimeAndKeepsTheOrderOfEveryTopic) {
  const int domain = testing::acquire_test_domain();
  const std::string dir = tmp_->path() + "/play";
  std::filesystem::create_directories(dir);
  testing::ProcessGroup group;
  std::vector<std::string> logger = lockstep_args("logger", domain, {"--out", dir + "/out", "--no-plots", "--mcap", dir + "/run.mcap"});
  logger[2] = "realtime";  // --mode
  group.start("logger", logger, dir + "/logger.log");
  group.start("play",
              {bin("skyarm"), "play", file(), "--rate", "2", "--mode", "realtime", "--domain", std::to_string(domain),
               "--profiles", kProfiles},
              dir + "/play.log");
  ASSERT_TRUE(group.wait_all(std::chrono::seconds(120))) << group.report();
  for (const auto& p : group.processes()) EXPECT_EQ(p.status, 0) << p.name << "\n" << group.report();

  mcap::FileSummary a_summary, b_summary;
  const auto a = read_all(file(), &a_summary);
  const auto b = read_all(dir + "/run.mcap", &b_summary);
  std::map<std::string, std::vector<const mcap::Message*>> a_by, b_by;
  for (const auto& r : a) a_by[r.topic].push_back(&r.message);
  for (const auto& r : b) b_by[r.topic].push_back(&r.message);
  for (const auto& [topic, msgs] : a_by) {
    const auto& got = b_by[topic];
    // Every received message is the next one of the recording or a later one: the same bytes,
    // in the recorded order.
    std::size_t i = 0;
    for (std::size_t j = 0; j < got.size(); ++j) {
      while (i < msgs.size() && msgs[i]->data != got[j]->data) ++i;
      ASSERT_LT(i, msgs.size()) << topic << ": played message " << j << " is not in the recording after message "
                                << (j ? "the previous one" : "0") << " (reordered or altered)";
      ++i;
    }
    EXPECT_GE(got.size() * 100, msgs.size() * 95) << topic << ": " << got.size() << " of " << msgs.size() << " arrived";
  }
  // Time: the span of the states, recorded vs. replayed at rate 2.
  const auto& sa = a_by[runtime::topic::kPlantState];
  const auto& sb = b_by[runtime::topic::kPlantState];
  ASSERT_GT(sb.size(), 2u);
  const double span_a = (sa.back()->log_time - sa.front()->log_time) * 1e-9;
  const double span_b = (sb.back()->log_time - sb.front()->log_time) * 1e-9;
  std::cout << "recorded span " << span_a << " s, played at rate 2 in " << span_b << " s (ratio " << span_b / span_a
            << ")\n";
  EXPECT_GT(span_b, 0.4 * span_a);   // not faster than asked (within tolerance)
  EXPECT_LT(span_b, 0.75 * span_a);  // and clearly faster than rate 1
}

/// Reads the file size; 0 if missing.
std::uintmax_t file_size(const std::string& path) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

TEST(RecorderCrash, SigkillLeavesEveryClosedChunkReadableUpToTheLastSecond) {
  testing::TempDir tmp;
  const int domain = testing::acquire_test_domain();
  const std::string dir = tmp.path();
  const std::string path = dir + "/run.mcap";
  testing::ProcessGroup group;
  group.start("logger", lockstep_args("logger", domain, {"--out", dir + "/out", "--no-plots", "--mcap", path}), dir + "/logger.log");
  testing::start_lockstep_loop(group, domain, dir, 60.0);
  // Let it record a few chunks (the file grows at every flush), then kill it.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (file_size(path) < 2'000'000 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GE(file_size(path), 2'000'000u) << "the recording did not grow\n" << group.report();
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  const pid_t logger = group.processes().front().pid;
  const auto kill_wall = std::chrono::system_clock::now();
  ASSERT_EQ(::kill(logger, SIGKILL), 0);
  group.kill_all();
  const std::uint64_t kill_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(kill_wall.time_since_epoch()).count();

  mcap::FileSummary summary;
  const auto messages = read_all(path, &summary);
  EXPECT_FALSE(summary.closed_cleanly);
  ASSERT_FALSE(messages.empty());
  std::uint64_t last_log = 0, states = 0, next_seq = 0, republished = 0;
  for (const auto& r : messages) {
    last_log = std::max(last_log, r.message.log_time);
    if (r.topic != runtime::topic::kPlantState) continue;
    msg::PlantState s;
    ASSERT_TRUE(recording::decode(r.message.data, &s));
    // The lockstep plant writes a state again when its command is late (lockstep.republish_after,
    // seen under load in a full suite run): recorded as it was sent, and not a hole.
    if (states > 0 && s.header().seq() + 1 == next_seq) {
      ++republished;
      continue;
    }
    EXPECT_EQ(s.header().seq(), next_seq) << "hole in the recorded states";
    next_seq = s.header().seq() + 1;
    ++states;
  }
  const double lost_s = (static_cast<double>(kill_ns) - static_cast<double>(last_log)) * 1e-9;
  std::cout << "killed after " << states << " states (" << republished << " republished); the file ends " << lost_s << " s before the kill ("
            << summary.statistics.chunk_count << " chunks, " << (summary.stopped.empty() ? "clean end" : summary.stopped)
            << ")\n";
  EXPECT_GT(states, 1000u);
  EXPECT_LE(lost_s, 1.0) << "more than the last second was lost";
  // `skyarm info` reads it too and says it was not closed.
  test::Subprocess info({bin("skyarm"), "info", path});
  auto st = info.wait(60);
  ASSERT_TRUE(st.has_value());
  EXPECT_NE(info.out().find("closed cleanly: no"), std::string::npos) << info.out() << info.err();
  EXPECT_NE(info.out().find(std::to_string(states)), std::string::npos) << info.out();
}

TEST(RecorderErrors, UnwritableMcapPathExitsNonZeroNamingIt) {
  testing::TempDir tmp;
  const int domain = testing::acquire_test_domain();
  const std::string blocker = tmp.path() + "/not_a_dir";
  std::ofstream(blocker) << "x";
  const std::string path = blocker + "/run.mcap";
  test::Subprocess logger(lockstep_args("logger", domain, {"--out", tmp.path() + "/out", "--no-plots", "--mcap", path}));
  auto st = logger.wait(60);
  ASSERT_TRUE(st.has_value()) << "the logger did not exit";
  EXPECT_NE(WEXITSTATUS(*st), 0);
  EXPECT_EQ(WEXITSTATUS(*st), 2) << logger.out() << logger.err();
  const std::string all = logger.out() + logger.err();
  EXPECT_NE(all.find(path), std::string::npos) << all;
  EXPECT_NE(all.find("cannot record"), std::string::npos) << all;
}

}  // namespace
}  // namespace skyarm
