// Latency compensation's math core (common/control/latency_compensation.h).
//
// GIVEN the nominal model and commands already sent
// WHEN the compensator predicts the state n periods ahead
// THEN with the exact model and no disturbance it equals the plant's own future state; the
//      command history returns the command acting at each step; the reference extrapolation is
//      exact on a quadratic; n = 0 leaves the law's inputs untouched.

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "common/control/latency_compensation.h"
#include "common/dynamics/plant.h"

namespace skyarm::control {
namespace {

using dynamics::VectorN;

VectorN vec(std::initializer_list<double> v) {
  VectorN x;
  int i = 0;
  for (double d : v) x[i++] = d;
  return x;
}

TEST(CommandHistory, ReturnsTheCommandActingAtEachStep) {
  CommandHistory h(16);
  EXPECT_TRUE(h.acting_at(0).isZero());
  EXPECT_FALSE(h.has_at_or_before(100));
  h.record(5, VectorN::Constant(5.0));
  h.record(7, VectorN::Constant(7.0));
  EXPECT_TRUE(h.acting_at(4).isZero()) << "before the first command acts: u = 0";
  EXPECT_EQ(h.acting_at(5)[0], 5.0);
  EXPECT_EQ(h.acting_at(6)[0], 5.0) << "a missing step holds the previous command, as the plant does";
  EXPECT_EQ(h.acting_at(7)[0], 7.0);
  EXPECT_EQ(h.acting_at(1000)[0], 7.0) << "beyond the newest: the newest";
  h.record(7, VectorN::Constant(8.0));
  EXPECT_EQ(h.acting_at(7)[0], 8.0) << "a second record for the same step replaces the first";
  // Ring: 16 slots; step 5 is overwritten by step 21.
  h.record(21, VectorN::Constant(21.0));
  EXPECT_EQ(h.acting_at(21)[0], 21.0);
  EXPECT_EQ(h.acting_at(20)[0], 8.0);
  EXPECT_TRUE(h.acting_at(5).isZero()) << "step 5's slot now holds step 21";
  h.clear();
  EXPECT_TRUE(h.acting_at(21).isZero());
  EXPECT_THROW(CommandHistory(0), std::invalid_argument);
}

TEST(ReferenceExtrapolation, ExactOnAQuadratic) {
  ReferenceSample r;
  r.eta_d = VectorN::Constant(1.0);
  r.eta_dot_d = VectorN::Constant(2.0);
  r.eta_ddot_d = VectorN::Constant(-4.0);
  const ReferenceSample e = extrapolate_reference(r, 0.5);
  EXPECT_DOUBLE_EQ(e.eta_d[0], 1.0 + 2.0 * 0.5 - 0.5 * 4.0 * 0.25);
  EXPECT_DOUBLE_EQ(e.eta_dot_d[3], 2.0 - 4.0 * 0.5);
  EXPECT_DOUBLE_EQ(e.eta_ddot_d[7], -4.0);
  // On the paper's 20 cos t: a 50 ms extrapolation is within 20 * 0.05^3 / 6 = 4.2e-4.
  const double t = 1.3, dt = 0.05;
  ReferenceSample c;
  c.eta_d[0] = 20 * std::cos(t);
  c.eta_dot_d[0] = -20 * std::sin(t);
  c.eta_ddot_d[0] = -20 * std::cos(t);
  EXPECT_NEAR(extrapolate_reference(c, dt).eta_d[0], 20 * std::cos(t + dt), 20 * dt * dt * dt / 6);
}

class PredictionTest : public ::testing::Test {
 protected:
  dynamics::ModelParams params;
  dynamics::Model model{params};
  VectorN eta0 = vec({1.0, -2.0, 25.0, 0.3, -0.2, 0.5, 0.8, -0.4});
  VectorN eta_dot0 = vec({3.0, 1.0, -0.5, 0.2, 0.1, -0.3, 0.5, 0.2});

  /// Hover-ish commands that change every period: gravity compensation plus a ramp.
  VectorN command(int i) const {
    dynamics::DynamicsTerms terms;
    model.evaluate(eta0, VectorN::Zero(), &terms);
    VectorN u = terms.bias;
    for (int c = 0; c < dynamics::kDof; ++c) u[c] += 0.5 * std::sin(0.3 * i + c);
    return u;
  }
};

TEST_F(PredictionTest, PredictionEqualsPlantFutureWithExactModel) {
  const double h = 1e-3;
  const int n = 40;  // 40 ms ahead
  dynamics::PlantOptions opts;  // 4 RK4 substeps per period
  dynamics::Plant plant(model, opts, nullptr, nullptr);
  dynamics::PlantState st;
  st.eta = eta0;
  st.eta_dot = eta_dot0;
  plant.reset(st);
  CommandHistory history(64);
  const std::int64_t s = 1000;  // the state's step
  for (int i = 0; i < n; ++i) {
    history.record(s + i, command(i));
    plant.step(command(i), h);
  }
  LatencyCompensator same_substeps(model, opts.substeps);
  VectorN eta, eta_dot;
  same_substeps.predict(eta0, eta_dot0, VectorN::Zero(), history, s, n, h, &eta, &eta_dot);
  EXPECT_LT((eta - plant.state().eta).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((eta_dot - plant.state().eta_dot).cwiseAbs().maxCoeff(), 1e-12);
  // One RK4 step per period (the default): RK4's own error, far below the 1e-2 band.
  LatencyCompensator one(model, 1);
  one.predict(eta0, eta_dot0, VectorN::Zero(), history, s, n, h, &eta, &eta_dot);
  EXPECT_LT((eta - plant.state().eta).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((eta_dot - plant.state().eta_dot).cwiseAbs().maxCoeff(), 1e-8);
  // And it moved: the prediction is not the stale state.
  EXPECT_GT((eta - eta0).cwiseAbs().maxCoeff(), 0.1);
}

TEST_F(PredictionTest, ConstantDisturbanceEstimateIsIntegrated) {
  // The plant with a constant acceleration disturbance d, the predictor with delta_hat = d.
  const double h = 1e-3;
  const int n = 20;
  const VectorN d = vec({0.5, -0.3, 0.2, 0.1, 0.0, -0.1, 0.3, 0.2});
  struct Constant : dynamics::TimeFunction {
    VectorN v;
    VectorN value(double) const override { return v; }
  } dist;
  dist.v = d;
  dynamics::PlantOptions opts;
  dynamics::Plant plant(model, opts, &dist, nullptr);
  dynamics::PlantState st;
  st.eta = eta0;
  st.eta_dot = eta_dot0;
  plant.reset(st);
  CommandHistory history(64);
  for (int i = 0; i < n; ++i) {
    history.record(i, command(i));
    plant.step(command(i), h);
  }
  LatencyCompensator comp(model, opts.substeps);
  VectorN eta, eta_dot, eta_zero, eta_dot_zero;
  comp.predict(eta0, eta_dot0, d, history, 0, n, h, &eta, &eta_dot);
  EXPECT_LT((eta - plant.state().eta).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((eta_dot - plant.state().eta_dot).cwiseAbs().maxCoeff(), 1e-12);
  comp.predict(eta0, eta_dot0, VectorN::Zero(), history, 0, n, h, &eta_zero, &eta_dot_zero);
  EXPECT_GT((eta_dot_zero - plant.state().eta_dot).cwiseAbs().maxCoeff(), 1e-3)
      << "without the estimate the prediction misses the disturbance's d * n h";
}

TEST_F(PredictionTest, ZeroHorizonLeavesInputsUntouched) {
  LatencyCompensator comp(model, 1);
  CommandHistory history(8);
  ControlInputs in;
  in.eta = eta0;
  in.eta_dot = eta_dot0;
  in.eta_d = VectorN::Constant(1.5);
  dynamics::DynamicsTerms terms;
  in.nominal_terms = &terms;
  const ControlInputs out = comp.compensate(in, history, 0, 0, 1e-3, 0.0);
  EXPECT_EQ(std::memcmp(out.eta.data(), in.eta.data(), sizeof(double) * dynamics::kDof), 0);
  EXPECT_EQ(out.nominal_terms, &terms);
  const ControlInputs moved = comp.compensate(in, history, 0, 3, 1e-3, 0.003);
  EXPECT_EQ(moved.nominal_terms, nullptr) << "terms of the measured state do not fit the predicted one";
  EXPECT_NE(moved.eta[0], in.eta[0]);
  EXPECT_THROW(LatencyCompensator(model, 0), std::invalid_argument);
}

}  // namespace
}  // namespace skyarm::control
