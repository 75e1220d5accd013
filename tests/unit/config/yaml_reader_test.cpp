// config::YamlReader: strict reading by key, the errors naming the file and the dotted key, and
// the value rules every reader shares (parse_number, parse_integer, parse_boolean).

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/yaml_reader.h"

namespace skyarm::config {
namespace {

std::string write_temp(const std::string& text) {
  char name[] = "/tmp/skyarm_yaml_XXXXXX";
  const int fd = mkstemp(name);
  close(fd);
  std::ofstream(name) << text;
  return name;
}

/// The ConfigError that `read` throws on a reader over `text`; "no error" if none.
template <class F>
ConfigError error_of(const std::string& text, F read) {
  const std::string path = write_temp(text);
  try {
    YamlReader r(path);
    read(r);
  } catch (const ConfigError& e) {
    std::remove(path.c_str());
    return e;
  }
  std::remove(path.c_str());
  return ConfigError("", "", "no error");
}

TEST(YamlReader, UnknownKeysWrongTypesAndBrokenRulesNameTheFileAndTheKey) {
  const std::string path = write_temp("plant:\n  period: -1\n  extra: 3\nname: [1]\n");
  YamlReader r(path);
  auto plant = r.section("plant");
  double period = 0.001;
  try {
    plant.number("period", &period, YamlReader::positive());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.key(), "plant.period");
    EXPECT_NE(e.problem().find("must be > 0"), std::string::npos);
  }
  try {
    plant.finish();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "plant.extra");
  }
  std::string name;
  EXPECT_THROW(r.string("name", &name), ConfigError);
  std::remove(path.c_str());
  EXPECT_THROW(YamlReader("/nonexistent.yaml"), ConfigError);
}

TEST(YamlReader, AbsentKeysKeepDefaultsAndVectorsAreSizeChecked) {
  const std::string path = write_temp("v: [1, 2]\nn: .nan\n");
  YamlReader r(path);
  double x = 3.0;
  r.number("absent", &x);
  EXPECT_EQ(x, 3.0);
  std::vector<double> v;
  EXPECT_THROW(r.vector("v", &v, 3), ConfigError);
  EXPECT_THROW(r.number("n", &x), ConfigError);
  std::remove(path.c_str());
}

TEST(YamlReader, AQuotedValueIsAStringNotANumber) {
  const ConfigError e = error_of("a:\n  period: \"0.5\"\n", [](YamlReader& r) {
    double p = 0;
    r.section("a").number("period", &p);
  });
  EXPECT_EQ(e.key(), "a.period");
  EXPECT_EQ(e.problem(), "expected a number, got the quoted string \"0.5\"");
  const ConfigError i = error_of("n: \"3\"\n", [](YamlReader& r) {
    int n = 0;
    r.integer("n", &n, 0, 10);
  });
  EXPECT_EQ(i.key(), "n");
  EXPECT_NE(i.problem().find("quoted string"), std::string::npos) << i.problem();
  // A string accessor takes any scalar, quoted or not.
  const std::string path = write_temp("id: \"7\"\nname: 7\n");
  YamlReader r(path);
  std::string id, name;
  r.string("id", &id);
  r.string("name", &name);
  EXPECT_EQ(id, "7");
  EXPECT_EQ(name, "7");
  std::remove(path.c_str());
}

TEST(YamlReader, IntegersAreDecimalAndInRange) {
  const std::string path = write_temp("a: 010\nb: -3\nc: 0x10\nd: 2.0\ne: 200\n");
  YamlReader r(path);
  int a = 0, b = 0, unchanged = 5;
  r.integer("a", &a, 0, 100);
  EXPECT_EQ(a, 10);  // not octal
  r.integer("b", &b, -5, 5);
  EXPECT_EQ(b, -3);
  EXPECT_THROW(r.integer("c", &unchanged, 0, 100), ConfigError);
  EXPECT_THROW(r.integer("d", &unchanged, 0, 100), ConfigError);
  try {
    r.integer("e", &unchanged, 0, 100);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.problem(), "= 200: must be in [0, 100]");
  }
  EXPECT_EQ(unchanged, 5);
  std::remove(path.c_str());
}

TEST(YamlReader, AnEmptySectionIsTheDefaultsAndANonMapSectionIsAnError) {
  const std::string path = write_temp("plant:\nstale: [1]\n");
  YamlReader r(path);
  auto plant = r.section("plant");
  double d = 1.5;
  plant.number("duration", &d);
  EXPECT_EQ(d, 1.5);
  try {
    r.section("stale");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "stale");
    EXPECT_EQ(e.problem(), "expected a mapping, got a list");
  }
  std::remove(path.c_str());
}

TEST(YamlReader, AllowOnlyNamesTheFirstUnknownKeyAndTheKnownOnes) {
  const ConfigError e = error_of("name: x\nprocesess: []\n", [](YamlReader& r) { r.allow_only({"name", "processes"}); });
  EXPECT_EQ(e.key(), "procesess");
  EXPECT_EQ(e.problem(), "unknown key (allowed: name, processes)");
}

TEST(YamlReader, AParsedMapIsReadUnderItsPrefix) {
  YamlReader r("report.json: config", "monitor", YAML::Load("{window_s: -1}"));
  double w = 0.5;
  try {
    r.number("window_s", &w, YamlReader::positive());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "report.json: config");
    EXPECT_EQ(e.key(), "monitor.window_s");
  }
  EXPECT_THROW(YamlReader("x", "monitor", YAML::Load("[1, 2]")), ConfigError);
}

// A component config's booleans (config::parse_boolean): YAML 1.2's core schema, nothing of
// YAML 1.1's yes/no/on/off/y/n (yaml-cpp's own as<bool> takes those), no 1/0, no quoted text.
TEST(YamlReader, BooleansAreTrueOrFalseInThreeCasesAndNothingElse) {
  for (const auto& [text, want] : std::vector<std::pair<std::string, bool>>{
           {"true", true}, {"True", true}, {"TRUE", true}, {"false", false}, {"False", false}, {"FALSE", false}}) {
    const std::string path = write_temp("plant:\n  publish_acceleration: " + text + "\n");
    YamlReader r(path);
    bool b = !want;
    r.section("plant").boolean("publish_acceleration", &b);
    EXPECT_EQ(b, want) << text;
    std::remove(path.c_str());
  }
  for (const std::string bad : {"yes", "no", "on", "off", "y", "n", "Yes", "NO", "1", "0", "tRUE", "\"true\"", "[true]"}) {
    const ConfigError e = error_of("plant:\n  publish_acceleration: " + bad + "\n", [](YamlReader& r) {
      bool b = false;
      r.section("plant").boolean("publish_acceleration", &b);
    });
    EXPECT_EQ(e.key(), "plant.publish_acceleration") << bad;
    EXPECT_NE(e.problem().find("expected true or false"), std::string::npos) << bad << ": " << e.problem();
  }
}

TEST(ValueRules, BooleansAndTheirMessage) {
  EXPECT_EQ(parse_boolean("TRUE"), true);
  EXPECT_EQ(parse_boolean("False"), false);
  for (const char* bad : {"", "yes", "No", "ON", "off", "y", "N", "1", "0", " true", "true ", "tRue"}) {
    EXPECT_FALSE(parse_boolean(bad).has_value()) << "'" << bad << "'";
  }
  EXPECT_EQ(boolean_problem("yes"),
            "expected true or false, got 'yes' (a boolean is true, True, TRUE, false, False or FALSE)");
}

TEST(ValueRules, NumbersAreDecimalTextAsAWhole) {
  EXPECT_EQ(parse_number("0.5"), 0.5);
  EXPECT_EQ(parse_number("-3"), -3.0);
  EXPECT_EQ(parse_number("1e-3"), 1e-3);
  EXPECT_EQ(parse_number("+2."), 2.0);
  EXPECT_TRUE(std::isinf(*parse_number(".inf")));
  EXPECT_TRUE(std::isinf(*parse_number("1e999")));
  EXPECT_TRUE(std::isnan(*parse_number(".NaN")));
  for (const char* bad : {"", " 1", "1 ", "abc", "0x10", "inf", "nan", "1,5", "5ms", "e", "-", "."}) {
    EXPECT_FALSE(parse_number(bad).has_value()) << "'" << bad << "'";
  }
  EXPECT_EQ(parse_integer("42"), 42);
  EXPECT_EQ(parse_integer("+7"), 7);
  EXPECT_EQ(parse_integer("-0"), 0);
  for (const char* bad : {"", "+", "1.0", "0x1", "1e3", " 1", "99999999999999999999"}) {
    EXPECT_FALSE(parse_integer(bad).has_value()) << "'" << bad << "'";
  }
}

TEST(YamlReader, AKeyGivenTwiceInAnyMapIsAnErrorNamingIt) {
  EXPECT_EQ(error_of("a: 1\na: 2\n", [](YamlReader&) {}).key(), "a");
  const ConfigError nested = error_of("plant:\n  period: 1\n  period: 2\n", [](YamlReader& r) { r.section("plant"); });
  EXPECT_EQ(nested.key(), "plant.period");
  EXPECT_EQ(nested.problem(), "duplicate key");
  const ConfigError entry = error_of("l: [{x: 1, x: 2}]\n", [](YamlReader& r) { r.list("l")[0].map({"x"}); });
  EXPECT_EQ(entry.key(), "l[0].x");
}

TEST(YamlReader, ListEntriesAreReadUnderTheirOwnKeysByTheSameRules) {
  const std::string path = write_temp("l: [1.5, [1, 2, 3], {a: 2}, word]\nseed: 18446744073709551615\n");
  YamlReader r(path);
  const std::vector<YamlValue> l = r.list("l", 4, "things");
  ASSERT_EQ(l.size(), 4u);
  EXPECT_EQ(l[0].key(), "l[0]");
  EXPECT_TRUE(l[0].is_scalar());
  EXPECT_EQ(l[0].number(), 1.5);
  EXPECT_EQ(l[1].numbers(3), (std::vector<double>{1, 2, 3}));
  double a = 0;
  YamlReader m = l[2].map({"a"});
  m.number("a", &a);
  EXPECT_EQ(a, 2.0);
  EXPECT_EQ(l[3].string(), "word");
  std::uint64_t seed = 0;
  r.unsigned_integer("seed", &seed);
  EXPECT_EQ(seed, 18446744073709551615ULL);
  EXPECT_EQ(r.keys(), (std::vector<std::string>{"l", "seed"}));
  r.finish();
  std::remove(path.c_str());

  const auto problem = [](const std::string& text, const auto& read) { return error_of(text, read); };
  EXPECT_EQ(problem("l: [1, 2]\n", [](YamlReader& r) { r.list("l", 3, "things"); }).problem(), "expected 3 things, got 2");
  EXPECT_EQ(problem("l: 3\n", [](YamlReader& r) { r.list("l", 3, "things"); }).problem(),
            "expected a list of 3 things, got a scalar");
  const ConfigError word = problem("l: [x]\n", [](YamlReader& r) { r.list("l")[0].number(); });
  EXPECT_EQ(word.key(), "l[0]");
  EXPECT_EQ(word.problem(), "expected a number, got 'x'");
  EXPECT_EQ(problem("l: [{b: 1}]\n", [](YamlReader& r) { r.list("l")[0].map({"a"}); }).key(), "l[0].b");
  EXPECT_EQ(problem("l: [[1, 2]]\n", [](YamlReader& r) { r.list("l")[0].numbers(3); }).problem(),
            "expected 3 numbers, got 2");
  EXPECT_EQ(problem("seed: -1\n", [](YamlReader& r) {
              std::uint64_t s = 0;
              r.unsigned_integer("seed", &s);
            }).problem(),
            "expected a whole number in [0, 2^64 - 1], got '-1'");
}

TEST(ValueRules, TheShortestNumberTextReadsBackExactly) {
  EXPECT_EQ(shortest_number(9.81), "9.81");
  EXPECT_EQ(shortest_number(20), "20");
  EXPECT_EQ(shortest_number(0.1 + 0.2), "0.30000000000000004");
  for (double v : {1e-300, 1.0 / 3.0, -2.5e17, 6.02214076e23}) {
    EXPECT_EQ(std::strtod(shortest_number(v).c_str(), nullptr), v) << v;
  }
  EXPECT_EQ(parse_unsigned("0"), 0u);
  for (const char* bad : {"", "-1", "+1", "1.0", "18446744073709551616", "0x1"}) {
    EXPECT_FALSE(parse_unsigned(bad).has_value()) << "'" << bad << "'";
  }
}

}  // namespace
}  // namespace skyarm::config
