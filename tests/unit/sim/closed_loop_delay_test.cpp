// The in-process closed loop with input delays and latency compensation
// (common/sim/closed_loop.h LoopDelays; docs/algorithm.md §6, §8).
//
// GIVEN the paper's §5 scenario
// WHEN the controller sees the state d_s periods late and/or its command acts d_c periods late
// THEN zero delay is the paper's loop bit for bit (with compensation on too), the delayed
//      schedule is exactly the documented one (an independent re-implementation drives the same
//      pieces), a 5 ms + 5 ms delay breaks PT-AFTSMC's Tc2 + Tc3 promise, a 10 ms + 10 ms delay
//      diverges, and compensation restores the promise at both.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/sim/closed_loop.h"
#include "common/sim/metrics.h"

namespace skyarm::sim {
namespace {

using control::Law;

bool same_bits(const VectorN& a, const VectorN& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * kDof) == 0; }

void expect_records_identical(const std::vector<StepRecord>& a, const std::vector<StepRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_TRUE(same_bits(a[k].eta, b[k].eta)) << "eta differs at k = " << k;
    ASSERT_TRUE(same_bits(a[k].eta_dot, b[k].eta_dot)) << "eta_dot differs at k = " << k;
    ASSERT_TRUE(same_bits(a[k].u, b[k].u)) << "u differs at k = " << k;
    ASSERT_TRUE(same_bits(a[k].delta_hat, b[k].delta_hat)) << "delta_hat differs at k = " << k;
    ASSERT_TRUE(same_bits(a[k].eta_d, b[k].eta_d)) << "eta_d differs at k = " << k;
    ASSERT_EQ(std::memcmp(&a[k].rho, &b[k].rho, sizeof(double)), 0) << "rho differs at k = " << k;
    ASSERT_EQ(std::memcmp(&a[k].surface_norm, &b[k].surface_norm, sizeof(double)), 0) << k;
  }
}

/// Worst max_i |w_i| at or after Tc2 + Tc3 (infinity if any record after it is non-finite).
double residual_after_tc23(const std::vector<StepRecord>& records, const Scenario& s) {
  const double deadline = s.controller.Tc2 + s.controller.Tc3;
  double worst = 0.0;
  for (const StepRecord& r : records) {
    if (r.t + 1e-12 < deadline) continue;
    const double w = (r.eta - r.eta_d).cwiseAbs().maxCoeff();
    if (!std::isfinite(w)) return INFINITY;
    worst = std::max(worst, w);
  }
  return worst;
}

Scenario short_paper(double duration) {
  Scenario s = paper_scenario();
  s.duration = duration;
  return s;
}

TEST(ClosedLoopDelay, ZeroDelayIsBitIdenticalToThePaperLoop) {
  const Scenario s = short_paper(2.0);
  const RunResult plain = simulate(s, Law::kPtAftsmc);
  const RunResult zero = simulate(s, Law::kPtAftsmc, LoopDelays{});
  expect_records_identical(plain.records, zero.records);
  // Compensation on a fresh loop takes the delayed code path (any() is true) and must still be
  // the paper's law exactly: n = 0, reference offset 0.
  LoopDelays comp;
  comp.compensation = true;
  ASSERT_TRUE(comp.any());
  const RunResult compensated = simulate(s, Law::kPtAftsmc, comp);
  expect_records_identical(plain.records, compensated.records);
  // Same for the other laws.
  for (Law law : {Law::kFtsmc, Law::kAftsmc}) {
    expect_records_identical(simulate(s, law).records, simulate(s, law, comp).records);
  }
}

/// The documented schedule, written out independently on the same pieces: the loop under test
/// must match it bit for bit.
TEST(ClosedLoopDelay, DelayedScheduleIsTheDocumentedOne) {
  const Scenario s = short_paper(0.5);
  for (const bool observer_delayed : {true, false}) {
    LoopDelays d;
    d.state_steps = 3;
    d.command_steps = 2;
    d.observer_delayed = observer_delayed;
    ClosedLoop loop(s, Law::kPtAftsmc, d);
    const std::vector<StepRecord> got = loop.run();

    ClosedLoop ref(s, Law::kPtAftsmc);  // its pieces, driven by hand
    const double h = s.control_period;
    struct Seen { VectorN eta, eta_dot, delta_hat, S; };
    std::vector<Seen> seen;
    std::deque<VectorN> in_flight(2, VectorN::Zero());  // u = 0 over the first d_c periods
    for (long k = 0; k <= ref.num_periods(); ++k) {
      const double t = ref.time_of(k);
      const dynamics::PlantState st = ref.plant().state();
      const VectorN acc = ref.plant().measured_acceleration();
      const VectorN u_prev = ref.plant().last_applied_command();
      const control::ObserverOutput est = ref.observer().step(st.eta, st.eta_dot, acc, u_prev, h);
      seen.push_back({st.eta, st.eta_dot, est.delta_hat, est.S});
      const Seen& old = seen[static_cast<std::size_t>(std::max(0L, k - 3))];
      control::ControlInputs in;
      in.eta = old.eta;
      in.eta_dot = old.eta_dot;
      in.eta_d = ref.reference().value(t);
      in.eta_dot_d = ref.reference().first_derivative(t);
      in.eta_ddot_d = ref.reference().second_derivative(t);
      in.delta_hat = observer_delayed ? old.delta_hat : est.delta_hat;
      in.S = observer_delayed ? old.S : est.S;
      const control::ControlOutput out = ref.controller().step(in, h);
      in_flight.push_back(out.u);
      const VectorN u_act = in_flight.front();
      in_flight.pop_front();
      const StepRecord& g = got[static_cast<std::size_t>(k)];
      ASSERT_TRUE(same_bits(g.eta, st.eta)) << "k = " << k;
      ASSERT_TRUE(same_bits(g.delta_hat, est.delta_hat)) << "k = " << k;
      ASSERT_TRUE(same_bits(g.u, ref.plant().saturate(u_act))) << "k = " << k;
      if (k < 2) {
        ASSERT_TRUE(g.u.isZero()) << "no command has arrived yet at k = " << k;
      }
      if (k < ref.num_periods()) ref.plant().step(u_act, h);
    }
  }
}

TEST(ClosedLoopDelay, StepsOfAndValidation) {
  EXPECT_EQ(LoopDelays::steps_of(0.0, 1e-3, "x"), 0);
  EXPECT_EQ(LoopDelays::steps_of(5e-3, 1e-3, "x"), 5);
  EXPECT_EQ(LoopDelays::steps_of(0.1, 1e-3, "x"), 100);
  EXPECT_THROW(LoopDelays::steps_of(0.5e-3, 1e-3, "--delay-state"), std::invalid_argument);
  EXPECT_THROW(LoopDelays::steps_of(-1e-3, 1e-3, "x"), std::invalid_argument);
  EXPECT_THROW(LoopDelays::steps_of(NAN, 1e-3, "x"), std::invalid_argument);
  EXPECT_THROW(LoopDelays::steps_of(1e3, 1e-3, "x"), std::invalid_argument);
  try {
    LoopDelays::steps_of(0.5e-3, 1e-3, "--delay-state");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--delay-state"), std::string::npos) << e.what();
  }
  LoopDelays bad;
  bad.command_steps = -1;
  EXPECT_THROW(ClosedLoop(paper_scenario(), Law::kPtAftsmc, bad), std::invalid_argument);
  bad = LoopDelays{};
  bad.compensation_substeps = 0;
  EXPECT_THROW(ClosedLoop(paper_scenario(), Law::kPtAftsmc, bad), std::invalid_argument);
}

// The numbers (paper scenario, 12 s, PT-AFTSMC, band 1e-2), measured when this was written:
//   no delay                        residual after Tc2+Tc3 = 2.4e-7   held
//   5 ms state + 5 ms command       1.0e-1 (x10 the band)             broken
//      with compensation            7.9e-5                            held
//   10 ms + 10 ms                   diverges (non-finite)
//      with compensation            2.6e-4                            held
TEST(ClosedLoopDelay, DelayBreaksThePromiseAndCompensationRestoresIt) {
  const Scenario s = short_paper(12.0);
  const double band = s.metrics.tracking_band;
  const double base = residual_after_tc23(simulate(s, Law::kPtAftsmc).records, s);
  EXPECT_LT(base, 1e-5);

  for (const int d : {5, 10}) {
    LoopDelays plain;
    plain.state_steps = d;
    plain.command_steps = d;
    LoopDelays comp = plain;
    comp.compensation = true;
    const double r_plain = residual_after_tc23(simulate(s, Law::kPtAftsmc, plain).records, s);
    const double r_comp = residual_after_tc23(simulate(s, Law::kPtAftsmc, comp).records, s);
    std::printf("delay %d ms + %d ms: residual after Tc2+Tc3 %.3e without compensation, %.3e with\n",
                d, d, r_plain, r_comp);
    RecordProperty("residual_plain_" + std::to_string(d) + "ms", std::to_string(r_plain));
    RecordProperty("residual_compensated_" + std::to_string(d) + "ms", std::to_string(r_comp));
    EXPECT_GT(r_plain, band) << "the paper's law should break its promise at " << d << " ms + " << d << " ms";
    if (d == 10) {
      EXPECT_FALSE(std::isfinite(r_plain)) << "expected divergence at 10 ms + 10 ms";
    }
    EXPECT_LT(r_comp, 0.1 * band) << "compensation should restore the promise at " << d << " ms";
  }
}

TEST(ClosedLoopDelay, ResidualGrowsWithAStateDelayAlone) {
  // A 1 ms or 2 ms state delay alone: the error grows with the delay (roughly speed x age
  // through the reaching terms), the estimate is fresh.
  const Scenario s = short_paper(11.0);
  double previous = residual_after_tc23(simulate(s, Law::kPtAftsmc).records, s);
  for (const int d : {1, 2}) {
    LoopDelays ld;
    ld.state_steps = d;
    ld.observer_delayed = false;
    const double r = residual_after_tc23(simulate(s, Law::kPtAftsmc, ld).records, s);
    std::printf("state delay %d ms: residual %.3e\n", d, r);
    EXPECT_GT(r, previous);
    previous = r;
  }
}

}  // namespace
}  // namespace skyarm::sim
