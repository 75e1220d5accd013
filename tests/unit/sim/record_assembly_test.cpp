// sim::RecordAssembler (common/sim/record_assembly.h), without DDS: synthetic samples of a
// distributed run rebuilt into the simulator's records, the way the recorder and
// `skyarm export` do it.
//
//   GIVEN two controllers' statuses per step and state k+1 naming whose command it applied
//   THEN record k takes rho/surface_norm of that controller's status, and eta_d, eta_dot_d from
//        the reference segment in force at t_k;
//   GIVEN a step without truth, or without estimate
//   THEN it keeps the previous record's value and is counted as missing;
//   GIVEN a missing state THEN that step is left out and counted;
//   GIVEN the last step THEN u is its (owner's) command through the actuator limit;
//   GIVEN a new epoch THEN the recording restarts, the reference segments stay; an older
//        epoch's samples are ignored;
//   GIVEN a status naming its reference time THEN its lead over t_k is reported per step.

#include <cmath>

#include <gtest/gtest.h>

#include "common/sim/record_assembly.h"

namespace skyarm::sim {
namespace {

using dynamics::VectorN;
using Added = RecordAssembler::Added;

VectorN constant(double v) { return VectorN::Constant(v); }

StateSample state(double t, double eta, const std::string& applied, double u_applied = 0.0, bool saturated = false) {
  StateSample s;
  s.t = t;
  s.eta = constant(eta);
  s.eta_dot = constant(eta / 10);
  s.u_applied = constant(u_applied);
  s.saturated = saturated;
  s.applied_controller = applied;
  return s;
}

StatusSample status(const std::string& id, double rho, double reference_time, double t0 = 0.0) {
  StatusSample s;
  s.controller_id = id;
  s.law = "pt-aftsmc";
  s.rho = rho;
  s.surface_norm = rho * 2;
  s.t0 = t0;
  s.reference_time = reference_time;
  return s;
}

/// From t_start on: eta_d,i(t) = c + cos(2 t) (eta_dot_d,i = -2 sin(2 t)).
ReferenceSegment segment(double t_start, double c) {
  Signal::Terms terms;
  for (auto& coordinate : terms) coordinate.push_back({1.0, 2.0, 0.0, 0.0});
  return {t_start, Signal(constant(c), terms), 0};
}

Scenario limited_scenario() {
  Scenario s;
  s.plant.actuator_limit = constant(5.0);
  return s;
}

TEST(RecordAssembly, OwnerFromTheNextStateMissingPiecesKeepThePreviousValueLastCommandIsSaturated) {
  RecordAssembler a(limited_scenario(), /*lockstep=*/true);
  const double h = 1e-3;
  // The plan changes between steps 1 and 2 (a later segment); a segment's epoch does not matter.
  EXPECT_TRUE(a.add_reference(segment(0.0015, 200.0)));
  EXPECT_TRUE(a.add_reference(segment(0.0, 100.0)));
  EXPECT_FALSE(a.add_reference(segment(-1.0, 0.0)));  // not a time
  for (std::uint64_t k = 0; k < 3; ++k) {
    const double t = k * h;
    // State k: applied the command of "b" from step 1 on ("a" before).
    EXPECT_EQ(a.add_state(7, k, state(t, 1.0 + k, k <= 1 ? "a" : "b", 10.0 * k, k == 2)), Added::kUsed);
    if (k != 1) {  // no truth at 1
      EXPECT_EQ(a.add_truth(7, k, constant(0.1 * (k + 1))), Added::kUsed);
    }
    if (k != 2) {
      EXPECT_EQ(a.add_estimate(7, k, {constant(0.2 * (k + 1)), constant(0.3 * (k + 1))}), Added::kUsed);
    }
    a.add_status(7, k, status("a", 1.0 + k, t, /*t0=*/0.5));
    a.add_status(7, k, status("b", 10.0 + k, t, /*t0=*/0.7));
    a.add_command(7, k, {"a", constant(3.0)});
    a.add_command(7, k, {"b", constant(-9.0)});
  }
  const Assembly out = a.build();
  ASSERT_EQ(out.records.size(), 3u);
  EXPECT_EQ(out.law, "pt-aftsmc");
  // Step 0: state 1 applied "a" -> a's status; u, saturated from state 1.
  const StepRecord& r0 = out.records[0];
  EXPECT_DOUBLE_EQ(r0.rho, 1.0);
  EXPECT_DOUBLE_EQ(r0.surface_norm, 2.0);
  EXPECT_EQ(r0.eta_d[0], 101.0);  // 100 + cos(0)
  EXPECT_EQ(r0.eta_dot_d[3], -0.0);
  EXPECT_DOUBLE_EQ(r0.u[0], 10.0);
  EXPECT_FALSE(r0.saturated);
  EXPECT_DOUBLE_EQ(r0.delta[0], 0.1);
  EXPECT_DOUBLE_EQ(r0.delta_hat[0], 0.2);
  EXPECT_DOUBLE_EQ(r0.S[0], 0.3);
  // t0 is the first status used (a's).
  EXPECT_DOUBLE_EQ(out.t0, 0.5);
  // Step 1: state 2 applied "b" -> b's status; no truth: step 0's.
  const StepRecord& r1 = out.records[1];
  EXPECT_DOUBLE_EQ(r1.eta[0], 2.0);
  EXPECT_DOUBLE_EQ(r1.rho, 11.0);
  EXPECT_EQ(r1.eta_d[0], segment(0.0, 100.0).signal.value(h)[0]);
  EXPECT_EQ(r1.eta_dot_d[0], segment(0.0, 100.0).signal.first_derivative(h)[0]);
  EXPECT_DOUBLE_EQ(r1.delta[0], 0.1);
  EXPECT_DOUBLE_EQ(r1.delta_hat[0], 0.4);
  EXPECT_DOUBLE_EQ(r1.u[0], 20.0);
  EXPECT_TRUE(r1.saturated);
  // Step 2 (last): no next state -> the first status (a's: owner unknown), a's command through
  // the limit (3 < 5: not clipped); no estimate: step 1's.
  const StepRecord& r2 = out.records[2];
  EXPECT_DOUBLE_EQ(r2.rho, 3.0);
  EXPECT_EQ(r2.eta_d[0], segment(0.0015, 200.0).signal.value(2 * h)[0]);  // the later segment
  EXPECT_DOUBLE_EQ(r2.delta[0], 0.3);
  EXPECT_DOUBLE_EQ(r2.delta_hat[0], 0.4);
  EXPECT_DOUBLE_EQ(r2.S[0], 0.6);
  EXPECT_DOUBLE_EQ(r2.u[0], 3.0);
  EXPECT_FALSE(r2.saturated);
  EXPECT_EQ(out.missing, (std::map<std::string, std::uint64_t>{{"truth", 1}, {"estimate", 1}}));
  EXPECT_EQ(out.gaps(), 2u);
  EXPECT_EQ(out.reference_leads, (std::vector<double>{0.0, 0.0, 0.0}));
  EXPECT_EQ(a.counts().state, 3u);
  EXPECT_EQ(a.counts().truth, 2u);
  EXPECT_EQ(a.counts().estimate, 2u);
  EXPECT_EQ(a.counts().reference, 2u);
  EXPECT_EQ(a.rejected(), 1u);
  EXPECT_EQ(a.counts().controller_status, 6u);
  EXPECT_EQ(a.counts().command, 6u);
}

TEST(RecordAssembly, TheLastOwnersCommandIsClippedByTheActuatorLimit) {
  RecordAssembler a(limited_scenario(), true);
  a.add_state(0, 0, state(0.0, 1.0, "b"));
  a.add_truth(0, 0, constant(0.0));
  a.add_estimate(0, 0, {constant(0.0), constant(0.0)});
  a.add_reference(segment(0.0, 1.0));
  a.add_status(0, 0, status("b", 4.0, 0.0));
  a.add_command(0, 0, {"b", constant(-9.0)});
  const Assembly out = a.build();
  ASSERT_EQ(out.records.size(), 1u);
  EXPECT_DOUBLE_EQ(out.records[0].u[0], -5.0);
  EXPECT_TRUE(out.records[0].saturated);
  EXPECT_TRUE(out.missing.empty());
}

TEST(RecordAssembly, AMissingStateLeavesTheStepOutAndMissingStatusOrCommandIsCounted) {
  RecordAssembler a(Scenario(), true);
  a.add_state(1, 0, state(0.0, 1.0, ""));
  a.add_state(1, 2, state(0.002, 3.0, ""));  // no state 1
  a.add_status(1, 0, status("c", 1.0, 0.0));  // no reference segment ever arrived
  a.add_command(1, 0, {"c", constant(1.0)});
  a.count_rejected(3);                      // a rejected state 3: the step exists, no state
  const Assembly out = a.build();
  ASSERT_EQ(out.records.size(), 2u);
  EXPECT_DOUBLE_EQ(out.records[1].t, 0.002);
  // Step 2 has no status: rho of step 0 carried over.
  EXPECT_DOUBLE_EQ(out.records[1].rho, 1.0);
  EXPECT_EQ(out.missing.at("state"), 2u);             // steps 1 and 3
  EXPECT_EQ(out.missing.at("reference"), 2u);            // steps 0 and 2
  EXPECT_EQ(out.missing.at("controller_status"), 1u);
  EXPECT_EQ(out.missing.at("command"), 1u);            // step 2: last, no command
  EXPECT_EQ(out.missing.at("truth"), 2u);
  EXPECT_EQ(out.missing.at("estimate"), 2u);
  EXPECT_EQ(a.rejected(), 1u);
  EXPECT_TRUE(a.has_status());
  EXPECT_EQ(a.states(), 2u);
}

TEST(RecordAssembly, ANewEpochRestartsTheRecordingAndOlderSamplesAreIgnored) {
  RecordAssembler a(Scenario(), true);
  a.add_reference(segment(0.0, 1.0));
  EXPECT_EQ(a.add_state(3, 0, state(0.0, 1.0, "")), Added::kUsed);
  EXPECT_EQ(a.add_state(3, 1, state(0.001, 2.0, "")), Added::kUsed);
  EXPECT_EQ(a.add_state(4, 0, state(5.0, 9.0, "")), Added::kRestarted);
  EXPECT_EQ(a.add_status(3, 0, status("a", 1.0, 0)), Added::kOldEpoch);
  EXPECT_EQ(a.restarts(), 1u);
  EXPECT_EQ(a.epoch(), 4u);
  EXPECT_FALSE(a.has_status());
  const Assembly out = a.build();
  ASSERT_EQ(out.records.size(), 1u);
  EXPECT_DOUBLE_EQ(out.records[0].t, 5.0);
  EXPECT_DOUBLE_EQ(out.records[0].eta[0], 9.0);
  EXPECT_EQ(out.records[0].eta_d[0], segment(0.0, 1.0).signal.value(5.0)[0]);  // the segment stayed
  EXPECT_TRUE(out.law.empty());
}

TEST(RecordAssembly, EtaDIsTheSegmentAtTkAndTheControllersReferenceLeadIsReported) {
  const Scenario s;
  RecordAssembler a(s, /*lockstep=*/false);
  a.add_reference({0.0, s.reference, 0});
  a.add_state(0, 0, state(0.25, 1.0, "a"));
  a.add_status(0, 0, status("a", 1.0, 0.253));  // the controller evaluated eta_d 3 ms later
  a.add_state(0, 1, state(0.251, 1.0, "a"));
  a.add_status(0, 1, status("a", 1.0, std::nan("")));  // its law did not run: no lead
  const Assembly out = a.build();
  ASSERT_EQ(out.records.size(), 2u);
  const VectorN expected = s.reference.value(0.25);
  for (int i = 0; i < dynamics::kDof; ++i) {
    EXPECT_EQ(out.records[0].eta_d[i], expected[i]);
    EXPECT_EQ(out.records[0].eta_dot_d[i], s.reference.first_derivative(0.25)[i]);
  }
  ASSERT_EQ(out.reference_leads.size(), 1u);
  EXPECT_NEAR(out.reference_leads[0], 0.003, 1e-12);
}

}  // namespace
}  // namespace skyarm::sim
