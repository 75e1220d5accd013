/// @file
/// `skyarm topic echo`'s text form (tools/skyarm/message_text.h): every SkyArm type prints as
/// YAML with its fields, kNoInput as null, enums by name, non-finite numbers as YAML's .nan /
/// .inf, strings quoted and escaped. Label: unit.

#include "tools/skyarm/message_text.h"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

namespace skyarm::tools {
namespace {

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

msg::SampleHeader header() {
  msg::SampleHeader h;
  h.seq(42);
  h.epoch(3);
  h.sim_time(0.042);
  h.publish_time_ns(1'000'000'000'123'456'789LL);
  h.source_id("plant");
  h.state_seq(41);
  h.reference_seq(msg::kNoInput);
  h.estimate_seq(msg::kNoInput);
  h.command_seq(msg::kNoInput);
  return h;
}

TEST(MessageText, HeaderShowsSequenceTimesSourceAndInputs) {
  msg::PlantTruth m;
  m.header(header());
  m.delta({0.5, -1.25});
  const std::string t = to_text(m);
  EXPECT_TRUE(has(t, "header:\n  seq: 42\n  epoch: 3\n  sim_time: 0.042\n")) << t;
  EXPECT_TRUE(has(t, "publish_time_ns: 1000000000123456789  # 2001-09-09T01:46:40.123456789Z")) << t;
  EXPECT_TRUE(has(t, "source_id: \"plant\"")) << t;
  EXPECT_TRUE(has(t, "inputs: {state_seq: 41, reference_seq: null, estimate_seq: null, command_seq: null}")) << t;
  EXPECT_TRUE(has(t, "delta: [0.5, -1.25]\n")) << t;
}

TEST(MessageText, EveryTypePrintsItsFields) {
  msg::PlantState state;
  state.eta({1, 2});
  state.eta_dot({3});
  state.applied_command_seq(msg::kNoInput);
  state.applied_controller("controller/pt-aftsmc");
  state.saturated(true);
  const std::string s = to_text(state);
  for (const char* key : {"eta: [1, 2]", "eta_dot: [3]", "eta_ddot: []", "u_applied: []",
                          "applied_command_seq: null", "applied_controller: \"controller/pt-aftsmc\"",
                          "applied_command_age: 0", "saturated: true"}) {
    EXPECT_TRUE(has(s, key)) << key << "\n" << s;
  }
  msg::PlantStatus status;
  status.mode(msg::PLANT_SAFE);
  status.loop_latency_p99(0.00125);
  EXPECT_TRUE(has(to_text(status), "mode: PLANT_SAFE")) << to_text(status);
  EXPECT_TRUE(has(to_text(status), "loop_latency_p99: 0.00125")) << to_text(status);
  msg::ReferenceSegment ref;
  ref.t_start(2.5);
  ref.constant({25});
  EXPECT_TRUE(has(to_text(ref), "t_start: 2.5\nconstant: [25]\nterms: []")) << to_text(ref);
  msg::ReferenceTerm term;
  term.coordinate(1);
  term.amplitude(20);
  term.omega(1);
  term.phase(-1.5);
  ref.terms().push_back(term);
  EXPECT_TRUE(has(to_text(ref), "terms:\n  - {coordinate: 1, amplitude: 20, omega: 1, phase: -1.5, decay: 0}\n"))
      << to_text(ref);
  msg::DisturbanceEstimate est;
  est.s({0.25});
  EXPECT_TRUE(has(to_text(est), "delta_hat: []\ns: [0.25]"));
  msg::ObserverStatus obs;
  obs.tc1(8);
  obs.mode("measured");
  EXPECT_TRUE(has(to_text(obs), "tc1: 8") && has(to_text(obs), "mode: \"measured\""));
  msg::ControlCommand cmd;
  cmd.u({1e-12, 123456789.0});
  cmd.law("pt-aftsmc");
  EXPECT_TRUE(has(to_text(cmd), "u: [1e-12, 123456789]")) << to_text(cmd);
  EXPECT_TRUE(has(to_text(cmd), "law: \"pt-aftsmc\""));
  msg::ControllerStatus cs;
  cs.strength(-5);
  cs.active(false);
  cs.tc3(2);
  EXPECT_TRUE(has(to_text(cs), "strength: -5") && has(to_text(cs), "active: false") &&
              has(to_text(cs), "tc3: 2"))
      << to_text(cs);
  msg::SimControl sc;
  sc.command(msg::SIM_SHUTDOWN);
  sc.new_epoch(7);
  EXPECT_TRUE(has(to_text(sc), "command: SIM_SHUTDOWN\nnew_epoch: 7"));
}

TEST(MessageText, BadValuesAreShownNotHidden) {
  msg::ControlCommand cmd;
  cmd.u({std::nan(""), std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()});
  cmd.controller_id(std::string("a\"b\\c\x01"));
  const std::string t = to_text(cmd);
  EXPECT_TRUE(has(t, "u: [.nan, .inf, -.inf]")) << t;
  EXPECT_TRUE(has(t, "controller_id: \"a\\\"b\\\\c\\x01\"")) << t;
  msg::PlantStatus status;
  status.mode(static_cast<msg::PlantMode>(9));
  EXPECT_TRUE(has(to_text(status), "mode: UNKNOWN(9)"));
}

}  // namespace
}  // namespace skyarm::tools
