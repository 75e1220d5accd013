/// @file
/// Bad input on the command line and in the environment: a clear error naming it and exit 2,
/// never a silent default. And the spellings accepted on purpose (ROS 2 habits): a leading '/'
/// on topic names, KEY:=VALUE in --set, ROS_DOMAIN_ID as a fallback for SKYARM_DOMAIN.
/// Label: integration (real processes; only the leading-slash case starts a DDS participant,
/// on its own test domain).

#include <sys/wait.h>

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

}  // namespace
}  // namespace skyarm::test
