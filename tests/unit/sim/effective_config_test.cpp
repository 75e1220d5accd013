// The effective configuration every process publishes: flat keys from the scenario, a fingerprint
// that changes with any key, and the keys two configurations differ on
// (common/config/effective_config.h).
#include "common/config/effective_config.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario.h"

namespace skyarm::config {
namespace {

std::map<std::string, std::string> as_map(const EffectiveConfig& c) {
  return {c.entries().begin(), c.entries().end()};
}

TEST(EffectiveConfig, HoldsEveryScenarioKeyFlatWithTheModeAndNotTheName) {
  const EffectiveConfig c = EffectiveConfig::of(sim::paper_scenario(), "realtime");
  const auto m = as_map(c);
  EXPECT_EQ(m.at("mode"), "realtime");
  EXPECT_EQ(m.at("control_period"), "0.001");
  EXPECT_EQ(m.at("duration"), "20");
  EXPECT_EQ(m.at("observer.Tc1"), "8");
  EXPECT_EQ(m.at("controller.Tc2"), "8");
  EXPECT_EQ(m.at("model.link_inertia[1][2]"), "0.001");
  EXPECT_EQ(m.at("disturbance[4].terms[1].amplitude"), "0.2");
  EXPECT_EQ(m.at("reference[2]"), "25");
  EXPECT_EQ(m.at("plant.actuator_limit"), "none");
  EXPECT_EQ(m.count("scenario"), 0u);
  // Every entry of the scenario's emitted YAML: nothing dropped by flattening.
  EXPECT_GT(c.entries().size(), 100u);
}

TEST(EffectiveConfig, TextRoundTripsAndTheFingerprintFollowsEveryKey) {
  const EffectiveConfig a = EffectiveConfig::of(sim::paper_scenario(), "realtime");
  const EffectiveConfig back = EffectiveConfig::parse(a.text());
  EXPECT_EQ(back.entries(), a.entries());
  EXPECT_EQ(back.fingerprint(), a.fingerprint());
  EXPECT_EQ(a.fingerprint_hex().size(), 16u);

  // Same scenario under another name: same fingerprint (the name is a label).
  sim::Scenario renamed = sim::paper_scenario();
  renamed.name = "copy";
  EXPECT_EQ(EffectiveConfig::of(renamed, "realtime").fingerprint(), a.fingerprint());

  // Any key changes it: one per section, and the mode.
  std::set<std::uint64_t> prints{a.fingerprint()};
  auto changed = [&](auto mutate, const std::string& mode = "realtime") {
    sim::Scenario s = sim::paper_scenario();
    mutate(s);
    return EffectiveConfig::of(s, mode).fingerprint();
  };
  prints.insert(changed([](sim::Scenario&) {}, "lockstep"));
  prints.insert(changed([](sim::Scenario& s) { s.control_period = 2e-3; }));
  prints.insert(changed([](sim::Scenario& s) { s.controller.Tc2 += 1; }));
  prints.insert(changed([](sim::Scenario& s) { s.observer.Tc1 += 1; }));
  prints.insert(changed([](sim::Scenario& s) { s.model.link_mass[1] = 0.6; }));
  prints.insert(changed([](sim::Scenario& s) { s.plant.substeps = 8; }));
  prints.insert(changed([](sim::Scenario& s) { s.controller.adaptive.rho0 *= 1.0 + 1e-15; }));
  EXPECT_EQ(prints.size(), 8u) << "a change of one key left the fingerprint as it was";
}

TEST(EffectiveConfig, DifferencesNameEveryDifferingKeyWithBothValues) {
  sim::Scenario s = sim::paper_scenario();
  const EffectiveConfig ours = EffectiveConfig::of(s, "realtime");
  s.control_period = 2e-3;
  s.controller.Tc2 = 3;
  const EffectiveConfig theirs = EffectiveConfig::of(s, "realtime");
  const auto d = differences(ours, theirs);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].key, "control_period");
  EXPECT_EQ(d[0].ours, "0.001");
  EXPECT_EQ(d[0].theirs, "0.002");
  EXPECT_EQ(d[1].key, "controller.Tc2");
  EXPECT_EQ(d[1].theirs, "3");
  EXPECT_EQ(describe(d), "control_period = 0.002 (here 0.001), controller.Tc2 = 3 (here " + d[1].ours + ")");
  EXPECT_TRUE(differences(ours, ours).empty());

  // A key only one side has (another build, another number of joints).
  using Entries = std::vector<EffectiveConfig::Entry>;
  const EffectiveConfig short_one(Entries{{"mode", "realtime"}, {"extra", "1"}});
  const auto d2 = differences(short_one, EffectiveConfig(Entries{{"mode", "lockstep"}, {"other", "2"}}));
  ASSERT_EQ(d2.size(), 3u);
  EXPECT_EQ(d2[1].key, "extra");
  EXPECT_EQ(d2[1].theirs, "(absent)");
  EXPECT_EQ(d2[2].key, "other");
  EXPECT_EQ(d2[2].ours, "(absent)");

  std::vector<KeyDifference> many(9, KeyDifference{"k", "1", "2"});
  EXPECT_NE(describe(many, 2).find("and 7 more"), std::string::npos);
}

TEST(EffectiveConfig, BadTextIsRejectedNamingTheLine) {
  EXPECT_THROW(EffectiveConfig::parse("mode=realtime\nno equals sign\n"), std::invalid_argument);
  EXPECT_THROW(EffectiveConfig::parse("=value\n"), std::invalid_argument);
  EXPECT_THROW(EffectiveConfig::parse("a=1\na=2\n"), std::invalid_argument);
  try {
    EffectiveConfig::parse("a=1\nbroken\n");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(EffectiveConfig::parse("").entries().empty());
  using Entries = std::vector<EffectiveConfig::Entry>;
  EXPECT_THROW(EffectiveConfig(Entries{{"a=b", "1"}}), std::invalid_argument);
  EXPECT_THROW(EffectiveConfig(Entries{{"a", "1\n2"}}), std::invalid_argument);
}

}  // namespace
}  // namespace skyarm::config
