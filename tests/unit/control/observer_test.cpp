// Predefined-time disturbance observer (docs/algorithm.md §3, §6 step 2) on an OPEN-LOOP plant:
// GIVEN the true plant (= nominal model) with a smooth injected disturbance delta(t),
// ||delta_dot|| <= 1.5 < sigma = 2, and a bounded open-loop command,
// WHEN the observer runs the §6 schedule at h = 1 ms from delta_hat(0) in {0, +5, -5}^N,
// THEN the true estimation error ||delta(t_k) - delta_hat_k|| is below the tolerance for every
// t_k in [t0 + Tc1, t0 + Tc1 + 1 s], in both the measured-acceleration and difference modes.

#include <cmath>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "common/control/observer.h"
#include "common/dynamics/plant.h"

namespace skyarm::control {
namespace {

using dynamics::kDof;
using dynamics::Model;
using dynamics::ModelParams;
using dynamics::Plant;
using dynamics::PlantOptions;
using dynamics::PlantState;

const double kPi = 3.14159265358979323846;

/// delta_i(t) = A cos(w_i t), A = 0.4, w_i in [0.8, 1.15]: ||delta_dot|| <= A sqrt(sum w_i^2)
/// = 1.24 < sigma. Zero phase, so its integral has zero mean and the open-loop state stays
/// bounded (no drift).
class SmoothDisturbance final : public dynamics::TimeFunction {
 public:
  VectorN value(double t) const override {
    VectorN d;
    for (int i = 0; i < kDof; ++i) d[i] = 0.4 * std::cos(omega(i) * t);
    return d;
  }
  static double omega(int i) { return 0.8 + 0.05 * i; }
  static double rate_bound() {
    double s = 0;
    for (int i = 0; i < kDof; ++i) s += std::pow(0.4 * omega(i), 2);
    return std::sqrt(s);
  }
};

/// Arm hanging straight down (q1 = pi/2): an equilibrium under u = G(eta_eq).
VectorN hanging_equilibrium() {
  VectorN eta = VectorN::Zero();
  eta[dynamics::kJointIndex] = kPi / 2;
  return eta;
}

/// Open loop: u(t) = G(eta_eq) + b_i cos((0.6 + 0.1 i) t), independent of the state, with
/// b = 0.3 N (position), 0.05 N m (attitude), 0.002 N m (joints: link inertia ~5e-3 kg m^2).
VectorN open_loop_command(const VectorN& hover, double t) {
  VectorN u = hover;
  for (int i = 0; i < kDof; ++i) {
    const double b = i < dynamics::kAttitudeIndex ? 0.3 : i < dynamics::kJointIndex ? 0.05 : 0.002;
    u[i] += b * std::cos((0.6 + 0.1 * i) * t);
  }
  return u;
}

struct RunResult {
  double max_error_after_deadline = 0.0;
  double error_at_start = 0.0;
  double max_state_norm = 0.0;
};

RunResult run_open_loop(ObserverMode mode, double initial_estimate, double horizon_after) {
  const Model model{ModelParams{}};
  const SmoothDisturbance disturbance;
  Plant plant(model, PlantOptions{}, &disturbance, nullptr);
  PlantState s0;
  s0.eta = hanging_equilibrium();
  plant.reset(s0);
  const VectorN hover = model.gravity_vector(s0.eta);

  ObserverParams params;  // the paper's: Tc1 = 8, l = 2/3, mu = 1, sigma = 2, k = 0.4
  params.mode = mode;
  Observer observer(model, params);
  observer.reset(0.0, s0.eta_dot, VectorN::Constant(initial_estimate));

  const double h = 1e-3;
  const int steps = static_cast<int>(std::lround((params.Tc1 + horizon_after) / h));
  RunResult result;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * h;
    const PlantState& x = plant.state();
    const ObserverOutput est = observer.step(x.eta, x.eta_dot, plant.measured_acceleration(),
                                             plant.last_applied_command(), h);
    const double error = (disturbance.value(t) - est.delta_hat).norm();
    if (k == 0) result.error_at_start = error;
    if (t >= observer.deadline() - 1e-12) {
      result.max_error_after_deadline = std::max(result.max_error_after_deadline, error);
    }
    result.max_state_norm = std::max(result.max_state_norm, x.eta.norm());
    plant.step(open_loop_command(hover, t), h);
  }
  return result;
}

struct Case {
  ObserverMode mode;
  double initial_estimate;
};

class ObserverOpenLoop : public ::testing::TestWithParam<Case> {};

// Tolerance 1e-2 (acceleration units): the discrete sigma S/||S|| term chatters at about
// h sigma = 2e-3, the estimate lags the disturbance by about h ||delta_dot||, and difference
// mode adds one period of delay. Measured maxima: 1.04e-3 (measured), 2.6e-3 (difference).
constexpr double kTolerance = 1e-2;

TEST_P(ObserverOpenLoop, TrueEstimationErrorBelowToleranceByT0PlusTc1) {
  ASSERT_LT(SmoothDisturbance::rate_bound(), ObserverParams{}.sigma);
  const RunResult r = run_open_loop(GetParam().mode, GetParam().initial_estimate, 1.0);
  EXPECT_LT(r.max_error_after_deadline, kTolerance);
  EXPECT_GT(r.error_at_start, 0.3);      // the run started far from the truth
  EXPECT_LT(r.max_state_norm, 10.0);     // the open-loop plant stayed in a sane region
  RecordProperty("max_error_after_deadline", std::to_string(r.max_error_after_deadline));
}

INSTANTIATE_TEST_SUITE_P(
    ModesAndInitialEstimates, ObserverOpenLoop,
    ::testing::Values(Case{ObserverMode::kMeasuredAcceleration, 0.0},
                      Case{ObserverMode::kMeasuredAcceleration, 5.0},
                      Case{ObserverMode::kMeasuredAcceleration, -5.0},
                      Case{ObserverMode::kDifferentiation, 0.0},
                      Case{ObserverMode::kDifferentiation, 5.0},
                      Case{ObserverMode::kDifferentiation, -5.0}),
    [](const ::testing::TestParamInfo<Case>& info) {
      const std::string mode =
          info.param.mode == ObserverMode::kMeasuredAcceleration ? "Measured" : "Difference";
      const double e = info.param.initial_estimate;
      return mode + (e == 0 ? "FromZero" : e > 0 ? "FromPlus5" : "FromMinus5");
    });

// GIVEN the arm swinging freely through +-0.1 rad about the hanging position (a compound
// double pendulum: the model acceleration alpha changes fast, |d alpha/dt| ~ 1e2 rad/s^3),
// WHEN the difference-mode observer integrates xi by the trapezoidal rule (the implementation)
// and, for comparison, by forward Euler (re-implemented here from the same formulas),
// THEN after t0 + Tc1 the trapezoidal estimate is accurate while forward Euler leaves a bias of
// about (h/2) d/dt(alpha + beta u) although its ||S|| looks just as converged.
TEST(ObserverDifferenceMode, ForwardEulerForXiWouldLeaveABiasTheTrapezoidalRuleDoesNot) {
  const double kSwing = 0.1;  // rad
  const Model model{ModelParams{}};
  const SmoothDisturbance disturbance;
  Plant plant(model, PlantOptions{}, &disturbance, nullptr);
  PlantState s0;
  s0.eta = hanging_equilibrium();
  s0.eta[dynamics::kJointIndex] += kSwing;  // released from rest off the hanging position
  plant.reset(s0);
  const VectorN u = model.gravity_vector(hanging_equilibrium());

  ObserverParams p;
  p.mode = ObserverMode::kDifferentiation;
  Observer observer(model, p);
  observer.reset(0.0, s0.eta_dot, VectorN::Zero());

  // Forward-Euler variant: xi_k = xi_(k-1) + h a(x_(k-1), u) + h delta_hat_(k-1).
  VectorN xi = s0.eta_dot, dh = VectorN::Zero(), dh_prev = dh, z_prev = VectorN::Zero();
  VectorN a_prev = VectorN::Zero();
  dynamics::DynamicsTerms terms;

  const double h = 1e-3;
  double trapezoid_error = 0, euler_error = 0, euler_S = 0, trapezoid_S = 0;
  const int steps = static_cast<int>(std::lround((p.Tc1 + 1.0) / h));
  for (int k = 0; k <= steps; ++k) {
    const double t = k * h;
    const PlantState& x = plant.state();
    const VectorN& u_applied = plant.last_applied_command();
    const ObserverOutput est =
        observer.step(x.eta, x.eta_dot, plant.measured_acceleration(), u_applied, h);

    VectorN S = VectorN::Zero();
    if (k == 0) {
      z_prev = x.eta_dot - xi;
    } else {
      xi += h * a_prev + h * dh_prev;
      const VectorN z = x.eta_dot - xi;
      S = (z - z_prev) / h;
      z_prev = z;
    }
    const VectorN euler_estimate = dh;
    dh_prev = dh;
    dh += h * observer.estimate_rate(S);

    if (t >= p.Tc1) {
      trapezoid_error = std::max(trapezoid_error, (disturbance.value(t) - est.delta_hat).norm());
      euler_error = std::max(euler_error, (disturbance.value(t) - euler_estimate).norm());
      trapezoid_S = std::max(trapezoid_S, est.S.norm());
      euler_S = std::max(euler_S, S.norm());
    }
    model.evaluate(x.eta, x.eta_dot, &terms);  // a(x_k, u) for the next period's xi
    a_prev = terms.acceleration(u);
    plant.step(u, h);
  }
  RecordProperty("trapezoid_error", std::to_string(trapezoid_error));
  RecordProperty("euler_error", std::to_string(euler_error));
  RecordProperty("trapezoid_S", std::to_string(trapezoid_S));
  RecordProperty("euler_S", std::to_string(euler_S));
  // Measured: trapezoid 2.0e-3, Euler 5.4e-2; max ||S|| 2.1e-3 and 2.2e-3.
  EXPECT_LT(trapezoid_error, kTolerance);
  EXPECT_GT(euler_error, 2.0 * kTolerance);
  EXPECT_GT(euler_error, 10.0 * trapezoid_error);
  EXPECT_LT(euler_S, kTolerance);  // ||S|| gives no hint of the bias
}

TEST(Observer, EstimateRateIsTheorem1Formula) {
  const Model model{ModelParams{}};
  ObserverParams p;
  Observer observer(model, p);
  VectorN S;
  for (int i = 0; i < kDof; ++i) S[i] = (i % 2 ? -1.0 : 1.0) * (0.02 + 0.1 * i);
  const double l = p.p1 / p.q1, g1 = 2.0 / (l * p.Tc1);
  const double al = std::pow(2.0, l / 2 - 1), bl = std::pow(2.0, -1 - l / 2) * std::pow(8.0, l / 2);
  const VectorN rate = observer.estimate_rate(S);
  for (int i = 0; i < kDof; ++i) {
    const double s = S[i], a = std::fabs(s), sg = s > 0 ? 1.0 : -1.0;
    const double expected = (p.k + g1) * s + p.mu * (a > p.phi ? sg : s / p.phi) +
                            p.sigma * s / S.norm() +
                            g1 * (al * std::pow(a, 1 - l) * sg + bl * std::pow(a, 1 + l) * sg);
    EXPECT_NEAR(rate[i], expected, 1e-13 * (1 + std::fabs(expected))) << i;
  }
  EXPECT_TRUE(observer.estimate_rate(VectorN::Zero()).isZero(0.0));  // S/||S|| = 0 at 0
}

TEST(Observer, MeasuredModeResidualIsMeasuredMinusModelMinusEstimate) {
  const Model model{ModelParams{}};
  Observer observer(model, ObserverParams{});
  const VectorN delta_hat0 = VectorN::LinSpaced(-0.4, 0.4);
  observer.reset(1.0, VectorN::Zero(), delta_hat0);
  const VectorN eta = hanging_equilibrium() + VectorN::Constant(0.05);
  const VectorN eta_dot = VectorN::LinSpaced(-1.0, 1.0);
  const VectorN u = VectorN::Constant(2.0);
  const VectorN meas = VectorN::LinSpaced(3.0, -2.0);
  const ObserverOutput out = observer.step(eta, eta_dot, meas, u, 1e-3);
  const VectorN model_acc = model.mass_matrix(eta).ldlt().solve(
      u - model.coriolis_vector(eta, eta_dot) - model.gravity_vector(eta));
  EXPECT_TRUE(out.delta_hat == delta_hat0);
  EXPECT_LT((out.S - (meas - model_acc - delta_hat0)).norm(), 1e-10);
  // The next step reports delta_hat_1 = delta_hat_0 + h rate(S_0).
  const ObserverOutput out1 = observer.step(eta, eta_dot, meas, u, 1e-3);
  EXPECT_LT((out1.delta_hat - (delta_hat0 + 1e-3 * observer.estimate_rate(out.S))).norm(), 1e-15);
  EXPECT_EQ(observer.deadline(), 1.0 + 8.0);
}

TEST(Observer, DifferenceModeStartsWithZeroResidualAndUsesTheTrapezoidalRule) {
  const Model model{ModelParams{}};
  ObserverParams p;
  p.mode = ObserverMode::kDifferentiation;
  Observer observer(model, p);
  const VectorN eta_dot0 = VectorN::LinSpaced(-0.5, 0.5);
  const VectorN dh0 = VectorN::Constant(0.25);
  observer.reset(0.0, eta_dot0, dh0);
  const VectorN eta_eq = hanging_equilibrium();
  const double h = 1e-3;
  auto a = [&](const VectorN& e, const VectorN& ed, const VectorN& u) {
    return VectorN(model.mass_matrix(e).ldlt().solve(u - model.coriolis_vector(e, ed) -
                                                      model.gravity_vector(e)));
  };
  // Hand recursion of docs/algorithm.md §3 (b) / §6 step 2 over a few steps with a varying command:
  //   xi_k = xi_(k-1) + h/2 (a(x_(k-1), u_k) + a(x_k, u_k)) + h delta_hat_(k-1),
  //   S_k = (z_k - z_(k-1))/h, z = eta_dot - xi, S_0 = 0; delta_hat_(k+1) = delta_hat_k + h rate(S_k).
  VectorN xi = eta_dot0, z_prev = VectorN::Zero(), dh = dh0, dh_prev = dh0;
  VectorN eta_prev = eta_eq, eta_dot_prev = eta_dot0;
  for (int k = 0; k < 6; ++k) {
    const VectorN eta = eta_eq + k * h * eta_dot0;
    const VectorN eta_dot = eta_dot0 + k * h * VectorN::LinSpaced(1.0, 2.0 + k);
    const VectorN u = model.gravity_vector(eta_eq) + VectorN::Constant(0.5 + 0.1 * k);
    // The (unused) measurement is NaN: difference mode must ignore it.
    const ObserverOutput out = observer.step(eta, eta_dot, VectorN::Constant(NAN), u, h);
    VectorN S = VectorN::Zero();
    if (k == 0) {
      EXPECT_TRUE(out.S.isZero(0.0));
      z_prev = eta_dot - xi;
    } else {
      xi += 0.5 * h * (a(eta_prev, eta_dot_prev, u) + a(eta, eta_dot, u)) + h * dh_prev;
      const VectorN z = eta_dot - xi;
      S = (z - z_prev) / h;
      z_prev = z;
    }
    EXPECT_LT((out.S - S).norm(), 1e-7 * (1 + S.norm())) << "k = " << k;
    EXPECT_LT((out.delta_hat - dh).norm(), 1e-12) << "k = " << k;
    dh_prev = dh;
    dh += h * observer.estimate_rate(S);
    eta_prev = eta;
    eta_dot_prev = eta_dot;
  }
  EXPECT_GT((dh - dh0).norm(), 1e-3);  // the estimate moved, so delta_hat_(k-1) vs _k mattered
}

TEST(Observer, StepIsBitIdenticalForIdenticalInputs) {
  const Model model{ModelParams{}};
  for (const ObserverMode mode : {ObserverMode::kMeasuredAcceleration, ObserverMode::kDifferentiation}) {
    ObserverParams p;
    p.mode = mode;
    Observer a(model, p), b(model, p);
    a.reset(0.0, VectorN::Zero(), VectorN::Constant(1.0));
    b.reset(0.0, VectorN::Zero(), VectorN::Constant(1.0));
    for (int k = 0; k < 500; ++k) {
      const double t = 1e-3 * k;
      VectorN eta, eta_dot, acc, u;
      for (int i = 0; i < kDof; ++i) {
        eta[i] = 0.3 * std::sin(t + i);
        eta_dot[i] = 0.3 * std::cos(t + i);
        acc[i] = -0.3 * std::sin(t + i) + 0.1 * i;
        u[i] = std::cos(2 * t - i);
      }
      const ObserverOutput oa = a.step(eta, eta_dot, acc, u, 1e-3);
      const ObserverOutput ob = b.step(eta, eta_dot, acc, u, 1e-3);
      ASSERT_EQ(std::memcmp(oa.delta_hat.data(), ob.delta_hat.data(), sizeof(double) * kDof), 0);
      ASSERT_EQ(std::memcmp(oa.S.data(), ob.S.data(), sizeof(double) * kDof), 0);
    }
  }
}

TEST(Observer, GivenPrecomputedNominalTermsThenTheStepIsBitIdenticalToEvaluatingThem) {
  // The in-process loop shares one nominal evaluation per step; the distributed observer
  // evaluates its own: both must give the same bits, in both modes.
  const Model model{ModelParams{}};
  for (const ObserverMode mode : {ObserverMode::kMeasuredAcceleration, ObserverMode::kDifferentiation}) {
    ObserverParams p;
    p.mode = mode;
    Observer own(model, p), shared(model, p);
    own.reset(0.0, VectorN::Zero(), VectorN::Constant(1.0));
    shared.reset(0.0, VectorN::Zero(), VectorN::Constant(1.0));
    dynamics::DynamicsTerms terms;
    for (int k = 0; k < 500; ++k) {
      const double t = 1e-3 * k;
      VectorN eta, eta_dot, acc, u;
      for (int i = 0; i < kDof; ++i) {
        eta[i] = 0.3 * std::sin(t + i);
        eta_dot[i] = 0.3 * std::cos(t + i);
        acc[i] = -0.3 * std::sin(t + i) + 0.1 * i;
        u[i] = std::cos(2 * t - i);
      }
      model.evaluate(eta, eta_dot, &terms);
      const ObserverOutput oa = own.step(eta, eta_dot, acc, u, 1e-3);
      const ObserverOutput ob = shared.step(eta, eta_dot, acc, u, 1e-3, &terms);
      ASSERT_EQ(std::memcmp(oa.delta_hat.data(), ob.delta_hat.data(), sizeof(double) * kDof), 0) << k;
      ASSERT_EQ(std::memcmp(oa.S.data(), ob.S.data(), sizeof(double) * kDof), 0) << k;
      if (k > 1) {
        ASSERT_GT(oa.S.norm(), 0.0);  // the residual is exercised, not trivially 0
      }
    }
  }
}

TEST(Observer, ConstructorValidates) {
  const Model model{ModelParams{}};
  ObserverParams p;
  p.p1 = 3.0;
  p.q1 = 2.0;
  try {
    Observer observer(model, p);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "observer.p1/q1 = 1.5: l must be in (0, 1)");
  }
}

}  // namespace
}  // namespace skyarm::control
