/// @file
/// `skyarm launch` with trivial children (sh -c ...): the launcher's contract (launcher.h)
/// without DDS. Label: integration (real processes and signals, no network).

#include <signal.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/e2e/subprocess.h"

namespace skyarm::test {
namespace {

/// A sleep whose command line is unique to this test, so orphan checks cannot see others'.
std::string marker(const std::string& test) {
  // sleep accepts a decimal: the digits make the command line unique per test and run. Fixed
  // widths (pid: 7 digits, test: 5), so that no marker is a prefix of another test's or run's
  // (pid 12 + test 34567 and pid 1234 + test 567 would both read 1000.1234567...).
  char digits[32];
  std::snprintf(digits, sizeof digits, "%07ld%05zu", static_cast<long>(::getpid()),
                std::hash<std::string>{}(test) % 100000);
  return std::string("1000.") + digits;
}

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

TEST(Launcher, PrefixesEveryLineOfEachChildOnItsOwnStream) {
  TempDir dir;
  const std::string file = dir.file("prefix.yaml", R"(
processes:
  - name: alpha
    executable: sh
    args: [-c, "echo one; echo two; echo oops >&2; printf 'no newline'"]
  - name: beta
    executable: sh
    args: [-c, "echo ${greeting}-${domain}"]
vars:
  greeting: hello
)");
  Subprocess launch({skyarm_binary(), "launch", file, "--domain", "7"});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 0) << launch.all();
  EXPECT_NE(launch.out().find("[alpha] one\n"), std::string::npos) << launch.all();
  EXPECT_NE(launch.out().find("[alpha] two\n"), std::string::npos) << launch.all();
  EXPECT_NE(launch.out().find("[alpha] no newline\n"), std::string::npos) << launch.all();
  EXPECT_NE(launch.out().find("[beta]  hello-7\n"), std::string::npos) << launch.all();
  EXPECT_NE(launch.err().find("[alpha] oops\n"), std::string::npos) << launch.all();
  EXPECT_EQ(launch.out().find("oops"), std::string::npos) << "stderr leaked into stdout";
  // Every stdout line carries a prefix.
  std::size_t begin = 0;
  while (begin < launch.out().size()) {
    EXPECT_EQ(launch.out()[begin], '[') << launch.out().substr(begin, 40);
    begin = launch.out().find('\n', begin);
    if (begin == std::string::npos) break;
    ++begin;
  }
}

TEST(Launcher, NormalExitOfAnEndingProcessStopsTheOthersWithExitZero) {
  TempDir dir;
  const std::string m = marker("ending");
  const std::string file = dir.file("end.yaml", R"(
grace_period: 2
processes:
  - name: worker
    executable: sh
    args: [-c, "sleep )" + m + R"("]
  - name: finisher
    executable: sh
    args: [-c, "sleep 0.3; echo finished"]
    exit_ends_launch: true
)");
  Subprocess launch({skyarm_binary(), "launch", file});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 0) << launch.all();
  EXPECT_NE(launch.err().find("finisher finished"), std::string::npos) << launch.all();
  EXPECT_TRUE(wait_until_gone(m, 5).empty());
  kill_marked(m);
}

// others_exit_within: after the process that ends a run (the plant) exited 0, a process that
// does not exit on its own within the bound (a lost SIM_SHUTDOWN, a hang at exit) is stopped and
// the launch fails naming it; one that exits in time leaves the launch at exit 0.
TEST(Launcher, AProcessStillRunningAfterOthersExitWithinIsStoppedAndFailsTheLaunch) {
  TempDir dir;
  const std::string m = marker("linger");
  const std::string file = dir.file("linger.yaml", R"(
grace_period: 2
processes:
  - name: lingering
    executable: sh
    args: [-c, "sleep )" + m + R"("]
  - name: ender
    executable: sh
    args: [-c, "sleep 0.3"]
    others_exit_within: 0.5
)");
  Subprocess launch({skyarm_binary(), "launch", file});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 1) << launch.all();
  EXPECT_NE(launch.err().find("failed: lingering still running; ender finished 0.5 s ago (others_exit_within)"),
            std::string::npos)
      << launch.all();
  EXPECT_TRUE(wait_until_gone(m, 5).empty());
  kill_marked(m);

  const std::string in_time = dir.file("in_time.yaml", R"(
processes:
  - name: follower
    executable: sh
    args: [-c, "sleep 0.6"]
  - name: ender
    executable: sh
    args: [-c, "sleep 0.3"]
    others_exit_within: 5
)");
  Subprocess ok({skyarm_binary(), "launch", in_time});
  const auto ok_status = ok.wait(20);
  ASSERT_TRUE(ok_status) << ok.all();
  EXPECT_EQ(exit_code(*ok_status), 0) << ok.all();
}

TEST(Launcher, ChildExitingNonZeroFailsTheLaunchAndIsNamed) {
  TempDir dir;
  const std::string m = marker("nonzero");
  const std::string file = dir.file("fail.yaml", R"(
grace_period: 2
processes:
  - name: steady
    executable: sh
    args: [-c, "sleep )" + m + R"("]
  - name: broken
    executable: sh
    args: [-c, "sleep 0.3; exit 3"]
)");
  Subprocess launch({skyarm_binary(), "launch", file});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 1) << launch.all();
  EXPECT_NE(launch.err().find("failed: broken (pid"), std::string::npos) << launch.all();
  EXPECT_NE(launch.err().find("exited with status 3"), std::string::npos) << launch.all();
  EXPECT_TRUE(wait_until_gone(m, 5).empty());
  kill_marked(m);
}

TEST(Launcher, ChildKilledBySignalFailsTheLaunchAndTheSignalIsNamed) {
  TempDir dir;
  const std::string m = marker("signal");
  const std::string file = dir.file("kill.yaml", R"(
grace_period: 2
processes:
  - name: steady
    executable: sh
    args: [-c, "sleep )" + m + R"("]
  - name: victim
    executable: sh
    args: [-c, "sleep 0.3; kill -9 $$$$"]
)");
  Subprocess launch({skyarm_binary(), "launch", file});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 1) << launch.all();
  EXPECT_NE(launch.err().find("victim (pid"), std::string::npos) << launch.all();
  EXPECT_NE(launch.err().find("killed by signal 9 (SIGKILL)"), std::string::npos) << launch.all();
  EXPECT_TRUE(wait_until_gone(m, 5).empty());
  kill_marked(m);
}

TEST(Launcher, CtrlCStopsEveryChildAndGrandchildWithExitZero) {
  TempDir dir;
  const std::string m = marker("ctrlc");
  // `sleep &` in each child: a grandchild in the child's process group, and one that escapes
  // into its own session (setsid): both must be gone after the launch.
  const std::string file = dir.file("ctrlc.yaml", R"(
grace_period: 2
processes:
  - name: a
    executable: sh
    args: [-c, "sleep )" + m + R"( & echo ready-a; wait"]
  - name: b
    executable: sh
    args: [-c, "setsid sleep )" + m + R"( & sleep )" + m + R"( & echo ready-b; wait"]
)");
  Subprocess launch({skyarm_binary(), "launch", file});
  ASSERT_TRUE(launch.wait_for_output("[a] ready-a", 10)) << launch.all();
  ASSERT_TRUE(launch.wait_for_output("[b] ready-b", 10)) << launch.all();
  // Two shells (their command lines carry the marker too) and three sleeps, every fork exec'd.
  // "[b] ready-b" comes after the forks, not after the execs: a forked shell that has not exec'd
  // `setsid`/`sleep` yet carries the marker as well (five processes, but not these five), and it
  // drops out of a scan while it execs. So wait for the names, and check the scan that ended the
  // wait.
  const std::vector<std::string> settled{"sh", "sh", "sleep", "sleep", "sleep"};
  std::vector<std::string> names = names_with_marker(m);
  for (int i = 0; i < 250 && names != settled; ++i) {
    ::usleep(20 * 1000);
    names = names_with_marker(m);
  }
  std::string seen;
  for (const auto& n : names) seen += n + " ";
  EXPECT_EQ(names, settled) << "processes with the marker: " << seen << "\n" << launch.all();
  launch.signal(SIGINT);
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 0) << launch.all();
  EXPECT_NE(launch.err().find("received SIGINT"), std::string::npos) << launch.all();
  EXPECT_TRUE(wait_until_gone(m, 5).empty()) << "orphans left behind\n" << launch.all();
  kill_marked(m);
}

TEST(Launcher, SigtermIgnoringChildIsKilledAfterTheGracePeriod) {
  TempDir dir;
  const std::string m = marker("stubborn");
  const std::string file = dir.file("stubborn.yaml", R"(
grace_period: 0.5
processes:
  - name: stubborn
    executable: sh
    args: [-c, "trap '' TERM; echo ready; sleep )" + m + R"("]
)");
  Subprocess launch({skyarm_binary(), "launch", file});
  // The child's own line, not the launcher's "started ..." line that quotes the command.
  ASSERT_TRUE(launch.wait_for_output("[stubborn] ready", 10)) << launch.all();
  launch.signal(SIGTERM);
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 0) << launch.all();
  EXPECT_NE(launch.err().find("stubborn did not stop within the grace period"), std::string::npos)
      << launch.all();
  EXPECT_TRUE(wait_until_gone(m, 5).empty());
  kill_marked(m);
}

TEST(Launcher, AProcessWithItsOwnStopGraceGetsThatLongToFinish) {
  // A process that needs 1.5 s after SIGTERM to write its outputs (the logger) keeps them with
  // stop_grace: 5, while the launch's grace_period (0.5 s) still bounds a stubborn one
  // (names of one length: the launcher pads its prefixes to the longest).
  TempDir dir;
  const std::string m = marker("slowstop");
  const std::string done = dir.path() + "/outputs_written";
  const std::string file = dir.file("slow.yaml", R"(
grace_period: 0.5
processes:
  - name: writer
    executable: sh
    args: [-c, "trap 'sleep 1.5; touch )" + done + R"(; exit 0' TERM; echo ready; while true; do sleep 0.1; done"]
    stop_grace: 5
  - name: mulish
    executable: sh
    args: [-c, "trap '' TERM; echo ready; sleep )" + m + R"("]
)");
  Subprocess launch({skyarm_binary(), "launch", file});
  ASSERT_TRUE(launch.wait_for_output("[writer] ready", 10)) << launch.all();
  ASSERT_TRUE(launch.wait_for_output("[mulish] ready", 10)) << launch.all();
  launch.signal(SIGINT);
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 0) << launch.all();
  EXPECT_TRUE(std::ifstream(done).good()) << "the writer was killed before it finished\n" << launch.all();
  EXPECT_EQ(launch.err().find("writer did not stop within the grace period"), std::string::npos) << launch.all();
  EXPECT_NE(launch.err().find("mulish did not stop within the grace period"), std::string::npos) << launch.all();
  EXPECT_TRUE(wait_until_gone(m, 5).empty());
  kill_marked(m);
}

TEST(Launcher, ChildrenDieWithAKilledLauncher) {
  TempDir dir;
  const std::string m = marker("pdeathsig");
  const std::string file = dir.file("orphans.yaml", R"(
processes:
  - name: a
    executable: sleep
    args: [")" + m + R"("]
  - name: b
    executable: sh
    args: [-c, "echo ready; exec sleep )" + m + R"("]
)");
  Subprocess launch({skyarm_binary(), "launch", file});
  ASSERT_TRUE(launch.wait_for_output("[b] ready", 10)) << launch.all();
  // a is `sleep` itself; b has exec'ed sleep once its line is out (wait for the exec).
  for (int i = 0; i < 100 && processes_with_marker(m).size() < 2; ++i) ::usleep(20 * 1000);
  EXPECT_EQ(processes_with_marker(m).size(), 2u);
  launch.signal(SIGKILL);
  ASSERT_TRUE(launch.wait(10));
  EXPECT_TRUE(wait_until_gone(m, 5).empty()) << "PR_SET_PDEATHSIG did not take the children down";
  kill_marked(m);
}

TEST(Launcher, DurationStopsTheLaunchWithExitZero) {
  TempDir dir;
  const std::string m = marker("duration");
  const std::string file = dir.file("duration.yaml", R"(
processes:
  - name: a
    executable: sleep
    args: [")" + m + R"("]
)");
  Subprocess launch({skyarm_binary(), "launch", file, "--duration", "0.5"});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 0) << launch.all();
  EXPECT_NE(launch.err().find("duration of 0.5 s elapsed"), std::string::npos) << launch.all();
  EXPECT_TRUE(wait_until_gone(m, 5).empty());
  kill_marked(m);
}

TEST(Launcher, OutAndSetAndEnvReachTheChild) {
  TempDir dir;
  const std::string file = dir.file("vars.yaml", R"(
processes:
  - name: show
    executable: sh
    args: [-c, "echo out=${out} who=${who} env=$$GREETING"]
    env: {GREETING: "hi-${who}"}
)");
  const std::string out = dir.path() + "/made/here";
  Subprocess launch({skyarm_binary(), "launch", file, "--out", out, "--set", "who=tools"});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 0) << launch.all();
  EXPECT_NE(launch.out().find("[show] out=" + out + " who=tools env=hi-tools"), std::string::npos)
      << launch.all();
  EXPECT_EQ(::access(out.c_str(), F_OK), 0) << "--out directory not created";
}

TEST(Launcher, QuietTellsTheChildrenToPrintOnlyTheirVerdicts) {
  TempDir dir;
  const std::string file = dir.file("quiet.yaml", R"(
processes:
  - name: show
    executable: sh
    args: [-c, "echo quiet=$$SKYARM_QUIET"]
)");
  Subprocess quiet({skyarm_binary(), "launch", "-q", file});
  ASSERT_TRUE(quiet.wait(20)) << quiet.all();
  EXPECT_NE(quiet.out().find("[show] quiet=1"), std::string::npos) << quiet.all();
  Subprocess normal({skyarm_binary(), "launch", file});
  ASSERT_TRUE(normal.wait(20)) << normal.all();
  EXPECT_NE(normal.out().find("[show] quiet=\n"), std::string::npos) << normal.all();
}

struct BadFile {
  const char* name;
  const char* yaml;
  const char* expected;  // part of the error message: the key and the problem
};

class LauncherBadFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(LauncherBadFile, ExitsTwoNamingTheKey) {
  TempDir dir;
  const std::string file = dir.file("bad.yaml", GetParam().yaml);
  Subprocess launch({skyarm_binary(), "launch", file});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status) << launch.all();
  EXPECT_EQ(exit_code(*status), 2) << launch.all();
  EXPECT_NE(launch.err().find(GetParam().expected), std::string::npos) << launch.all();
  EXPECT_EQ(launch.out(), "") << "nothing may start from a bad file";
}

INSTANTIATE_TEST_SUITE_P(
    Keys, LauncherBadFile,
    ::testing::Values(
        BadFile{"unknown_top_key", "procesess: []\n", "procesess: unknown key"},
        BadFile{"no_processes", "name: x\n", "processes: missing"},
        BadFile{"empty_processes", "processes: []\n", "processes: expected a non-empty list"},
        BadFile{"unknown_process_key",
                "processes:\n  - name: a\n    executable: sh\n    argz: []\n",
                "processes[0].argz: unknown key"},
        BadFile{"missing_executable", "processes:\n  - name: a\n", "processes[0].executable: missing"},
        BadFile{"executable_not_found",
                "processes:\n  - name: a\n    executable: no-such-program-xyz\n",
                "processes[0].executable: 'no-such-program-xyz' is not an executable file"},
        BadFile{"duplicate_name",
                "processes:\n  - {name: a, executable: sh}\n  - {name: a, executable: sh}\n",
                "processes[1].name: duplicate process name 'a'"},
        BadFile{"bad_name", "processes:\n  - {name: 'a b', executable: sh}\n", "processes[0].name"},
        BadFile{"undefined_variable",
                "processes:\n  - {name: a, executable: sh, args: ['${nope}']}\n",
                "processes[0].args[0]: undefined variable ${nope}"},
        BadFile{"out_not_given",
                "processes:\n  - {name: a, executable: sh, args: ['${out}']}\n", "pass --out DIR"},
        BadFile{"bad_bool",
                "processes:\n  - {name: a, executable: sh, exit_ends_launch: maybe}\n",
                "processes[0].exit_ends_launch: expected true or false"},
        BadFile{"negative_delay",
                "processes:\n  - {name: a, executable: sh, start_delay: -1}\n",
                "processes[0].start_delay: = -1: must be >= 0 s"},
        BadFile{"negative_stop_grace",
                "processes:\n  - {name: a, executable: sh, stop_grace: -1}\n",
                "processes[0].stop_grace: = -1: must be >= 0 s"},
        BadFile{"negative_others_exit_within",
                "processes:\n  - {name: a, executable: sh, others_exit_within: -2}\n",
                "processes[0].others_exit_within: = -2: must be >= 0 s"},
        BadFile{"args_not_a_list", "processes:\n  - {name: a, executable: sh, args: x}\n",
                "processes[0].args: expected a list"},
        BadFile{"key_twice", "processes:\n  - {name: a, executable: sh, stop_grace: 1, stop_grace: 2}\n",
                "processes[0].stop_grace: duplicate key"},
        BadFile{"env_not_a_map", "processes:\n  - {name: a, executable: sh, env: [X]}\n",
                "processes[0].env: expected a map NAME: value"},
        BadFile{"syntax", "processes: [\n", "<file>: not valid YAML at line"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Launcher, MissingFileExitsTwo) {
  Subprocess launch({skyarm_binary(), "launch", "/nonexistent/launch.yaml"});
  const auto status = launch.wait(20);
  ASSERT_TRUE(status);
  EXPECT_EQ(exit_code(*status), 2) << launch.all();
  EXPECT_NE(launch.err().find("launch file does not exist"), std::string::npos) << launch.all();
}

}  // namespace
}  // namespace skyarm::test
