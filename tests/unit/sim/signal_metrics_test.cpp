// Signals (value and analytic derivatives, derivative bound) and the §7 metric definitions.

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "common/sim/metrics.h"
#include "common/sim/signal.h"

namespace skyarm::sim {
namespace {

TEST(Signal, PaperReferenceMatchesTheClosedForm) {
  const Signal ref = paper_reference();
  const double pi = 3.14159265358979323846;
  for (double t : {0.0, 0.37, 1.0, 5.5, 19.9}) {
    const VectorN v = ref.value(t);
    EXPECT_NEAR(v[0], 20.0 * std::cos(t), 1e-12);
    EXPECT_NEAR(v[1], 20.0 * std::sin(t), 1e-12);
    EXPECT_EQ(v[2], 25.0);
    EXPECT_EQ(v[3], pi / 3.0);
    EXPECT_EQ(v[7], pi / 3.0);
    const VectorN d = ref.first_derivative(t);
    EXPECT_NEAR(d[0], -20.0 * std::sin(t), 1e-12);
    EXPECT_NEAR(d[1], 20.0 * std::cos(t), 1e-12);
    const VectorN dd = ref.second_derivative(t);
    EXPECT_NEAR(dd[0], -20.0 * std::cos(t), 1e-12);
    EXPECT_NEAR(dd[1], -20.0 * std::sin(t), 1e-12);
    EXPECT_EQ(dd[2], 0.0);
  }
}

TEST(Signal, PaperDisturbanceMatchesAlgorithmMdSection2) {
  const Signal d = paper_disturbance();
  const double t = 2.3;
  const VectorN v = d.value(t);
  EXPECT_NEAR(v[0], 0.8 * std::cos(0.3 * t), 1e-15);
  EXPECT_NEAR(v[4], 0.2 * (std::cos(0.5 * t) + std::cos(t)) * std::exp(-0.25 * t), 1e-15);
  EXPECT_NEAR(v[5], 0.6 * std::cos(t) * std::exp(-0.15 * t), 1e-15);
  EXPECT_EQ(v[6], v[7]);  // (reading) the 8th repeats the 7th
}

TEST(Signal, AnalyticDerivativesMatchCentralDifferences) {
  Signal::Terms terms;
  terms[0] = {{1.3, 2.0, 0.4, 0.3}, {-0.5, 0.7, -1.0, 0.0}};
  terms[5] = {{2.0, 0.0, 0.0, 1.5}};
  const Signal s(VectorN::LinSpaced(-1.0, 1.0), terms);
  const double e = 1e-5;
  for (double t : {0.0, 0.5, 3.0}) {
    const VectorN fd1 = (s.value(t + e) - s.value(t - e)) / (2 * e);
    const VectorN fd2 = (s.first_derivative(t + e) - s.first_derivative(t - e)) / (2 * e);
    EXPECT_LT((fd1 - s.first_derivative(t)).norm(), 1e-8);
    EXPECT_LT((fd2 - s.second_derivative(t)).norm(), 1e-8);
  }
}

TEST(Signal, DerivativeBoundDominatesTheSampledDerivative) {
  const Signal d = paper_disturbance();
  const double bound = d.derivative_norm_bound();
  double sampled = 0.0;
  for (int k = 0; k <= 200000; ++k) sampled = std::max(sampled, d.first_derivative(k * 1e-3).norm());
  EXPECT_LE(sampled, bound);
  EXPECT_GT(sampled, 0.5 * bound);     // not uselessly loose
  EXPECT_LT(bound, 2.0);               // the paper's sigma = 2 covers it
  EXPECT_EQ(Signal::constant(VectorN::Ones()).derivative_norm_bound(), 0.0);
}

TEST(Signal, ConstantSignalHasZeroDerivatives) {
  const Signal s = Signal::constant(VectorN::Constant(4.0));
  EXPECT_TRUE(s.is_constant());
  EXPECT_EQ(s.value(12.0), VectorN::Constant(4.0));
  EXPECT_EQ(s.first_derivative(1.0), VectorN::Zero());
  EXPECT_EQ(s.second_derivative(1.0), VectorN::Zero());
}

TEST(Signal, ValidateNamesTheTerm) {
  Signal::Terms terms;
  terms[2] = {{1.0, 1.0, 0.0, 0.0}, {1.0, 1.0, 0.0, -0.1}};
  try {
    Signal(VectorN::Zero(), terms).validate("disturbance");
    ADD_FAILURE() << "negative decay accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("disturbance[2].terms[1].decay = -0.1"), std::string::npos)
        << e.what();
  }
}

TEST(Metrics, SettlingTimeIsTheFirstSampleAfterWhichTheSignalStaysInTheBand) {
  const std::vector<double> t{0, 1, 2, 3, 4, 5};
  EXPECT_EQ(settling_time(t, {5, 0.5, 0.001, 0.2, 0.001, 0.0}, 0.01), 4.0);
  EXPECT_EQ(settling_time(t, {0, 0, 0, 0, 0, 0}, 0.01), 0.0);
  EXPECT_FALSE(settling_time(t, {0, 0, 0, 0, 0, 1}, 0.01).has_value());  // last sample outside
  EXPECT_EQ(settling_time(t, {1, 1, 1, 1, 1, -0.01}, 0.01), 5.0);         // band inclusive
}

TEST(Metrics, ADivergedRunViolatesItsGuaranteesInsteadOfHoldingThem) {
  Scenario s = paper_scenario();
  s.control_period = 0.5;
  s.observer.Tc1 = 0.5;
  s.controller.Tc2 = 0.25;
  s.controller.Tc3 = 0.25;
  std::vector<StepRecord> rec(4);
  for (int k = 0; k < 4; ++k) {
    rec[k].t = 0.5 * k;
    rec[k].eta_d = VectorN::Zero();
    rec[k].u = VectorN::Zero();
  }
  rec[3].eta[2] = std::numeric_limits<double>::quiet_NaN();  // the state went non-finite
  rec[3].delta_hat[0] = std::numeric_limits<double>::quiet_NaN();
  const RunMetrics m = compute_metrics(rec, s, control::Law::kPtAftsmc);
  ASSERT_TRUE(m.pt_guarantee.has_value());
  EXPECT_EQ(m.pt_guarantee->verdict, Verdict::kViolated);
  EXPECT_TRUE(std::isinf(m.pt_guarantee->worst_after_deadline));
  EXPECT_EQ(m.observer_guarantee.verdict, Verdict::kViolated);
  EXPECT_FALSE(m.tracking_settling_time.has_value());
  // The divergence is reported with its time; the integral metrics cover the steps before it
  // (finite, not NaN).
  ASSERT_TRUE(m.diverged_at.has_value());
  EXPECT_DOUBLE_EQ(*m.diverged_at, 1.5);
  EXPECT_TRUE(std::isfinite(m.chattering));
  EXPECT_TRUE(std::isfinite(m.iae));
  EXPECT_TRUE(std::isfinite(m.control_energy));
}

TEST(Metrics, AHugeButFiniteStateIsDivergenceToo) {
  Scenario s = paper_scenario();
  std::vector<StepRecord> rec(5);
  for (int k = 0; k < 5; ++k) {
    rec[k].t = 0.001 * k;
    rec[k].u = VectorN::Constant(static_cast<double>(k));
  }
  rec[3].eta[0] = 1e9;  // metres: not flight
  rec[4].u[1] = std::numeric_limits<double>::infinity();
  const RunMetrics m = compute_metrics(rec, s, control::Law::kPtAftsmc);
  ASSERT_TRUE(m.diverged_at.has_value());
  EXPECT_DOUBLE_EQ(*m.diverged_at, 0.003);
  EXPECT_NEAR(m.chattering, 2.0 * std::sqrt(8.0), 1e-12);  // steps 1 and 2 only
  rec[3].eta[0] = 0.0;
  rec[4].u[1] = 4.0;
  EXPECT_FALSE(compute_metrics(rec, s, control::Law::kPtAftsmc).diverged_at.has_value());
}

TEST(Metrics, IntegralsPeaksAndGuaranteesFromRecords) {
  Scenario s = paper_scenario();
  s.control_period = 0.5;
  s.observer.Tc1 = 1.0;
  s.controller.Tc2 = 0.5;
  s.controller.Tc3 = 0.5;
  std::vector<StepRecord> rec(4);
  for (int k = 0; k < 4; ++k) {
    rec[k].t = 0.5 * k;
    rec[k].eta_d = VectorN::Zero();
    rec[k].u = VectorN::Zero();
  }
  rec[0].eta[0] = 2.0;
  rec[1].eta[0] = -1.0;
  rec[2].eta[0] = 0.005;
  rec[0].u[1] = 3.0;
  rec[1].u[1] = -4.0;
  rec[0].delta[0] = 1.0;  // observer error 1 at t = 0 only
  rec[3].saturated = true;
  const RunMetrics m = compute_metrics(rec, s, control::Law::kPtAftsmc);
  EXPECT_DOUBLE_EQ(m.coordinates[0].iae, (2.0 + 1.0 + 0.005) * 0.5);
  EXPECT_DOUBLE_EQ(m.coordinates[0].ise, (4.0 + 1.0 + 0.000025) * 0.5);
  EXPECT_EQ(m.coordinates[0].settling_time, 1.0);
  EXPECT_EQ(m.tracking_settling_time, 1.0);
  EXPECT_EQ(m.coordinates[1].peak_abs_u, 4.0);
  EXPECT_DOUBLE_EQ(m.control_energy, (9.0 + 16.0) * 0.5);
  EXPECT_DOUBLE_EQ(m.chattering, 7.0 + 4.0);
  EXPECT_EQ(m.saturated_steps, 1);
  EXPECT_EQ(m.observer_error_settling_time, 0.5);
  EXPECT_EQ(m.observer_guarantee.verdict, Verdict::kHeld);
  ASSERT_TRUE(m.pt_guarantee.has_value());
  EXPECT_EQ(m.pt_guarantee->deadline, 1.0);
  EXPECT_EQ(m.pt_guarantee->verdict, Verdict::kHeld);
  EXPECT_DOUBLE_EQ(m.pt_guarantee->margin, 0.01 - 0.005);

  s.controller.Tc3 = 0.0001;  // deadline 0.5001: the sample at 1.0 is inside the band, 0.5 is not checked
  EXPECT_EQ(compute_metrics(rec, s, control::Law::kPtAftsmc).pt_guarantee->verdict, Verdict::kHeld);
  s.controller.Tc2 = 0.25;
  s.controller.Tc3 = 0.25;  // deadline 0.5 includes |w| = 1 at t = 0.5
  const RunMetrics v = compute_metrics(rec, s, control::Law::kPtAftsmc);
  EXPECT_EQ(v.pt_guarantee->verdict, Verdict::kViolated);
  EXPECT_DOUBLE_EQ(v.pt_guarantee->worst_after_deadline, 1.0);
  s.observer.Tc1 = 10.0;  // after the last sample
  EXPECT_EQ(compute_metrics(rec, s, control::Law::kAftsmc).observer_guarantee.verdict,
            Verdict::kNotEvaluated);
  EXPECT_FALSE(compute_metrics(rec, s, control::Law::kAftsmc).pt_guarantee.has_value());
  EXPECT_TRUE(compute_metrics(rec, s, control::Law::kAftsmc).aftsmc_settling_bound.has_value());
}

}  // namespace
}  // namespace skyarm::sim
