// The batch engine of `skyarm verify` (common/verify, docs/verification.md): seeding,
// distributions, bad configuration, the CSV form, --jobs and shard independence (bit for bit),
// merge checks, the report and the worst-case search. Short scenarios (2.5 s, Tc's scaled
// down) keep every case to a second or two.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/config/config_error.h"
#include "common/config/scenario_loader.h"
#include "common/verify/config.h"
#include "common/verify/engine.h"
#include "common/verify/report.h"

namespace skyarm::verify {
namespace {

namespace fs = std::filesystem;

/// A 2.5 s paper scenario whose deadlines fall inside it (Tc1 = 1.5 s, Tc2 + Tc3 = 2 s).
constexpr const char* kShortScenario =
    "scenario: short\nduration: 2.5\nobserver: {Tc1: 1.5}\ncontroller: {Tc2: 1.0, Tc3: 1.0}\n";

class VerifyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("skyarm_verify_unit_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "short.yaml") << kShortScenario;
  }
  void TearDown() override { fs::remove_all(dir_); }

  VerifyConfig config(const std::string& body) {
    return load_verify_config_from_string("scenario: short.yaml\n" + body, "test.yaml", dir_.string());
  }
  /// The error a config raises (empty when it loads).
  std::string error_of(const std::string& body) {
    try {
      config(body);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  }
  static std::string read(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
  }
  fs::path dir_;
};

const char* kBatch =
    "name: unit\nruns: 12\nseed: 42\nworst: 3\n"
    "dimensions:\n"
    "  eta.position: {distribution: uniform, min: -5, max: 5}\n"
    "  eta.angles: {distribution: uniform, min: -0.5, max: 0.5}\n"
    "  eta_dot.all: {distribution: normal, mean: 0, stddev: 1, min: -2, max: 2}\n"
    "  disturbance.amplitude_scale: {distribution: uniform, min: 0.5, max: 2}\n"
    "  delay.command: {distribution: grid, min: 0, max: 0.004, points: 3}\n"
    "  actuator.limit_scale: {distribution: uniform, min: 0.5, max: 3}\n"
    "actuator_limit_base: [40, 40, 60, 5, 5, 5, 2, 2]\n"
    "search: {restarts: 3, iterations: 2}\n";

TEST(VerifySeeding, RunSeedIsTheDocumentedHashAndDrawsAreIndependentOfOtherDimensions) {
  // splitmix64 of 0 is the published first output of SplitMix64 seeded with 0.
  EXPECT_EQ(splitmix64(0), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(run_seed(7, 3), splitmix64(splitmix64(7) ^ 3));
  EXPECT_NE(run_seed(7, 3), run_seed(7, 4));
  EXPECT_NE(run_seed(7, 3), run_seed(8, 3));
  const double u = uniform01(run_seed(7, 3), kStateDelay, 0);
  EXPECT_GE(u, 0.0);
  EXPECT_LT(u, 1.0);
}

TEST_F(VerifyTest, EachDimensionsValueDependsOnlyOnSeedIndexAndDimension) {
  const VerifyConfig a = config("runs: 5\ndimensions:\n  delay.state: {distribution: uniform, min: 0, max: 0.01}\n");
  const VerifyConfig b = config(
      "runs: 5\ndimensions:\n  eta.x: {distribution: uniform, min: -1, max: 1}\n"
      "  delay.state: {distribution: uniform, min: 0, max: 0.01}\n");
  for (long i = 0; i < 5; ++i) {
    EXPECT_EQ(sample(a, i).value[kStateDelay], sample(b, i).value[kStateDelay]) << i;
    EXPECT_GE(sample(a, i).value[kStateDelay], 0.0);
    EXPECT_LE(sample(a, i).value[kStateDelay], 0.01);
  }
  EXPECT_NE(sample(a, 0).value[kStateDelay], sample(a, 1).value[kStateDelay]);
}

TEST_F(VerifyTest, DistributionsGridNormalChoiceAndFixed) {
  const VerifyConfig c = config(
      "runs: 12\nlaw: {distribution: choice, values: [ftsmc, pt-aftsmc]}\ndimensions:\n"
      "  eta.x: {distribution: grid, min: 0, max: 1, points: 3}\n"
      "  eta.y: {distribution: grid, min: 10, max: 20, points: 2}\n"
      "  eta.z: {distribution: fixed, value: 25}\n"
      "  eta_dot.x: {distribution: normal, mean: 0, stddev: 10, min: -1, max: 1}\n");
  std::set<control::Law> laws;
  for (long i = 0; i < 12; ++i) {
    const RunParams p = sample(c, i);
    EXPECT_EQ(p.value[kEta0 + 0], 0.5 * static_cast<double>(i % 3)) << i;  // fastest
    EXPECT_EQ(p.value[kEta0 + 1], (i / 3) % 2 == 0 ? 10.0 : 20.0) << i;
    EXPECT_EQ(p.value[kEta0 + 2], 25.0);
    EXPECT_GE(p.value[kEtaDot0], -1.0);
    EXPECT_LE(p.value[kEtaDot0], 1.0);
    laws.insert(p.law);
    // Undeclared: the base scenario's.
    EXPECT_EQ(p.value[kEta0 + 3], c.base.initial.eta[3]);
  }
  EXPECT_EQ(laws.size(), 2u) << "12 draws of a two-law choice gave one law";
}

TEST_F(VerifyTest, ApplyScalesTheDisturbanceSetsLimitsAndRoundsDelays) {
  const VerifyConfig c = config(
      "runs: 1\ndimensions:\n"
      "  disturbance.amplitude_scale: {distribution: fixed, value: 2}\n"
      "  disturbance.rate_scale: {distribution: fixed, value: 3}\n"
      "  model.mass_scale: {distribution: fixed, value: 1.1}\n"
      "  delay.state: {distribution: fixed, value: 0.0026}\n"
      "  actuator.limit_scale: {distribution: fixed, value: 0.5}\n"
      "actuator_limit_base: [40, 40, 60, 5, 5, 5, 2, 2]\n");
  const RunParams p = sample(c, 0);
  const sim::Scenario s = apply(c, p);
  // delta'(t) = 2 delta(3 t).
  for (double t : {0.0, 0.37, 1.9}) {
    EXPECT_NEAR((s.disturbance.value(t) - 2.0 * c.base.disturbance.value(3.0 * t)).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  }
  EXPECT_DOUBLE_EQ(s.model_error.mass_scale, 1.1);
  EXPECT_EQ(s.plant.actuator_limit[2], 30.0);
  EXPECT_EQ(s.plant.actuator_limit[7], 1.0);
  EXPECT_EQ(delays_of(c, p).state_steps, 3);  // 2.6 ms at h = 1 ms: the nearest period
  EXPECT_EQ(delays_of(c, p).command_steps, 0);
}

TEST_F(VerifyTest, BadConfigurationsNameTheKey) {
  auto expect = [&](const std::string& body, const std::string& key, const std::string& what) {
    const std::string e = error_of(body);
    EXPECT_NE(e.find(key), std::string::npos) << body << " -> " << e;
    EXPECT_NE(e.find(what), std::string::npos) << body << " -> " << e;
  };
  expect("runs: 4\ndimensions:\n  eta.x: {distribution: uniform, min: 2, max: 1}\n", "dimensions.eta.x", "min > max");
  expect("runs: 4\ndimensions:\n  eta.x: {distribution: lognormal, min: 0, max: 1}\n",
         "dimensions.eta.x.distribution", "unknown distribution 'lognormal'");
  expect("runs: 0\n", "runs", "must be >= 1");
  expect("dimensions: {}\n", "runs", "required");
  expect("runs: 4\ndimensions:\n  eta.w: {distribution: fixed, value: 1}\n", "dimensions.eta.w", "unknown dimension");
  expect("runs: 4\ndimensions:\n  eta.position: {distribution: fixed, value: 1}\n  eta.x: {distribution: fixed, value: 1}\n",
         "dimensions.eta.x", "declared twice");
  expect("runs: 4\ndimensions:\n  actuator.limit_scale: {distribution: uniform, min: 1, max: 2}\n",
         "actuator_limit_base", "required");
  expect("runs: 4\ndimensions:\n  delay.state: {distribution: uniform, min: -0.001, max: 0.002}\n",
         "dimensions.delay.state", "a delay must be >= 0");
  expect("runs: 4\ndimensions:\n  delay.state: {distribution: normal, mean: 0.002, stddev: 0.001}\n",
         "dimensions.delay.state", "needs min, max");
  expect("runs: 4\ndimensions:\n  model.mass_scale: {distribution: uniform, min: 0, max: 2}\n",
         "dimensions.model.mass_scale", "must be > 0");
  expect("runs: 4\ndimensions:\n  eta.x: {distribution: grid, min: 0, max: 1, points: 1}\n", "dimensions.eta.x.points", "[2, 100000]");
  expect("runs: 4\nlaw: smc\n", "law", "not one of");
  expect("runs: 4\nlaw: {distribution: pick, values: [ftsmc]}\n", "law.distribution", "unknown distribution 'pick'");
  expect("runs: 4\nsurprise: 1\n", "surprise", "unknown key");
  expect("runs: 4\nobjective: fun\n", "objective", "not one of");
  // The value rules of every configuration file (config::YamlReader): no hexadecimal, no key twice.
  expect("runs: 4\nduration: 0x10\n", "duration", "expected a number, got '0x10'");
  expect("runs: 4\ndimensions:\n  eta.x: {distribution: fixed, value: 1, value: 2}\n", "dimensions.eta.x.value",
         "duplicate key");
  expect("runs: 4\nseed: -3\n", "seed", "expected a whole number");
  EXPECT_THROW(load_verify_config_from_string("runs: 3\n", "t.yaml", dir_.string()), config::ConfigError);  // no scenario
  EXPECT_THROW(load_verify_config((dir_ / "missing.yaml").string()), config::ConfigError);
  // A bad base scenario: its own error, naming its file.
  std::ofstream(dir_ / "bad_scenario.yaml") << "controller: {Tc2: -1}\n";
  try {
    load_verify_config_from_string("scenario: bad_scenario.yaml\nruns: 2\n", "t.yaml", dir_.string());
    FAIL() << "accepted a bad scenario";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_scenario.yaml"), std::string::npos) << e.what();
  }
  EXPECT_EQ(error_of(kBatch), "");
}

TEST(VerifyShard, ParseShardRejectsOutOfRangeAndMalformed) {
  EXPECT_EQ(parse_shard("0/4"), std::make_pair(0, 4));
  EXPECT_EQ(parse_shard("3/4"), std::make_pair(3, 4));
  for (const char* bad : {"4/4", "5/4", "1/0", "-1/4", "a/b", "1", "1/", "/4", ""}) {
    try {
      parse_shard(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--shard"), std::string::npos) << e.what();
    }
  }
  try {
    parse_shard("4/4");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
  // Slices partition the range.
  long covered = 0;
  for (int k = 0; k < 7; ++k) {
    const Range r = shard_range(100, k, 7);
    EXPECT_EQ(r.begin, covered);
    covered = r.end;
  }
  EXPECT_EQ(covered, 100);
}

// The booleans of every configuration file (config::parse_boolean).
TEST_F(VerifyTest, BooleansTakeTheOneRule) {
  EXPECT_TRUE(config("runs: 4\ncompensation: TRUE\n").compensation);
  EXPECT_FALSE(config("runs: 4\nobserver_delayed: False\n").observer_delayed);
  for (const char* bad : {"yes", "on", "1", "\"true\""}) {
    const std::string e = error_of("runs: 4\ncompensation: " + std::string(bad) + "\n");
    EXPECT_NE(e.find("compensation: expected true or false"), std::string::npos) << bad << " -> " << e;
  }
}

TEST_F(VerifyTest, CsvRowsRoundTripExactly) {
  const VerifyConfig c = config(kBatch);
  const RunRow row = evaluate_run(c, 1);
  const std::string line = csv_line(c, row, false);
  EXPECT_EQ(csv_line(c, parse_csv_line(c, line, false), false), line);
  EXPECT_THROW(parse_csv_line(c, line + ",1", false), std::invalid_argument);
  std::string broken = line;
  broken.replace(0, broken.find(','), "x");
  EXPECT_THROW(parse_csv_line(c, broken, false), std::invalid_argument);
}

TEST_F(VerifyTest, ResultsDoNotDependOnJobsAndFourShardsMergeToOneRunBitForBit) {
  const VerifyConfig c = config(kBatch);
  const fs::path one = dir_ / "one", two = dir_ / "two", merged = dir_ / "merged";
  run_slice(c, one.string(), 0, 1, 1);
  run_slice(c, two.string(), 0, 1, 2);
  EXPECT_EQ(read(one / "runs.csv"), read(two / "runs.csv"));
  EXPECT_EQ(read(one / "search.csv"), read(two / "search.csv"));
  write_report(c, one.string());
  std::vector<std::string> shards;
  for (int k = 0; k < 4; ++k) {
    const fs::path d = dir_ / ("shard" + std::to_string(k));
    run_slice(c, d.string(), k, 4, k % 2 + 1);
    shards.push_back(d.string());
  }
  std::swap(shards[0], shards[3]);  // the order given to merge does not matter
  const VerifyConfig m = merge_shards(shards, merged.string());
  write_report(m, merged.string());
  for (const char* f : {"runs.csv", "search.csv", "report.json", "report.md", "verify.yaml", "scenario.yaml",
                        "shard.json", "worst/worst-1.yaml", "worst/worst-3.yaml", "worst/replay.sh"}) {
    ASSERT_TRUE(fs::exists(one / f)) << f;
    EXPECT_EQ(read(one / f), read(merged / f)) << f << " differs between one run and 4 merged shards";
  }
  // 12 rows + header.
  const std::string runs = read(one / "runs.csv");
  EXPECT_EQ(std::count(runs.begin(), runs.end(), '\n'), 13);
}

TEST_F(VerifyTest, MergeRejectsOtherConfigurationsMissingDuplicateAndUnfinishedShards) {
  const VerifyConfig c = config(kBatch);
  VerifyConfig other = c;
  other.seed = 43;
  const fs::path a = dir_ / "a", b = dir_ / "b", x = dir_ / "x";
  run_slice(c, a.string(), 0, 2, 1);
  run_slice(c, b.string(), 1, 2, 1);
  run_slice(other, x.string(), 1, 2, 1);
  auto error = [&](const std::vector<std::string>& dirs) -> std::string {
    try {
      merge_shards(dirs, (dir_ / "out").string());
    } catch (const config::ConfigError& e) {
      return e.what();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  std::string e = error({a.string(), x.string()});
  EXPECT_NE(e.find("different configurations"), std::string::npos) << e;
  EXPECT_NE(e.find(x.string()), std::string::npos) << e;
  e = error({a.string()});
  EXPECT_NE(e.find("shard 1 of 2 is missing"), std::string::npos) << e;
  e = error({a.string(), a.string(), b.string()});
  EXPECT_NE(e.find("given twice"), std::string::npos) << e;
  e = error({(dir_ / "nothing").string()});
  EXPECT_NE(e.find("shard.json"), std::string::npos) << e;
  // An unfinished shard: its last row cut off.
  std::string runs = read(b / "runs.csv");
  runs.erase(runs.rfind('\n', runs.size() - 2) + 1);
  std::ofstream(b / "runs.csv", std::ios::binary) << runs;
  e = error({a.string(), b.string()});
  EXPECT_NE(e.find("unfinished shard"), std::string::npos) << e;
  EXPECT_TRUE(error({a.string()}).size() > 0);
  // More shards than runs.
  EXPECT_THROW(run_slice(c, (dir_ / "many").string(), 0, 13, 1), std::invalid_argument);
}

TEST(VerifyWilson, KnownValues) {
  auto [lo, hi] = wilson_interval(0, 10);
  EXPECT_NEAR(lo, 0.0, 1e-12);
  EXPECT_NEAR(hi, 0.2775, 1e-4);
  std::tie(lo, hi) = wilson_interval(10, 10);
  EXPECT_NEAR(lo, 0.7225, 1e-4);
  EXPECT_NEAR(hi, 1.0, 1e-12);
  std::tie(lo, hi) = wilson_interval(5, 10);
  EXPECT_NEAR(lo, 0.2366, 1e-4);
  EXPECT_NEAR(hi, 0.7634, 1e-4);
  std::tie(lo, hi) = wilson_interval(0, 0);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1.0);
}

TEST_F(VerifyTest, ReportCountsMatchTheRowsAndWorstRunsAreTheLargestScores) {
  const VerifyConfig c = config(kBatch);
  run_slice(c, dir_.string() + "/r", 0, 1, 2);
  const nlohmann::json j = write_report(c, dir_.string() + "/r");
  std::vector<RunRow> rows;
  for (long i = 0; i < c.runs; ++i) rows.push_back(evaluate_run(c, i));
  long pt_held = 0, obs_held = 0, settled = 0;
  double max_score = 0.0;
  for (const RunRow& r : rows) {
    pt_held += r.pt_verdict == sim::Verdict::kHeld;
    obs_held += r.observer_verdict == sim::Verdict::kHeld;
    settled += r.settling.has_value();
    max_score = std::max(max_score, r.score);
    EXPECT_TRUE(r.has_pt);
  }
  EXPECT_EQ(j["promises"]["pt-aftsmc"]["held"].get<long>(), pt_held);
  EXPECT_EQ(j["promises"]["observer"]["held"].get<long>(), obs_held);
  EXPECT_EQ(j["settling"]["settled"].get<long>(), settled);
  long hist = 0;
  for (const auto& n : j["settling"]["histogram"]["counts"]) hist += n.get<long>();
  EXPECT_EQ(hist, settled);
  ASSERT_EQ(j["worst"].size(), 3u);
  double prev = INFINITY;
  for (const auto& w : j["worst"]) {
    const double s = w["score"].is_string() ? INFINITY : w["score"].get<double>();
    EXPECT_LE(s, prev);
    prev = s;
  }
  const double top = j["worst"][0]["score"].is_string() ? INFINITY : j["worst"][0]["score"].get<double>();
  EXPECT_GE(top, max_score);  // the search may find worse than any sample, never less
  // One envelope per varying dimension (not the fixed ones): 8 + 8 + 1 + 1 + 1.
  EXPECT_EQ(j["envelope"].size(), 19u);
  for (const auto& e : j["envelope"]) {
    long n = 0;
    for (const auto& b : e["bins"]) n += b["runs"].get<long>();
    EXPECT_EQ(n, c.runs) << e["dimension"];
  }
  // The worst runs' scenario files load and reproduce their runs' parameters.
  const sim::Scenario w1 = config::load_scenario(dir_.string() + "/r/worst/worst-1.yaml");
  EXPECT_EQ(w1.name, "short-worst-1");
}

TEST_F(VerifyTest, SearchNeverReportsLessThanItsStartAndATightActuatorLimitBreaksThePromise) {
  const VerifyConfig c = config(
      "runs: 2\nobjective: residual\nsearch: {restarts: 1, iterations: 3}\ndimensions:\n"
      "  actuator.limit_scale: {distribution: uniform, min: 0.01, max: 0.05}\n"
      "  eta.position: {distribution: uniform, min: -5, max: 5}\n"
      "actuator_limit_base: [40, 40, 60, 5, 5, 5, 2, 2]\n");
  const RunRow start = evaluate(c, sample_stream(c, restart_seed(c.seed, 0), -1), 0, restart_seed(c.seed, 0));
  const RunRow best = search_restart(c, 0);
  EXPECT_GE(best.score, start.score);
  EXPECT_GE(best.evaluations, 1);
  EXPECT_LE(best.evaluations, 4);
  EXPECT_EQ(csv_line(c, best, true), csv_line(c, search_restart(c, 0), true)) << "not deterministic";
  // At 1-5 % of a hover-sized force limit the aircraft cannot hold the reference.
  EXPECT_GT(best.saturated_steps, 0);
  EXPECT_TRUE(best.diverged || best.pt_verdict == sim::Verdict::kViolated);
}

}  // namespace
}  // namespace skyarm::verify
