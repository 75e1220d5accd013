/// @file
/// Launch-file loading (tools/skyarm/launch_file.h): substitutions, precedence, resolution.
/// Label: unit (no processes started).

#include "tools/skyarm/launch_file.h"

#include <sys/stat.h>

#include <gtest/gtest.h>

#include "common/config/config_error.h"
#include "tests/e2e/subprocess.h"

namespace skyarm::tools {
namespace {

using config::ConfigError;

TEST(SubstituteVariables, ExpandsKnownNamesAndDollarDollar) {
  const LaunchVariables vars{{"a", "1"}, {"bb", "two"}};
  EXPECT_EQ(substitute_variables("x${a}y${bb}z", vars, "f", "k"), "x1ytwoz");
  EXPECT_EQ(substitute_variables("$$HOME and $ alone", vars, "f", "k"), "$HOME and $ alone");
  EXPECT_EQ(substitute_variables("", vars, "f", "k"), "");
}

TEST(SubstituteVariables, UndefinedOrUnterminatedNamesTheKey) {
  const LaunchVariables vars{{"a", "1"}};
  try {
    substitute_variables("${b}", vars, "file.yaml", "processes[0].args[1]");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "processes[0].args[1]");
    EXPECT_NE(e.problem().find("undefined variable ${b}"), std::string::npos);
  }
  EXPECT_THROW(substitute_variables("${a", vars, "f", "k"), ConfigError);
}

TEST(LoadLaunchFile, CommandLineBeatsFileVarsWhichBeatBuiltins) {
  test::TempDir dir;
  const std::string file = dir.file("l.yaml", R"(
grace_period: 1.5
vars:
  domain: "9"
  law: ftsmc
  derived: ${launch_dir}/x-${law}
processes:
  - name: p
    executable: sh
    args: ["${domain}", "${law}", "${derived}"]
    env: {K: "${law}"}
    exit_ends_launch: true
    start_delay: 0.25
    stop_grace: 30
)");
  const LaunchSpec from_file = load_launch_file(file, {});
  ASSERT_EQ(from_file.processes.size(), 1u);
  EXPECT_EQ(from_file.grace_period_s, 1.5);
  EXPECT_EQ(from_file.processes[0].args,
            (std::vector<std::string>{"9", "ftsmc", dir.path() + "/x-ftsmc"}));
  const LaunchSpec overridden = load_launch_file(file, {{"domain", "3"}, {"law", "aftsmc"}});
  EXPECT_EQ(overridden.processes[0].args,
            (std::vector<std::string>{"3", "aftsmc", dir.path() + "/x-aftsmc"}));
  EXPECT_EQ(overridden.processes[0].env,
            (std::vector<std::pair<std::string, std::string>>{{"K", "aftsmc"}}));
  EXPECT_TRUE(overridden.processes[0].exit_ends_launch);
  EXPECT_EQ(overridden.processes[0].start_delay_s, 0.25);
  EXPECT_EQ(overridden.processes[0].stop_grace_s, 30.0);
}

// An empty section means none, as in every configuration file (config::YamlReader::section).
TEST(LoadLaunchFile, EmptyVarsAndEnvSectionsMeanNone) {
  test::TempDir dir;
  const std::string file = dir.file("l.yaml", "vars:\nprocesses:\n  - name: p\n    executable: sh\n    env:\n");
  const LaunchSpec spec = load_launch_file(file, {});
  ASSERT_EQ(spec.processes.size(), 1u);
  EXPECT_TRUE(spec.processes[0].env.empty());
}

TEST(LoadLaunchFile, BareExecutableResolvesInBinBeforePath) {
  test::TempDir dir;
  const std::string tool = dir.file("sh", "#!/bin/sh\n");
  ASSERT_EQ(::chmod(tool.c_str(), 0755), 0);
  const std::string file = dir.file("l.yaml", "processes:\n  - {name: p, executable: sh}\n");
  EXPECT_EQ(load_launch_file(file, {{"bin", dir.path()}}).processes[0].executable, tool);
  EXPECT_NE(load_launch_file(file, {{"bin", "/nonexistent"}}).processes[0].executable, tool);
}

TEST(LoadLaunchFile, ShippedLaunchFilesLoad) {
  for (const char* name : {"demo.yaml", "lockstep.yaml"}) {
    const std::string file = std::string(SKYARM_SOURCE_DIR) + "/deploy/launch/" + name;
    // Components resolve against the build's bin dir.
    const LaunchSpec spec =
        load_launch_file(file, {{"bin", std::string(SKYARM_BINARY_DIR) + "/bin"}, {"out", "/tmp/x"}});
    EXPECT_EQ(spec.processes.size(), 6u) << name;  // + the guarantee monitor; the bridge is optional
    bool ends = false;
    for (const auto& p : spec.processes) ends = ends || p.exit_ends_launch;
    EXPECT_TRUE(ends) << name << ": something must end the launch";
  }
}

TEST(LoadLaunchFile, EnabledLeavesAnOptionalProcessOutAndRejectsANonBoolean) {
  test::TempDir dir;
  const std::string file = dir.file("l.yaml", R"(
vars:
  extra: "false"
processes:
  - {name: a, executable: sh}
  - {name: b, executable: /nonexistent/not-checked-when-disabled, enabled: "${extra}"}
)");
  EXPECT_EQ(load_launch_file(file, {}).processes.size(), 1u);
  const std::string on = dir.file("on.yaml", "processes:\n  - {name: a, executable: sh}\n"
                                             "  - {name: b, executable: sh, enabled: \"${extra}\"}\n");
  EXPECT_EQ(load_launch_file(on, {{"extra", "true"}}).processes.size(), 2u);
  try {
    load_launch_file(on, {{"extra", "maybe"}});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "processes[1].enabled");
    EXPECT_NE(e.problem().find("'maybe'"), std::string::npos) << e.problem();
  }
  // demo.yaml: the bridge only with --set bridge=true.
  const std::string demo = std::string(SKYARM_SOURCE_DIR) + "/deploy/launch/demo.yaml";
  const LaunchVariables vars{{"bin", std::string(SKYARM_BINARY_DIR) + "/bin"}, {"out", "/tmp/x"}, {"bridge", "true"}};
  const LaunchSpec with = load_launch_file(demo, vars);
  ASSERT_EQ(with.processes.size(), 7u);
  bool has_bridge = false;
  for (const auto& p : with.processes) has_bridge = has_bridge || p.name == "bridge";
  EXPECT_TRUE(has_bridge);
}

// The booleans of every configuration file (config::parse_boolean), in the file and through
// --set: YAML 1.2's true/false in three cases, nothing else (1/0 included).
TEST(LoadLaunchFile, BooleansTakeTheOneRuleInTheFileAndThroughSet) {
  test::TempDir dir;
  const std::string on = dir.file("on.yaml", "processes:\n  - {name: a, executable: sh}\n"
                                             "  - {name: b, executable: sh, enabled: \"${extra}\"}\n");
  for (const char* yes : {"true", "True", "TRUE"}) {
    EXPECT_EQ(load_launch_file(on, {{"extra", yes}}).processes.size(), 2u) << yes;
  }
  for (const char* no : {"false", "False", "FALSE"}) {
    EXPECT_EQ(load_launch_file(on, {{"extra", no}}).processes.size(), 1u) << no;
  }
  for (const char* bad : {"1", "0", "yes", "no", "on", "off", "y", "n", "tRUE", ""}) {
    try {
      load_launch_file(on, {{"extra", bad}});
      ADD_FAILURE() << "accepted --set extra=" << bad;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), "processes[1].enabled");
      EXPECT_NE(e.problem().find("expected true or false, got '" + std::string(bad) + "'"), std::string::npos)
          << e.problem();
    }
  }
  int n = 0;
  for (const char* yes : {"true", "True", "TRUE"}) {
    const std::string f = dir.file("ends" + std::to_string(n++) + ".yaml",
                                   "processes:\n  - {name: a, executable: sh, exit_ends_launch: " + std::string(yes) + "}\n");
    EXPECT_TRUE(load_launch_file(f, {}).processes[0].exit_ends_launch) << yes;
  }
  for (const char* bad : {"yes", "on", "1", "\"true\""}) {
    const std::string f = dir.file("ends" + std::to_string(n++) + ".yaml",
                                   "processes:\n  - {name: a, executable: sh, exit_ends_launch: " + std::string(bad) + "}\n");
    try {
      load_launch_file(f, {});
      ADD_FAILURE() << "accepted exit_ends_launch: " << bad;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), "processes[0].exit_ends_launch");
      EXPECT_NE(e.problem().find("expected true or false"), std::string::npos) << e.problem();
    }
  }
}

}  // namespace
}  // namespace skyarm::tools
