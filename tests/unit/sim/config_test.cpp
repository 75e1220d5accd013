// The strict scenario loader: every error names the file, the dotted key and the problem;
// the shipped paper.yaml is exactly the paper's scenario; emit -> load reproduces a scenario.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/config_error.h"
#include "common/config/config_file.h"
#include "common/config/effective_config.h"
#include "common/config/scenario_loader.h"

namespace skyarm::config {
namespace {

const std::string kOrigin = "test.yaml";

/// Loads `text`, expects a ConfigError and returns it.
ConfigError expect_error(const std::string& text) {
  try {
    load_scenario_from_string(text, kOrigin);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text;
  return ConfigError("", "", "");
}

void expect_same(const sim::Scenario& a, const sim::Scenario& b) {
  // The emitter writes every field with round-trip precision, so equal text = equal scenario.
  EXPECT_EQ(emit_scenario_yaml(a), emit_scenario_yaml(b));
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.duration, b.duration);
  EXPECT_EQ(a.control_period, b.control_period);
  EXPECT_TRUE(a.disturbance == b.disturbance);
  EXPECT_TRUE(a.reference == b.reference);
  EXPECT_EQ(a.initial.eta, b.initial.eta);
  EXPECT_EQ(a.observer.Tc1, b.observer.Tc1);
  EXPECT_EQ(a.controller.Tc2, b.controller.Tc2);
  EXPECT_EQ(a.controller.adaptive.epsilon, b.controller.adaptive.epsilon);
  EXPECT_EQ(a.model.link_inertia[1], b.model.link_inertia[1]);
}

TEST(ScenarioConfig, PaperYamlIsExactlyThePaperScenario) {
  const sim::Scenario loaded =
      load_scenario(std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml");
  expect_same(loaded, sim::paper_scenario());
}

TEST(ScenarioConfig, EmptyDocumentIsThePaperScenario) {
  expect_same(load_scenario_from_string("", kOrigin), sim::paper_scenario());
  expect_same(load_scenario_from_string("scenario: paper\n", kOrigin), sim::paper_scenario());
}

TEST(ScenarioConfig, ShippedScenariosLoad) {
  const std::string dir = std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/";
  const sim::Scenario setpoint = load_scenario(dir + "setpoint.yaml");
  EXPECT_TRUE(setpoint.reference.is_constant());
  EXPECT_EQ(setpoint.reference.value(3.0)[2], 10.0);
  const sim::Scenario model_error = load_scenario(dir + "model_error.yaml");
  EXPECT_EQ(model_error.model_error.mass_scale, 1.2);
  EXPECT_EQ(model_error.model_error.inertia_scale, 1.3);
  EXPECT_FALSE(model_error.model_error.external_force.is_constant());
  EXPECT_FALSE(model_error.model_error.is_none());
}

TEST(ScenarioConfig, EmitThenLoadRoundTripsANonDefaultScenario) {
  sim::Scenario s = sim::paper_scenario();
  s.name = "custom";
  s.duration = 3.5;
  s.control_period = 5e-4;
  s.model.airframe_mass = 2.345678901234567;
  s.model_error.mass_scale = 1.1;
  s.model_error.external_force = sim::Signal::constant(sim::VectorN::LinSpaced(0.1, 0.8));
  s.plant.substeps = 7;
  s.plant.actuator_limit = sim::VectorN::Constant(123.456);
  s.initial.eta << 1.0 / 3.0, -2, 3, 0.1, -0.2, 0.3, 0.4, -0.5;
  s.initial.delta_hat.setConstant(-0.7);
  s.observer.mode = control::ObserverMode::kDifferentiation;
  s.observer.sigma = 3.25;
  s.controller.compensation = control::Compensation::kEstimate;
  s.controller.adaptive.rho0 = 2.0;
  s.metrics.tracking_band = 0.05;
  const sim::Scenario back = load_scenario_from_string(emit_scenario_yaml(s), "emitted");
  expect_same(back, s);
  EXPECT_EQ(back.plant.actuator_limit, s.plant.actuator_limit);
  EXPECT_EQ(back.observer.mode, control::ObserverMode::kDifferentiation);
  EXPECT_EQ(back.controller.compensation, control::Compensation::kEstimate);
}

/// Every key a parameter set's Serialize declares, dotted from the scenario's root, with a
/// pointer to its number or, for an enum, a spelling other than its value's.
struct Fields {
  std::string prefix;
  std::vector<std::pair<std::string, double*>>* numbers;
  std::vector<std::pair<std::string, std::string>>* choices;
  void Visit(const char* name, double* value) { numbers->emplace_back(prefix + name, value); }
  template <class T>
  void Visit(const char* name, T* value) {
    if constexpr (std::is_enum_v<T>) {
      for (const auto& [v, spelling] : control::EnumNames<T>::kValues) {
        if (v != *value) {
          choices->emplace_back(prefix + name, spelling);
          break;
        }
      }
    } else {
      Fields nested{prefix + name + ".", numbers, choices};
      value->Serialize(&nested);
    }
  }
};

void collect(sim::Scenario* s, std::vector<std::pair<std::string, double*>>* numbers,
             std::vector<std::pair<std::string, std::string>>* choices) {
  Fields observer{"observer.", numbers, choices}, controller{"controller.", numbers, choices},
      metrics{"metrics.", numbers, choices};
  s->observer.Serialize(&observer);
  s->controller.Serialize(&controller);
  s->metrics.Serialize(&metrics);
}

/// "controller.adaptive.rho0", "1.5" -> "controller:\n  adaptive:\n    rho0: 1.5\n".
std::string nested_yaml(const std::string& dotted, const std::string& value) {
  std::string out, indent, rest = dotted;
  for (std::size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1)) {
    out += indent + rest.substr(0, dot) + ":\n";
    indent += "  ";
  }
  return out + indent + rest + ": " + value + "\n";
}

// The loader, the emitter and the effective configuration all walk each set's Serialize: a key
// set alone in a file is read into its field, written back, and published under its dotted name.
TEST(ScenarioConfig, EveryKeyAParameterSetDeclaresIsReadWrittenAndPublished) {
  sim::Scenario defaults = sim::paper_scenario();
  std::vector<std::pair<std::string, double*>> numbers;
  std::vector<std::pair<std::string, std::string>> choices;
  collect(&defaults, &numbers, &choices);
  ASSERT_EQ(numbers.size(), 7u + 18 + 7 + 2);  // observer, controller, its adaptive gain, metrics
  ASSERT_EQ(choices.size(), 2u);                   // observer.mode, controller.compensation
  auto check = [](const std::string& key, const std::string& text, const sim::Scenario& expected) {
    SCOPED_TRACE(key + " = " + text);
    const sim::Scenario loaded = load_scenario_from_string(nested_yaml(key, text), kOrigin);
    EXPECT_EQ(emit_scenario_yaml(loaded), emit_scenario_yaml(expected));
    const EffectiveConfig published = EffectiveConfig::of(loaded, "realtime");
    bool found = false;
    for (const auto& [k, v] : published.entries()) found |= k == key && v == text;
    EXPECT_TRUE(found) << published.text();
  };
  for (std::size_t i = 0; i < numbers.size(); ++i) {
    sim::Scenario expected = sim::paper_scenario();
    std::vector<std::pair<std::string, double*>> fields;
    std::vector<std::pair<std::string, std::string>> unused;
    collect(&expected, &fields, &unused);
    // A little off the default: every ratio rule still holds, and the text round-trips.
    *fields[i].second = *fields[i].second * 1.0625;
    char text[32];
    for (int precision = 1; precision <= 17; ++precision) {  // the emitter's shortest round-trip text
      std::snprintf(text, sizeof text, "%.*g", precision, *fields[i].second);
      if (std::strtod(text, nullptr) == *fields[i].second) break;
    }
    check(fields[i].first, text, expected);
  }
  sim::Scenario differentiating = sim::paper_scenario(), estimate_only = sim::paper_scenario();
  differentiating.observer.mode = control::ObserverMode::kDifferentiation;
  estimate_only.controller.compensation = control::Compensation::kEstimate;
  check(choices[0].first, choices[0].second, differentiating);
  check(choices[1].first, choices[1].second, estimate_only);
  EXPECT_EQ(expect_error("controller:\n  compensation: both\n").problem(),
            "'both' is not one of: estimate_plus_residual, estimate");
}

TEST(ScenarioConfig, OmittedKeysTakeThePaperDefaults) {
  const sim::Scenario s = load_scenario_from_string("observer:\n  Tc1: 5\n", kOrigin);
  EXPECT_EQ(s.observer.Tc1, 5.0);
  EXPECT_EQ(s.observer.sigma, 2.0);
  EXPECT_EQ(s.controller.Tc2, 8.0);
  // An empty section is its defaults, as in every configuration file.
  EXPECT_EQ(load_scenario_from_string("observer:\ncontroller:\n", kOrigin).controller.Tc2, 8.0);
}

TEST(ScenarioConfig, UnknownTopLevelKeyListsTheValidKeys) {
  const ConfigError e = expect_error("durration: 5\n");
  EXPECT_EQ(e.file(), kOrigin);
  EXPECT_EQ(e.key(), "durration");
  EXPECT_NE(e.problem().find("unknown key"), std::string::npos) << e.what();
  EXPECT_NE(e.problem().find("duration"), std::string::npos) << e.what();
  EXPECT_NE(e.problem().find("control_period"), std::string::npos) << e.what();
}

TEST(ScenarioConfig, UnknownNestedKeyIsNamedWithItsPath) {
  const ConfigError e = expect_error("controller:\n  adaptive:\n    rho_c: 1\n");
  EXPECT_EQ(e.key(), "controller.adaptive.rho_c");
  EXPECT_NE(e.problem().find("rho_b"), std::string::npos) << e.what();
  const ConfigError t = expect_error(
      "disturbance: [0, 0, 0, 0, 0, 0, 0, {terms: [{amplitude: 1, omega: 1, freq: 2}]}]\n");
  EXPECT_EQ(t.key(), "disturbance[7].terms[0].freq");
}

TEST(ScenarioConfig, DuplicateKeyIsAnError) {
  const ConfigError e = expect_error("observer:\n  Tc1: 5\n  Tc1: 6\n");
  EXPECT_EQ(e.key(), "observer.Tc1");
  EXPECT_NE(e.problem().find("duplicate"), std::string::npos);
}

TEST(ScenarioConfig, WrongTypeNamesKeyAndValue) {
  const ConfigError e = expect_error("observer:\n  Tc1: fast\n");
  EXPECT_EQ(e.file(), kOrigin);
  EXPECT_EQ(e.key(), "observer.Tc1");
  EXPECT_NE(e.problem().find("expected a number"), std::string::npos) << e.what();
  EXPECT_NE(e.problem().find("fast"), std::string::npos) << e.what();

  EXPECT_EQ(expect_error("observer: 3\n").key(), "observer");
  EXPECT_EQ(expect_error("observer:\n  Tc1: \"8\"\n").key(), "observer.Tc1");
  EXPECT_EQ(expect_error("observer:\n  Tc1:\n").key(), "observer.Tc1");
  EXPECT_EQ(expect_error("plant:\n  substeps: 2.5\n").key(), "plant.substeps");
  EXPECT_EQ(expect_error("initial_state:\n  eta: 0\n").key(), "initial_state.eta");
  EXPECT_EQ(expect_error("observer:\n  mode: magic\n").key(), "observer.mode");
  EXPECT_EQ(expect_error("controller:\n  compensation: both\n").key(), "controller.compensation");
}

TEST(ScenarioConfig, WrongVectorLengthSaysEight) {
  const ConfigError e = expect_error("initial_state:\n  eta: [1, 2, 3]\n");
  EXPECT_EQ(e.key(), "initial_state.eta");
  EXPECT_NE(e.problem().find("expected 8"), std::string::npos) << e.what();
  EXPECT_NE(e.problem().find("got 3"), std::string::npos) << e.what();
  EXPECT_EQ(expect_error("reference: [1, 2]\n").key(), "reference");
  EXPECT_EQ(expect_error("plant:\n  actuator_limit: [1, 2, 3, 4, 5, 6, 7, 8, 9]\n").key(),
            "plant.actuator_limit");
  EXPECT_EQ(expect_error("model:\n  link_mass: [0.5]\n").key(), "model.link_mass");
}

TEST(ScenarioConfig, OutOfRangeValueIsRethrownWithTheFile) {
  const ConfigError e = expect_error("controller:\n  Tc2: -1\n");
  EXPECT_EQ(e.file(), kOrigin);
  EXPECT_EQ(e.key(), "controller.Tc2");
  EXPECT_NE(e.problem().find("-1"), std::string::npos) << e.what();
  EXPECT_NE(e.problem().find("> 0"), std::string::npos) << e.what();

  EXPECT_EQ(expect_error("observer:\n  sigma: 0\n").key(), "observer.sigma");
  EXPECT_EQ(expect_error("model:\n  airframe_mass: -2\n").key(), "model.airframe_mass");
  EXPECT_EQ(expect_error("plant:\n  substeps: 0\n").key(), "plant.substeps");
  EXPECT_EQ(expect_error("duration: 0\n").key(), "duration");
  EXPECT_EQ(expect_error("metrics:\n  tracking_band: 0\n").key(), "metrics.tracking_band");
  EXPECT_EQ(expect_error("model_error:\n  inertia_scale: 0\n").key(), "model_error.inertia_scale");
  EXPECT_EQ(expect_error("disturbance: [0, 0, 0, 0, 0, 0, 0, {terms: [{amplitude: 1, omega: 1, "
                         "decay: -1}]}]\n").key(),
            "disturbance[7].terms[0].decay");
  // m/n outside (1, 2): the params' own rule, reported under the pair.
  const ConfigError r = expect_error("controller:\n  m: 7\n");
  EXPECT_NE(r.key().find("controller."), std::string::npos) << r.what();
}

// The loader reports the key a rule names (dynamics::ValidationError's fields) and the value and
// rule as the problem; an indexed entry's name stays out of the key.
TEST(ScenarioConfig, ARuleBrokenAfterReadingNamesItsKeyValueAndRule) {
  const ConfigError limit = expect_error("plant:\n  actuator_limit: [1, 1, 1, 0, 1, 1, 1, 1]\n");
  EXPECT_EQ(limit.key(), "plant.actuator_limit[3]");
  EXPECT_EQ(limit.problem(), "value 0: must be > 0 (inf = no limit)");
  const ConfigError rho = expect_error("controller:\n  adaptive:\n    rho0: 100\n");
  EXPECT_EQ(rho.key(), "controller.adaptive.rho0");
  EXPECT_EQ(rho.problem(), "value 100: must satisfy rho_a <= rho0 <= rho_b (rho_a = 0.5, rho_b = 5)");
  const ConfigError ratio = expect_error("controller:\n  m: 7\n");
  EXPECT_EQ(ratio.key(), "controller.m/n");
  EXPECT_EQ(ratio.problem(), "value 2.3333333333333335: r1 must be in (1, 2)");
  const ConfigError decay = expect_error("reference: [0, {terms: [{amplitude: 1, omega: 1, decay: -0.25}]}, 0, 0, 0, 0, 0, 0]\n");
  EXPECT_EQ(decay.key(), "reference[1].terms[0].decay");
  EXPECT_EQ(decay.problem(), "value -0.25: must be finite and >= 0 (bounded on t >= 0)");
  EXPECT_STREQ(expect_error("duration: 0.0015\n").what(),
               (kOrigin + ": duration: value 0.0015: must be an integer multiple of control_period").c_str());
}

TEST(ScenarioConfig, NonFiniteNumbersAreRejected) {
  for (const char* text : {"observer:\n  k: .nan\n", "observer:\n  k: .inf\n",
                           "observer:\n  k: -.inf\n", "observer:\n  k: nan\n",
                           "observer:\n  k: 1e999\n"}) {
    const ConfigError e = expect_error(text);
    EXPECT_EQ(e.key(), "observer.k") << text;
    EXPECT_FALSE(e.problem().empty());
  }
  const ConfigError e = expect_error("initial_state:\n  eta: [0, 0, 0, 0, .nan, 0, 0, 0]\n");
  EXPECT_EQ(e.key(), "initial_state.eta[4]");
  EXPECT_NE(e.problem().find("finite"), std::string::npos) << e.what();
}

// The scenario's numbers follow the value rules of every other SkyArm file (config::parse_number,
// parse_integer): no hexadecimal, no C spellings of infinity, no padding.
TEST(ScenarioConfig, NumbersFollowTheRulesOfEveryOtherConfigurationFile) {
  for (const char* text : {"0x10", "inf", "1,5"}) {
    const ConfigError e = expect_error(std::string("observer:\n  k: ") + text + "\n");
    EXPECT_EQ(e.key(), "observer.k");
    EXPECT_EQ(e.problem(), std::string("expected a number, got '") + text + "'");
  }
  EXPECT_EQ(expect_error("plant:\n  substeps: 0x4\n").problem(), "expected an integer, got '0x4'");
  EXPECT_EQ(load_scenario_from_string("observer:\n  k: +1.5e-1\nplant:\n  substeps: +2\n", kOrigin).plant.substeps, 2);
}

TEST(ScenarioConfig, SyntaxErrorAndMissingFile) {
  const ConfigError e = expect_error("observer: [1, 2\n");
  EXPECT_EQ(e.file(), kOrigin);
  EXPECT_NE(e.problem().find("line"), std::string::npos) << e.what();
  try {
    load_scenario("/nonexistent/dir/scenario.yaml");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const ConfigError& err) {
    EXPECT_EQ(err.file(), "/nonexistent/dir/scenario.yaml");
    EXPECT_NE(err.problem().find("does not exist"), std::string::npos) << err.what();
  }
}

/// A fresh directory under the system's temporary directory, removed at scope exit.
class ScratchDir {
 public:
  ScratchDir()
      : path_(std::filesystem::temp_directory_path() /
              ("skyarm-config-file-test-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name, const std::string& text) const {
    const std::string p = (path_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

/// read_config_text(path) must throw a ConfigError naming `path` whose problem contains `part`.
void expect_file_error(const std::string& path, const std::string& part) {
  try {
    read_config_text(path, "scenario file");
    ADD_FAILURE() << "no error for " << path;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(e.problem().find(part), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(ConfigFile, DirectoriesEmptyFilesAndCutOffFilesAreErrorsNamingTheFile) {
  const ScratchDir dir;
  expect_file_error(dir.path(), "is a directory, not a file");
  expect_file_error(dir.path() + "/absent.yaml", "does not exist");
  expect_file_error(dir.file("empty.yaml", ""), "is empty (0 bytes)");
  expect_file_error(dir.file("blank.yaml", "\n  \n\t\n"), "is empty (only blank lines and comments)");
  expect_file_error(dir.file("comments.yaml", "# a header\n  # and an indented comment\n"),
                    "is empty (only blank lines and comments)");
  // "duration: 20" cut after its first digit: valid YAML with the wrong value, caught only
  // because the last line has no newline.
  expect_file_error(dir.file("cut.yaml", "scenario: paper\nduration: 2"), "looks cut off");
  try {
    load_yaml_file(dir.file("bad.yaml", "eta: [0, 0,\n"));
    ADD_FAILURE() << "no error for a cut flow sequence";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.problem().find("not valid YAML at line"), std::string::npos) << e.what();
  }
  // A document that is only "---" parses to null: empty too.
  try {
    load_yaml_file(dir.file("marker.yaml", "---\n"));
    ADD_FAILURE() << "no error for a document marker alone";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.problem().find("is empty"), std::string::npos) << e.what();
  }
}

TEST(ConfigFile, ACompleteFileIsReadAsIs) {
  const ScratchDir dir;
  const std::string text = "# comment\nduration: 2\n";
  EXPECT_EQ(read_config_text(dir.file("ok.yaml", text)), text);
  EXPECT_EQ(load_yaml_file(dir.file("ok2.yaml", text))["duration"].as<double>(), 2.0);
  // Through the scenario loader: the same file gives the scenario it says.
  EXPECT_EQ(load_scenario(dir.file("ok3.yaml", text)).duration, 2.0);
}

TEST(ConfigFile, EveryEmittedScenarioEndsWithANewline) {
  // Files SkyArm writes (out/*/scenario.yaml, sweep scenarios) must pass its own reader.
  const std::string text = emit_scenario_yaml(sim::paper_scenario());
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const ScratchDir dir;
  expect_same(load_scenario(dir.file("emitted.yaml", text)), sim::paper_scenario());
}

}  // namespace
}  // namespace skyarm::config
