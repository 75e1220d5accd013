// The in-process closed loop against the paper's promises (docs/algorithm.md §3, §4, §6, §7).
//
// GIVEN the paper's §5 scenario (or a variation of its initial state)
// WHEN the loop runs on the §6 schedule
// THEN the observer's TRUE error ||delta - delta_hat|| is within the band for all t >= t0 + Tc1,
//      and PT-AFTSMC's tracking error max_i |w_i| is within the band for all t >= t0 + Tc2 + Tc3.
//
// Each TEST does its own runs (CTest runs every case in its own process, so a shared fixture
// would not be shared); the settling times are printed and recorded as test properties.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/scenario_loader.h"
#include "common/control/functions.h"
#include "common/sim/closed_loop.h"
#include "common/sim/metrics.h"

namespace skyarm::sim {
namespace {

using control::Law;

std::string fmt(const std::optional<double>& t) {
  if (!t) return "not settled";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f s", *t);
  return buf;
}

void record(const std::string& key, const std::optional<double>& t) {
  ::testing::Test::RecordProperty(key, fmt(t));
}

void print(const std::string& label, const RunMetrics& m) {
  std::printf("[%s] %s: tracking settles %s, observer error settles %s (||S|| %s), "
              "observer worst after %.1f s = %.3e",
              label.c_str(), control::to_string(m.law), fmt(m.tracking_settling_time).c_str(),
              fmt(m.observer_error_settling_time).c_str(), fmt(m.observer_S_settling_time).c_str(),
              m.observer_guarantee.deadline, m.observer_guarantee.worst_after_deadline);
  if (m.pt_guarantee) {
    std::printf(", tracking worst after %.1f s = %.3e", m.pt_guarantee->deadline,
                m.pt_guarantee->worst_after_deadline);
  }
  if (m.aftsmc_settling_bound) std::printf(", Thm-2 bound %.3f s", *m.aftsmc_settling_bound);
  std::printf("\n");
}

TEST(ClosedLoopPaper, AllLawsObserverHeldAndPtAftsmcTrackingHeldByTc2PlusTc3) {
  const Scenario s = paper_scenario();
  for (Law law : {Law::kFtsmc, Law::kAftsmc, Law::kPtAftsmc}) {
    const RunResult run = simulate(s, law);
    ASSERT_EQ(run.records.size(), 20001u);
    const RunMetrics m = compute_metrics(run.records, s, law);
    print("paper", m);
    record(std::string(control::to_string(law)) + "_tracking_settling_s", m.tracking_settling_time);
    // Theorem 1's assumption holds in the paper's scenario: ||d delta/dt|| <= sigma.
    EXPECT_LE(m.max_disturbance_rate, s.observer.sigma);
    EXPECT_EQ(m.observer_guarantee.verdict, Verdict::kHeld)
        << control::to_string(law) << ": worst " << m.observer_guarantee.worst_after_deadline;
    if (law == Law::kPtAftsmc) {
      ASSERT_TRUE(m.pt_guarantee.has_value());
      EXPECT_EQ(m.pt_guarantee->verdict, Verdict::kHeld)
          << "worst " << m.pt_guarantee->worst_after_deadline;
      ASSERT_TRUE(m.tracking_settling_time.has_value());
      EXPECT_LE(*m.tracking_settling_time, s.controller.Tc2 + s.controller.Tc3);
    }
    // Paper mode: the recorded true total disturbance is the injected one.
    double worst = 0.0;
    for (const StepRecord& r : run.records) {
      worst = std::max(worst, (r.delta - s.disturbance.value(r.t)).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-9) << "delta_k != delta_inj(t_k) in paper mode";
  }
}

TEST(ClosedLoopPaper, FtsmcAndAftsmcConvergeGivenTime) {
  // Theorem 2's bound is finite but depends on the initial state (about 39 s from the paper's
  // start, where x and z begin 20 m and 25 m off); run 60 s and report when they settle.
  Scenario s = paper_scenario();
  s.duration = 60.0;
  for (Law law : {Law::kFtsmc, Law::kAftsmc}) {
    const RunResult run = simulate(s, law);
    const RunMetrics m = compute_metrics(run.records, s, law);
    print("paper-60s", m);
    record(std::string(control::to_string(law)) + "_60s_tracking_settling_s", m.tracking_settling_time);
    ASSERT_TRUE(m.aftsmc_settling_bound.has_value());
    ASSERT_TRUE(m.tracking_settling_time.has_value()) << control::to_string(law) << " did not settle";
    EXPECT_LT(m.final_tracking_error, s.metrics.tracking_band);
    EXPECT_EQ(m.observer_guarantee.verdict, Verdict::kHeld);
  }
}

TEST(ClosedLoopPaper, ObserverTrueErrorWithinBandByTc1InBothModesFromSeveralEstimates) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  std::vector<VectorN> estimates{VectorN::Zero(), VectorN::Constant(5.0), VectorN::Constant(-8.0)};
  VectorN random;
  for (int i = 0; i < kDof; ++i) random[i] = uniform(rng);
  estimates.push_back(random);
  for (control::ObserverMode mode :
       {control::ObserverMode::kMeasuredAcceleration, control::ObserverMode::kDifferentiation}) {
    for (const VectorN& delta_hat0 : estimates) {
      Scenario s = paper_scenario();
      s.duration = 12.0;
      s.observer.mode = mode;
      s.initial.delta_hat = delta_hat0;
      const RunResult run = simulate(s, Law::kPtAftsmc);
      const RunMetrics m = compute_metrics(run.records, s, Law::kPtAftsmc);
      const std::string label =
          std::string(mode == control::ObserverMode::kDifferentiation ? "diff" : "meas") +
          " delta_hat0[0]=" + std::to_string(delta_hat0[0]);
      print(label, m);
      EXPECT_EQ(m.observer_guarantee.verdict, Verdict::kHeld)
          << label << ": worst ||delta - delta_hat|| after Tc1 = "
          << m.observer_guarantee.worst_after_deadline;
      EXPECT_EQ(m.pt_guarantee->verdict, Verdict::kHeld)
          << label << ": worst tracking after Tc2+Tc3 = " << m.pt_guarantee->worst_after_deadline;
    }
  }
}

TEST(ClosedLoopPaper, PtAftsmcTrackingWithinBandByTc2PlusTc3From20RandomInitialStates) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> position(-50.0, 50.0), angle(-1.0, 1.0), rate(-5.0, 5.0);
  int held = 0;
  const int kRuns = 20;
  for (int run_index = 0; run_index < kRuns; ++run_index) {
    Scenario s = paper_scenario();
    s.duration = 14.0;  // the promise is checked on [Tc2 + Tc3, 14 s] = [10 s, 14 s]
    for (int i = 0; i < kDof; ++i) {
      s.initial.eta[i] = i < 3 ? position(rng) : angle(rng);
      s.initial.eta_dot[i] = rate(rng);
    }
    const RunResult run = simulate(s, Law::kPtAftsmc);
    const RunMetrics m = compute_metrics(run.records, s, Law::kPtAftsmc);
    print("random #" + std::to_string(run_index), m);
    ASSERT_TRUE(m.pt_guarantee.has_value());
    EXPECT_EQ(m.pt_guarantee->verdict, Verdict::kHeld)
        << "initial eta " << s.initial.eta.transpose() << " eta_dot " << s.initial.eta_dot.transpose()
        << ": worst max|w| after " << m.pt_guarantee->deadline << " s = "
        << m.pt_guarantee->worst_after_deadline << ", settles at " << fmt(m.tracking_settling_time);
    EXPECT_EQ(m.observer_guarantee.verdict, Verdict::kHeld)
        << "worst observer error after Tc1 = " << m.observer_guarantee.worst_after_deadline;
    held += m.pt_guarantee->verdict == Verdict::kHeld;
  }
  RecordProperty("pt_aftsmc_random_held", std::to_string(held) + "/" + std::to_string(kRuns));
}

TEST(ClosedLoopPaper, SetpointScenarioPtAftsmcHolds) {
  const Scenario s =
      config::load_scenario(std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/setpoint.yaml");
  Scenario shorter = s;
  shorter.duration = 12.0;
  const RunResult run = simulate(shorter, Law::kPtAftsmc);
  const RunMetrics m = compute_metrics(run.records, shorter, Law::kPtAftsmc);
  print("setpoint", m);
  EXPECT_EQ(m.pt_guarantee->verdict, Verdict::kHeld) << m.pt_guarantee->worst_after_deadline;
  EXPECT_EQ(m.observer_guarantee.verdict, Verdict::kHeld) << m.observer_guarantee.worst_after_deadline;
}

TEST(ClosedLoopPaper, ModelErrorScenarioRunsAndIsReported) {
  // Under model error the observer's sigma bound is not assured (Scenario::warnings says so);
  // this reports what happens and checks the run stays finite and the record is consistent.
  const Scenario s =
      config::load_scenario(std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/model_error.yaml");
  EXPECT_FALSE(s.warnings().empty());
  for (Law law : {Law::kPtAftsmc}) {
    const RunResult run = simulate(s, law);
    const RunMetrics m = compute_metrics(run.records, s, law);
    print("model_error", m);
    std::printf("[model_error] measured max ||d delta/dt|| = %.3g vs sigma = %.3g; observer %s\n",
                m.max_disturbance_rate, s.observer.sigma, to_string(m.observer_guarantee.verdict));
    // Theorem 1 promises nothing when ||d delta/dt|| > sigma; if the observer guarantee is
    // violated here, it must be because that assumption failed.
    if (m.observer_guarantee.verdict == Verdict::kViolated) {
      EXPECT_GT(m.max_disturbance_rate, s.observer.sigma);
    }
    record("model_error_pt_tracking_settling_s", m.tracking_settling_time);
    for (const StepRecord& r : run.records) {
      ASSERT_TRUE(r.eta.allFinite() && r.u.allFinite() && r.delta_hat.allFinite()) << "t = " << r.t;
    }
    // In measured-acceleration mode S_k is delta_k - delta_hat_k by construction.
    for (const StepRecord& r : run.records) {
      ASSERT_LT((r.S - (r.delta - r.delta_hat)).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + r.delta.norm()))
          << "t = " << r.t;
    }
  }
}

TEST(ClosedLoopPaper, ModelErrorObserverHoldsOnceSigmaCoversTheMeasuredDisturbanceRate) {
  // model_error.yaml's total disturbance changes at ~5-7 per s after Tc1 (above the paper's
  // sigma = 2); with sigma = 8 Theorem 1's assumption holds there again and so must the promise.
  Scenario s =
      config::load_scenario(std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/model_error.yaml");
  s.duration = 12.0;
  s.observer.sigma = 8.0;
  const RunResult run = simulate(s, Law::kPtAftsmc);
  const RunMetrics m = compute_metrics(run.records, s, Law::kPtAftsmc);
  print("model_error sigma=8", m);
  EXPECT_EQ(m.observer_guarantee.verdict, Verdict::kHeld) << m.observer_guarantee.worst_after_deadline;
  EXPECT_EQ(m.pt_guarantee->verdict, Verdict::kHeld) << m.pt_guarantee->worst_after_deadline;
}

bool bitwise_equal(const VectorN& a, const VectorN& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * kDof) == 0;
}

bool bitwise_equal(const StepRecord& a, const StepRecord& b) {
  return std::memcmp(&a.t, &b.t, sizeof(double)) == 0 && bitwise_equal(a.eta, b.eta) &&
         bitwise_equal(a.eta_dot, b.eta_dot) && bitwise_equal(a.eta_d, b.eta_d) &&
         bitwise_equal(a.eta_dot_d, b.eta_dot_d) && bitwise_equal(a.delta, b.delta) &&
         bitwise_equal(a.delta_hat, b.delta_hat) && bitwise_equal(a.S, b.S) &&
         bitwise_equal(a.u, b.u) && std::memcmp(&a.rho, &b.rho, sizeof(double)) == 0 &&
         std::memcmp(&a.surface_norm, &b.surface_norm, sizeof(double)) == 0 &&
         a.saturated == b.saturated;
}

TEST(ClosedLoopDeterminism, IdenticalInputsGiveBitIdenticalTrajectories) {
  Scenario s = paper_scenario();
  s.duration = 4.0;
  s.initial.eta << 3, -2, 1, 0.2, -0.1, 0.3, 0.5, -0.4;
  for (Law law : {Law::kFtsmc, Law::kAftsmc, Law::kPtAftsmc}) {
    const RunResult a = simulate(s, law);
    const RunResult b = simulate(s, law);
    ClosedLoop loop(s, law);
    std::vector<StepRecord> c = loop.run();
    loop.reset();  // reset() must return to the same start
    std::vector<StepRecord> d = loop.run();
    ASSERT_EQ(a.records.size(), b.records.size());
    ASSERT_EQ(a.records.size(), c.size());
    ASSERT_EQ(a.records.size(), d.size());
    for (std::size_t k = 0; k < a.records.size(); ++k) {
      ASSERT_TRUE(bitwise_equal(a.records[k], b.records[k])) << control::to_string(law) << " k=" << k;
      ASSERT_TRUE(bitwise_equal(a.records[k], c[k])) << control::to_string(law) << " k=" << k;
      ASSERT_TRUE(bitwise_equal(a.records[k], d[k])) << control::to_string(law) << " after reset, k=" << k;
    }
  }
}

TEST(ClosedLoopSchedule, ThePiecesCalledInTheDocumentedOrderReproduceTheOracle) {
  // What a lockstep distributed run does: its own plant, observer and controller, the §6 calls.
  Scenario s = paper_scenario();
  s.duration = 2.0;
  s.initial.delta_hat.setConstant(1.5);
  const RunResult oracle = simulate(s, Law::kPtAftsmc);

  const dynamics::Model nominal(s.model);
  const dynamics::Model truth(s.true_model_params());
  dynamics::Plant plant(truth, s.plant, &s.disturbance, nullptr);
  control::Observer observer(nominal, s.observer);
  auto controller = control::make_controller(Law::kPtAftsmc, nominal, s.controller);
  dynamics::PlantState x0;
  x0.eta = s.initial.eta;
  x0.eta_dot = s.initial.eta_dot;
  plant.reset(x0);
  observer.reset(0.0, s.initial.eta_dot, s.initial.delta_hat);
  controller->reset(0.0);
  const double h = s.control_period;
  for (long k = 0; k <= s.num_periods(); ++k) {
    const double t = static_cast<double>(k) * h;
    const VectorN eta = plant.state().eta;
    const VectorN eta_dot = plant.state().eta_dot;
    const VectorN eta_ddot = plant.measured_acceleration();
    const VectorN u_prev = plant.last_applied_command();
    const control::ObserverOutput est = observer.step(eta, eta_dot, eta_ddot, u_prev, h);
    control::ControlInputs in;
    in.eta = eta;
    in.eta_dot = eta_dot;
    in.eta_d = s.reference.value(t);
    in.eta_dot_d = s.reference.first_derivative(t);
    in.eta_ddot_d = s.reference.second_derivative(t);
    in.delta_hat = est.delta_hat;
    in.S = est.S;
    const control::ControlOutput out = controller->step(in, h);
    const StepRecord& r = oracle.records[static_cast<std::size_t>(k)];
    ASSERT_TRUE(bitwise_equal(r.eta, eta)) << "k=" << k;
    ASSERT_TRUE(bitwise_equal(r.delta_hat, est.delta_hat)) << "k=" << k;
    ASSERT_TRUE(bitwise_equal(r.S, est.S)) << "k=" << k;
    ASSERT_TRUE(bitwise_equal(r.u, out.u)) << "k=" << k;
    if (k < s.num_periods()) plant.step(out.u, h);
  }
}

TEST(ClosedLoopSchedule, ActuatorLimitClipsAndIsRecorded) {
  Scenario s = paper_scenario();
  s.duration = 1.0;
  s.plant.actuator_limit = VectorN::Constant(30.0);
  const RunResult run = simulate(s, Law::kPtAftsmc);
  const RunMetrics m = compute_metrics(run.records, s, Law::kPtAftsmc);
  EXPECT_GT(m.saturated_steps, 0);
  EXPECT_LE(m.peak_abs_u, 30.0);
}

}  // namespace
}  // namespace skyarm::sim
