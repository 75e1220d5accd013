/// @file
/// Bad input on the command line and in the environment: a clear error naming it and exit 2,
/// never a silent default. And the spellings accepted on purpose (ROS 2 habits): a leading '/'
/// on topic names, KEY:=VALUE in --set, ROS_DOMAIN_ID as a fallback for SKYARM_DOMAIN.
/// Label: integration (real processes; only the leading-slash case starts a DDS participant,
/// on its own test domain).

#include <sys/stat.h>
#include <sys/wait.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/common/test_domain.h"
#include "tests/e2e/subprocess.h"

namespace skyarm::test {
namespace {

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
std::string bin(const std::string& name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }
std::string demo_file() { return std::string(SKYARM_SOURCE_DIR) + "/deploy/launch/demo.yaml"; }
std::string source(const std::string& rel) { return std::string(SKYARM_SOURCE_DIR) + "/" + rel; }

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

struct Result {
  int code;
  std::string text;
};

Result run(const std::vector<std::string>& argv) {
  Subprocess p(argv);
  const auto st = p.wait(30);
  if (!st) return {-1, "did not finish: " + p.all()};
  return {exit_code(*st), p.out() + p.err()};
}

TEST(CliInput, AnInvalidDomainInTheEnvironmentIsAnErrorNamingTheVariable) {
  for (const char* value : {"999", "abc", "-1", "5x"}) {
    const Result r = run({"/usr/bin/env", std::string("SKYARM_DOMAIN=") + value, bin("plant"), "--check"});
    EXPECT_EQ(r.code, 2) << value << ": " << r.text;
    EXPECT_NE(r.text.find(std::string("SKYARM_DOMAIN='") + value + "'"), std::string::npos) << r.text;
  }
  const Result ros = run({"/usr/bin/env", "-u", "SKYARM_DOMAIN", "ROS_DOMAIN_ID=300", bin("observer"), "--check"});
  EXPECT_EQ(ros.code, 2) << ros.text;
  EXPECT_NE(ros.text.find("ROS_DOMAIN_ID='300'"), std::string::npos) << ros.text;
  const Result tool = run({"/usr/bin/env", "SKYARM_DOMAIN=999", bin("skyarm"), "topic", "list", "--wait", "0.1"});
  EXPECT_EQ(tool.code, 2) << tool.text;
  EXPECT_NE(tool.text.find("SKYARM_DOMAIN='999'"), std::string::npos) << tool.text;
}

TEST(CliInput, AGivenDomainFlagWinsOverTheEnvironment) {
  // One rule for components and tools (runtime::DdsOptions): --domain, else the environment.
  const Result component = run({"/usr/bin/env", "SKYARM_DOMAIN=999", bin("plant"), "--check", "--domain", "3"});
  EXPECT_EQ(component.code, 0) << component.text;
  const Result tool = run({"/usr/bin/env", "SKYARM_DOMAIN=999", bin("skyarm"), "topic", "list", "--wait", "0.1",
                           "--domain", std::to_string(testing::acquire_test_domain())});
  EXPECT_EQ(tool.code, 0) << tool.text;
  EXPECT_FALSE(contains(tool.text, "SKYARM_DOMAIN")) << tool.text;
}

TEST(CliInput, TheLauncherTakesItsDomainFromTheEnvironment) {
  const Result skyarm_domain = run({"/usr/bin/env", "SKYARM_DOMAIN=5", bin("skyarm"), "launch", demo_file(), "--print"});
  EXPECT_EQ(skyarm_domain.code, 0) << skyarm_domain.text;
  EXPECT_NE(skyarm_domain.text.find("--domain 5 "), std::string::npos) << skyarm_domain.text;
  EXPECT_EQ(skyarm_domain.text.find("--domain 0 "), std::string::npos) << skyarm_domain.text;
  const Result ros = run({"/usr/bin/env", "-u", "SKYARM_DOMAIN", "ROS_DOMAIN_ID=7", bin("skyarm"), "launch",
                          demo_file(), "--print"});
  EXPECT_NE(ros.text.find("--domain 7 "), std::string::npos) << ros.text;
  // The flag beats the environment.
  const Result flag = run({"/usr/bin/env", "SKYARM_DOMAIN=5", bin("skyarm"), "launch", demo_file(), "--print",
                           "--domain", "9"});
  EXPECT_NE(flag.text.find("--domain 9 "), std::string::npos) << flag.text;
}

TEST(CliInput, SetOfAnUndeclaredVariableIsAnErrorAndRos2SpellingIsAccepted) {
  const Result typo = run({bin("skyarm"), "launch", demo_file(), "--print", "--set", "lawz=ftsmc"});
  EXPECT_EQ(typo.code, 2) << typo.text;
  EXPECT_NE(typo.text.find("--set lawz"), std::string::npos) << typo.text;
  EXPECT_NE(typo.text.find("neither declares nor uses a variable 'lawz'"), std::string::npos) << typo.text;
  const Result ros = run({bin("skyarm"), "launch", demo_file(), "--print", "--set", "law:=ftsmc"});
  EXPECT_EQ(ros.code, 0) << ros.text;
  EXPECT_NE(ros.text.find("--law ftsmc"), std::string::npos) << ros.text;
}

TEST(CliInput, UnknownCommandsAndBadCountsAreNamed) {
  for (const char* word : {"foo", "record"}) {
    const Result r = run({bin("skyarm"), word});
    EXPECT_EQ(r.code, 2) << r.text;
    EXPECT_NE(r.text.find(std::string("unknown command '") + word + "'"), std::string::npos) << r.text;
    EXPECT_NE(r.text.find("launch"), std::string::npos) << "the known commands are listed: " << r.text;
  }
  const Result count = run({bin("skyarm"), "topic", "echo", "skyarm/plant/state", "--count", "-1"});
  EXPECT_EQ(count.code, 2) << count.text;
  EXPECT_NE(count.text.find("--count must be a whole number of samples >= 0, got '-1'"), std::string::npos)
      << count.text;
  EXPECT_LT(count.text.size(), 400u) << "a short message, not a 300-digit range: " << count.text;
}

TEST(CliInput, ALeadingSlashOnATopicNameIsAccepted) {
  const std::string domain = std::to_string(skyarm::testing::acquire_test_domain());
  const Result r = run({bin("skyarm"), "topic", "echo", "/skyarm/plant/state", "--count", "1", "--wait", "0.5",
                        "--domain", domain});
  EXPECT_EQ(r.code, 1) << r.text;  // nobody publishes on this domain: no writer, not "unknown topic"
  EXPECT_EQ(r.text.find("unknown topic"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("no writer of skyarm/plant/state"), std::string::npos) << r.text;
  const Result unknown = run({bin("skyarm"), "topic", "echo", "/skyarm/plant/stat", "--domain", domain});
  EXPECT_EQ(unknown.code, 2) << unknown.text;
  EXPECT_NE(unknown.text.find("unknown topic 'skyarm/plant/stat'"), std::string::npos) << unknown.text;
}

// A scenario or config path that is no usable file must stop the process with exit 2 and a
// message naming the path and what is wrong with it, never run the paper's defaults.
struct BadFileCase {
  const char* name;
  std::string path;
  const char* problem;  // expected in the message
};

std::vector<BadFileCase> bad_files(const TempDir& tmp) {
  const std::string dir = tmp.path() + "/a_directory.yaml";
  EXPECT_EQ(::mkdir(dir.c_str(), 0755), 0);
  const std::string paper = read_all(source("deploy/scenarios/paper.yaml"));
  // Cut inside "duration: 20": YAML alone would read the rest as "duration: 2" and every later
  // section as the defaults.
  const auto at = paper.find("duration: 20");
  EXPECT_NE(at, std::string::npos);
  return {
      {"directory", dir, "is a directory, not a file"},
      {"empty", tmp.file("empty.yaml", ""), "is empty (0 bytes)"},
      {"comments_only", tmp.file("comments.yaml", "# nothing here\n\n   # still nothing\n"),
       "is empty (only blank lines and comments)"},
      {"cut_mid_line", tmp.file("cut.yaml", paper.substr(0, at + std::string("duration: 2").size())),
       "looks cut off"},
      {"cut_in_a_list", tmp.file("cut_list.yaml", "duration: 20\ninitial_state:\n  eta: [0, 0,\n"),
       "at line 4"},  // every reader gives the line of a syntax error, in its own words
      {"missing", tmp.path() + "/no_such.yaml", "does not exist"},
  };
}

TEST(CliInput, ABadScenarioFileIsAnErrorNamingItNotThePaperDefaults) {
  TempDir tmp;
  for (const BadFileCase& c : bad_files(tmp)) {
    for (const std::vector<std::string>& argv :
         {std::vector<std::string>{bin("plant"), "--check", "--scenario", c.path},
          std::vector<std::string>{bin("observer"), "--check", "--scenario", c.path},
          std::vector<std::string>{bin("skyarm"), "sim", "--scenario", c.path, "--out", tmp.path() + "/sim"}}) {
      const Result r = run(argv);
      EXPECT_EQ(r.code, 2) << c.name << " " << argv[0] << ": " << r.text;
      EXPECT_TRUE(contains(r.text, c.path)) << c.name << ": the message names the file: " << r.text;
      EXPECT_TRUE(contains(r.text, c.problem)) << c.name << ": " << r.text;
      EXPECT_FALSE(contains(r.text, "configuration OK")) << c.name << ": " << r.text;
    }
  }
}

TEST(CliInput, ABadComponentConfigFileIsAnErrorNamingIt) {
  TempDir tmp;
  for (const BadFileCase& c : bad_files(tmp)) {
    const Result r = run({bin("plant"), "--check", "--config", c.path});
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.text;
    EXPECT_TRUE(contains(r.text, c.path)) << c.name << ": " << r.text;
    EXPECT_TRUE(contains(r.text, c.problem)) << c.name << ": " << r.text;
    EXPECT_FALSE(contains(r.text, "basic_filebuf")) << "a library's words, not ours: " << r.text;
  }
  // The real file still passes, so the rule is about the file, not the check.
  const Result good = run({bin("plant"), "--check", "--config", source("deploy/config/plant.yaml")});
  EXPECT_EQ(good.code, 0) << good.text;
}

TEST(CliInput, ALaunchFileCopiedElsewhereFailsAtPrintNamingTheMissingPath) {
  TempDir tmp;
  const std::string copy = tmp.file("demo.yaml", read_all(demo_file()));
  const Result r = run({bin("skyarm"), "launch", copy, "--print"});
  EXPECT_EQ(r.code, 2) << r.text;
  // ${launch_dir}/../scenarios/paper.yaml from the copy's directory: the first input file the
  // first process reads.
  EXPECT_TRUE(contains(r.text, tmp.path() + "/../scenarios/paper.yaml: does not exist")) << r.text;
  EXPECT_TRUE(contains(r.text, "--scenario")) << r.text;
  EXPECT_TRUE(contains(r.text, copy)) << "the launch file is named: " << r.text;

  // With the inputs pointed back at the repository the same copy prints its processes.
  const Result fixed = run({bin("skyarm"), "launch", copy, "--print", "--set",
                            "scenario=" + source("deploy/scenarios/paper.yaml"), "--set",
                            "profiles=" + source("deploy/qos/skyarm_profiles.xml"), "--set",
                            "config_dir=" + source("deploy/config")});
  EXPECT_EQ(fixed.code, 0) << fixed.text;
  EXPECT_TRUE(contains(fixed.text, "controller:")) << fixed.text;

  // A config_dir that exists but lacks one process's file: named too.
  const Result partial = run({bin("skyarm"), "launch", copy, "--print", "--set",
                              "scenario=" + source("deploy/scenarios/paper.yaml"), "--set",
                              "profiles=" + source("deploy/qos/skyarm_profiles.xml"), "--set",
                              "config_dir=" + tmp.path()});
  EXPECT_EQ(partial.code, 2) << partial.text;
  EXPECT_TRUE(contains(partial.text, "--config " + tmp.path() + "/logger.yaml: does not exist")) << partial.text;

  // The launch file itself: a directory or an empty file is named the same way.
  const Result dir = run({bin("skyarm"), "launch", tmp.path(), "--print"});
  EXPECT_EQ(dir.code, 2) << dir.text;
  EXPECT_TRUE(contains(dir.text, tmp.path() + ": <file>: launch file is a directory, not a file")) << dir.text;
  const Result empty = run({bin("skyarm"), "launch", tmp.file("empty_launch.yaml", ""), "--print"});
  EXPECT_EQ(empty.code, 2) << empty.text;
  EXPECT_TRUE(contains(empty.text, "launch file is empty")) << empty.text;
}

}  // namespace
}  // namespace skyarm::test
