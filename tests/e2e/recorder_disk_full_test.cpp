// The recorder PROCESS when its disk fills up mid-run, end to end. The promise: a full disk or
// an unwritable path gives a clear error and a non-zero exit, and nothing already written is lost.
//
//   GIVEN a small tmpfs (2-3 MiB) mounted in a private mount namespace, and a 3 s lockstep run
//         of the paper scenario (plant, reference, observer, controller) recorded by the logger
//         with --mcap into that tmpfs (the tmpfs fills after ~1 s of simulated time, i.e. after
//         several closed chunks, however fast the machine runs: the bytes per step are fixed)
//   THEN  the logger exits 1 (a write failure, tools' convention in common/mcap/mcap.h), not 0
//         and not by a signal;
//    AND  its log names the file and the cause ("No space left on device");
//    AND  the file left on the tmpfs fills it, is read by `skyarm info` as "closed cleanly: no"
//         with as many messages as our own reader finds (every closed chunk read, its CRC
//         checked, reading stopped only at the chunk whose write failed, the last record), with
//         per writer the RTPS sequence numbers 1..n contiguous (lockstep is lossless: nothing
//         missing in the middle) and the plant states 0..k-1 without a hole;
//    AND  the number of messages the logger says "stay readable", and summary.json's
//         recording.messages_written, are EXACTLY the number `skyarm info` reads in the file
//         (see "What is exactly comparable" below);
//    AND  the other components are not harmed: the plant runs its 3000 steps, every one of
//         them exits 0.
//   Two cases: the logger's default configuration (flush_period 0.5 s, 1 MiB chunks) on a
//   3 MiB tmpfs, and flush_period 0.1 s on a 2 MiB tmpfs (many small chunks).
//
// What is exactly comparable. The messages of the chunk open when the disk fills are
// unavoidably lost; what the issue asks is that the logger says what survives. So the test
// holds the log's "(N messages in the file stay readable; ...)" and summary.json's
// messages_written to the number of messages in the file (our reader's count, which `skyarm
// info` must agree with; a cut file has no summary section): more is SILENT LOSS, fewer is
// INEXACT. The logger reports mcap::Writer::messages_in_file(), which counts a chunk once its
// chunk record is whole in the file, before its message indexes: a cut in those indexes
// (seen in 1 of ~14 runs) leaves the chunk readable. tests/unit/mcap/mcap_test.cpp sweeps the
// cut over every place in a chunk period.
//
// Isolation: `unshare --mount --propagation private` runs a holder (sh -> sleep) that mounts
// the tmpfs on an empty directory of this test's temp dir; the logger and `skyarm info` enter
// that namespace with `nsenter --mount=/proc/<holder>/ns/mnt` (exec, so the ProcessGroup pid is
// the logger's), and this process reads the file through /proc/<holder>/root. The mount exists
// only in that namespace and dies with it: the test kills the holder and the logger, then
// checks that no process is left in the namespace and that its own mount table never had the
// tmpfs. The temp dir (on the host /tmp, never a mount point there) is removed by TempDir, also
// on failure. Skips (with the reason) when not root or when unshare/mount is refused, as
// multihost_test.cpp does for network namespaces.
//
// The loop's processes start through tests/e2e/lockstep_loop.h, as in the other recorder tests.

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/mcap/mcap.h"
#include "common/runtime/topics.h"
#include "common/recording/raw_topic.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/lockstep_loop.h"
#include "tests/e2e/process_group.h"
#include "tests/e2e/subprocess.h"

namespace skyarm {
namespace {

// ---- launch helpers: this test's command lines (UDPv4 only, shorter timeouts) ----
// Differences: every process on the UDP-only participant profile (in one of ~12 early runs on
// the default shared-memory + UDP profile, at load 8, the controller never received state 1:
// the lockstep data-sharing stall, docs/decisions.md), and 20 s
// timeouts (startup, the plant's lockstep command_timeout; 60 s for the whole run) so a stalled
// loop fails inside the ctest TIMEOUT (120 s) with its processes, namespace and temp dir cleaned.
std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }
const std::string kScenario = std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml";
const std::string kProfiles = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";
const std::string kLoggerDefaults = std::string(SKYARM_SOURCE_DIR) + "/deploy/config/logger.yaml";

std::vector<std::string> args(const std::string& exe, int domain, const std::vector<std::string>& extra) {
  std::vector<std::string> a{exe,         "--mode",     "lockstep", "--domain",          std::to_string(domain),
                             "--profiles", kProfiles,   "--scenario", kScenario,         "--startup-timeout",
                             "20",         "--log-level", "info", "--participant-profile", "skyarm_participant_udp"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

/// Observer, reference, controller and plant (lockstep, `duration` s) in `group`.
void start_loop(testing::ProcessGroup& group, int domain, const std::string& dir, double duration) {
  testing::start_lockstep_loop(
      group,
      [domain](const char* name, const std::vector<std::string>& extra) { return args(bin(name), domain, extra); },
      dir, duration, 20.0);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Source id of any SkyArm sample (every type starts with the SampleHeader).
std::string source_of(const std::string& bytes) {
  msg::SampleHeader h;
  return recording::decode(bytes, &h) ? h.source_id().to_string() : std::string("?");
}

std::string mount_ns_of(pid_t pid) {
  std::error_code ec;
  const auto target = std::filesystem::read_symlink("/proc/" + std::to_string(pid) + "/ns/mnt", ec);
  return ec ? std::string() : target.string();
}

/// Live processes whose mount namespace is `ns` (e.g. "mnt:[4026532301]").
std::vector<pid_t> processes_in_mount_ns(const std::string& ns) {
  std::vector<pid_t> found;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name));
    if (mount_ns_of(pid) == ns) found.push_back(pid);
  }
  return found;
}

/// A tmpfs of `size` mounted on `mountpoint` in a private mount namespace held by a sleeping
/// process. `why_not` is set (and the namespace absent) if this machine refuses it.
class PrivateTmpfs {
 public:
  PrivateTmpfs(const std::string& mountpoint, const std::string& size, const std::string& tag) : tag_(tag) {
    if (::geteuid() != 0) {
      why_not_ = "not root: mounting a tmpfs in a private mount namespace needs root (CI runs as root)";
      return;
    }
    if (::access("/usr/bin/unshare", X_OK) != 0 || ::access("/usr/bin/nsenter", X_OK) != 0) {
      why_not_ = "/usr/bin/unshare or /usr/bin/nsenter (util-linux) is missing";
      return;
    }
    holder_ = std::make_unique<test::Subprocess>(std::vector<std::string>{
        "/usr/bin/unshare", "--mount", "--propagation", "private", "/bin/sh", "-c",
        "mount -t tmpfs -o size=\"$1\",mode=0755 \"$2\" \"$3\" && echo mounted && exec sleep 600", "sh", size, tag,
        mountpoint});
    if (!holder_->wait_for_output("mounted\n", 20)) {
      holder_->wait(2);
      why_not_ = "unshare --mount / mount -t tmpfs refused: " + holder_->out() + holder_->err();
      holder_.reset();
      return;
    }
    ns_ = mount_ns_of(holder_->pid());
    if (ns_.empty() || ns_ == mount_ns_of(::getpid())) {
      why_not_ = "the holder is not in a new mount namespace (" + ns_ + ")";
      holder_.reset();
    }
  }
  ~PrivateTmpfs() { release(); }

  const std::string& why_not() const { return why_not_; }
  const std::string& ns() const { return ns_; }
  /// argv prefix that runs a command inside the namespace (nsenter execs it: same pid).
  std::vector<std::string> enter() const {
    return {"/usr/bin/nsenter", "--mount=/proc/" + std::to_string(holder_->pid()) + "/ns/mnt", "--"};
  }
  /// `path` (inside the namespace) as this process can open it.
  std::string outside(const std::string& path) const { return "/proc/" + std::to_string(holder_->pid()) + "/root" + path; }
  std::string holder_pid() const { return std::to_string(holder_->pid()); }
  /// Kills the holder (SIGKILL of its group, reaped); the namespace dies with its last process.
  void release() { holder_.reset(); }

 private:
  std::string tag_;
  std::string why_not_;
  std::string ns_;
  std::unique_ptr<test::Subprocess> holder_;
};

struct Case {
  const char* name;
  const char* tmpfs_size;      // mount -o size=
  std::uint64_t tmpfs_bytes;   // the same in bytes
  double flush_period;         // 0: the logger's default configuration (no --config)
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class RecorderDiskFull : public ::testing::TestWithParam<Case> {};

TEST_P(RecorderDiskFull, LoggerExitsNonZeroNamingTheCauseAndEveryClosedChunkStaysReadable) {
  const Case c = GetParam();
  testing::TempDir tmp;
  const std::string dir = tmp.path();
  const std::string mnt = dir + "/tmpfs";
  std::filesystem::create_directories(mnt);
  const std::string tag = "skyarm-diskfull-" + std::to_string(::getpid());
  auto fs = std::make_unique<PrivateTmpfs>(mnt, c.tmpfs_size, tag);
  if (!fs->why_not().empty()) GTEST_SKIP() << fs->why_not();
  const std::string ns = fs->ns();
  const std::string path = mnt + "/run.mcap";  // as the logger and `skyarm info` see it
  ASSERT_NE(slurp("/proc/" + fs->holder_pid() + "/mountinfo").find(tag), std::string::npos)
      << "the holder does not see its tmpfs";
  ASSERT_EQ(slurp("/proc/self/mountinfo").find(tag), std::string::npos) << "the tmpfs leaked into the host namespace";

  std::vector<std::string> logger_extra{"--out", dir + "/out", "--no-plots", "--mcap", path};
  if (c.flush_period > 0) {
    // The shipped defaults with a shorter flush period.
    std::string yaml = slurp(kLoggerDefaults);
    const std::string key = "flush_period: 0.5";
    const auto at = yaml.find(key);
    ASSERT_NE(at, std::string::npos) << kLoggerDefaults << " has no '" << key << "'";
    std::ostringstream v;
    v << "flush_period: " << c.flush_period;
    yaml.replace(at, key.size(), v.str());
    std::ofstream(dir + "/logger.yaml") << yaml;
    logger_extra.insert(logger_extra.end(), {"--config", dir + "/logger.yaml"});
  }

  const int domain = testing::acquire_test_domain();
  const double duration = 3.0;  // 3000 steps; the tmpfs is full after ~1000-1500 of them
  auto group = std::make_unique<testing::ProcessGroup>();
  std::vector<std::string> logger = fs->enter();
  const auto la = args(bin("logger"), domain, logger_extra);
  logger.insert(logger.end(), la.begin(), la.end());
  group->start("logger", logger, dir + "/logger.log");
  start_loop(*group, domain, dir, duration);
  ASSERT_TRUE(group->wait_all(std::chrono::seconds(60))) << "the run did not end\n" << group->report();
  const std::string report = group->report();
  std::map<std::string, int> status;
  for (const auto& p : group->processes()) status[p.name] = p.status;

  // ---- the logger: exit code and log ----
  EXPECT_NE(status["logger"], 0) << report;
  EXPECT_LT(status["logger"], 128) << "the logger was killed by a signal (crash?)\n" << report;
  EXPECT_EQ(status["logger"], 1) << "a write failure exits 1 (common/mcap/mcap.h)\n" << report;
  const std::string log = slurp(dir + "/logger.log");
  std::string error_line;
  {
    std::istringstream in(log);
    for (std::string line; std::getline(in, line);) {
      if (line.find("[error]") != std::string::npos && line.find(path) != std::string::npos &&
          line.find("No space left on device") != std::string::npos) {
        error_line = line;
        break;
      }
    }
  }
  ASSERT_FALSE(error_line.empty()) << "no error line naming " << path << " and 'No space left on device'\n" << log;
  std::smatch m;
  const std::regex claim_re(R"(\((\d+) messages[^)]*stay readable)");
  ASSERT_TRUE(std::regex_search(error_line, m, claim_re)) << "the error line does not say how many messages stay "
                                                             "readable: "
                                                          << error_line;
  const std::uint64_t claimed = std::stoull(m[1]);

  // ---- the other components ----
  for (const char* name : {"plant", "observer", "reference", "controller"}) {
    EXPECT_EQ(status[name], 0) << name << " was harmed by the logger's exit\n" << report;
  }
  EXPECT_NE(slurp(dir + "/plant.log").find("summary: steps 3000 "), std::string::npos)
      << "the plant did not run its 3000 steps\n" << report;

  // ---- the file, read by this process through the namespace's root ----
  const std::string outside = fs->outside(path);
  std::uintmax_t file_size = 0;
  {
    std::error_code ec;
    file_size = std::filesystem::file_size(outside, ec);
    ASSERT_FALSE(ec) << outside << ": " << ec.message();
  }
  EXPECT_GE(file_size + 64 * 1024, c.tmpfs_bytes) << "the file does not fill the tmpfs: the disk did not fill?";
  mcap::Reader reader(outside);
  std::map<std::string, std::uint64_t> per_topic;
  std::map<std::pair<std::string, std::string>, std::uint32_t> next_seq;  // (topic, writer) -> last
  std::uint64_t count = 0, states = 0;
  while (auto msg = reader.next()) {
    ++count;
    const auto& channels = reader.summary().channels;
    const auto it = channels.find(msg->channel_id);
    ASSERT_NE(it, channels.end()) << "message " << count << " on an undefined channel";
    const std::string& topic = it->second.topic;
    ++per_topic[topic];
    std::uint32_t& last = next_seq[{topic, source_of(msg->data)}];
    ASSERT_EQ(msg->sequence, last + 1) << topic << " from " << source_of(msg->data) << ": a hole or a repeat";
    last = msg->sequence;
    if (topic == runtime::topic::kPlantState) {
      msg::PlantState s;
      ASSERT_TRUE(recording::decode(msg->data, &s));
      // A state written again by the lockstep plant (its command was late: lockstep.republish_after)
      // is recorded as sent; it is not a hole.
      if (states > 0 && s.header().seq() + 1 == states) continue;
      ASSERT_EQ(s.header().seq(), states) << "hole in the recorded states";
      ++states;
    }
  }
  const mcap::FileSummary summary = reader.read_all();
  EXPECT_FALSE(summary.closed_cleanly);
  EXPECT_EQ(summary.file_size, file_size);
  // Every complete record was read (chunk CRCs checked); reading stopped only at the chunk whose
  // write hit ENOSPC, which runs past the end of the file.
  // (The cut can fall in the chunk record, in its message index records after it, or in a
  // record prefix; a chunk whose record is complete is read whatever follows it.)
  EXPECT_EQ(summary.stopped.rfind("truncated at byte " + std::to_string(summary.bytes_read) + " inside a ", 0), 0u)
      << summary.stopped;
  EXPECT_LT(summary.bytes_read, file_size);
  EXPECT_GE(summary.statistics.chunk_count, 2u) << "the tmpfs filled before several chunks were closed";
  EXPECT_GT(states, 500u);
  EXPECT_LT(states, 3001u) << "the disk did not fill mid-run";
  EXPECT_EQ(count, summary.statistics.message_count);

  // ---- `skyarm info`, inside the namespace, on the file as the logger named it ----
  std::vector<std::string> info_argv = fs->enter();
  info_argv.insert(info_argv.end(), {bin("skyarm"), "info", path});
  test::Subprocess info(info_argv);
  const auto st = info.wait(60);
  ASSERT_TRUE(st.has_value()) << "skyarm info did not exit";
  EXPECT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 0) << info.all();
  EXPECT_NE(info.out().find("closed cleanly: no"), std::string::npos) << info.out();
  std::uint64_t info_messages = 0;
  const std::string info_out = info.out();
  ASSERT_TRUE(std::regex_search(info_out, m, std::regex(R"(\nmessages:\s+(\d+)\n)"))) << info_out;
  info_messages = std::stoull(m[1]);
  EXPECT_GT(info_messages, 0u);
  EXPECT_EQ(info_messages, count) << "skyarm info and the reader disagree\n" << info_out;
  ASSERT_TRUE(std::regex_search(info_out, m, std::regex(R"(\nchunks:\s+(\d+))"))) << info_out;
  EXPECT_EQ(std::stoull(m[1]), summary.statistics.chunk_count) << info_out;

  // ---- the logger's accounting against the file ----
  const nlohmann::json rec =
      nlohmann::json::parse(slurp(dir + "/out/summary.json")).at("distributed").at("recording");
  const std::uint64_t written = rec.at("messages_written").get<std::uint64_t>();
  EXPECT_NE(rec.value("error", std::string()).find("No space left on device"), std::string::npos)
      << "summary.json recording.error: " << rec.value("error", std::string("(none)"));
  for (const auto& [topic, n] : per_topic) {
    EXPECT_LE(n, rec.at("topics").at(topic).at("received").get<std::uint64_t>()) << topic;
  }
  std::cout << c.name << ": tmpfs " << c.tmpfs_size << ", file " << file_size << " bytes, " << summary.statistics.chunk_count
            << " closed chunks, " << states << " states, " << info_messages << " messages readable; the logger said "
            << claimed << " stay readable (summary.json messages_written " << written << "): "
            << static_cast<long long>(claimed) - static_cast<long long>(info_messages)
            << " more than the file holds\n  logger: " << error_line << "\n";
  // Never more than the file holds (that would be silent loss), and exactly what it holds.
  auto judge = [&](std::uint64_t said, const std::string& who) {
    if (said > info_messages) {
      ADD_FAILURE() << "SILENT LOSS: " << who << " says " << said << " messages were written, the file holds "
                    << info_messages << ": " << said - info_messages
                    << " of them (buffered in the chunk that could not be written) are lost without a word";
    } else if (said < info_messages) {
      ADD_FAILURE() << "INEXACT: " << who << " says " << said << " messages were written, the file holds "
                    << info_messages << " (" << info_messages - said << " more: a chunk record that reached the "
                    << "disk is readable even when its message index records did not)";
    }
  };
  judge(claimed, "the logger's error line (\"" + error_line.substr(error_line.find("recording to")) + "\")");
  judge(written, "summary.json recording.messages_written");

  // ---- nothing left behind: the namespace (and with it the tmpfs) is gone ----
  group.reset();  // every component already exited; reaps nothing more
  fs.reset();     // SIGKILLs and reaps the holder
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::vector<pid_t> left = processes_in_mount_ns(ns);
  while (!left.empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    left = processes_in_mount_ns(ns);
  }
  EXPECT_TRUE(left.empty()) << left.size() << " process(es) still in the private mount namespace " << ns;
  EXPECT_EQ(slurp("/proc/self/mountinfo").find(tag), std::string::npos) << "the tmpfs is visible outside its namespace";
}

INSTANTIATE_TEST_SUITE_P(Lockstep, RecorderDiskFull,
                         ::testing::Values(Case{"DefaultFlush", "3m", 3u << 20, 0.0},
                                           Case{"FlushEvery100ms", "2m", 2u << 20, 0.1}),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace skyarm
