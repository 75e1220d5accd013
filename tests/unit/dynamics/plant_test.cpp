/// Properties of the plant integrator (docs/algorithm.md §1, §6): energy conservation in free
/// motion with RK4's 4th-order error scaling, actuator saturation, the measured acceleration,
/// the disturbance and force seams, option validation and bit-identical replays.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>

#include "common/dynamics/plant.h"
#include "common/dynamics/validation_error.h"
#include "tests/unit/dynamics/test_states.h"

/// Counts heap allocations in this test binary, so the "no allocation in the periodic step"
/// contract is checked rather than assumed.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace skyarm::dynamics {
namespace {

using testing::kPi;
using testing::StateSampler;

/// A tumbling, swinging, translating initial state (no symmetry to hide behind).
PlantState tumbling_state() {
  PlantState s;
  s.eta << 1.0, -2.0, 10.0, 0.4, -0.3, 1.2, 0.7, -0.9;
  s.eta_dot << 0.5, -0.2, 1.0, 2.0, -1.5, 3.0, 4.0, -5.0;
  return s;
}

double total_energy(const Model& model, const PlantState& s) {
  return model.kinetic_energy(s.eta, s.eta_dot) + model.potential_energy(s.eta);
}

/// Largest |E(t) - E(0)| / E_scale over `seconds` of free motion with period h.
double free_motion_energy_drift(double h, int substeps, double seconds) {
  const Model model{ModelParams{}};
  PlantOptions options;
  options.substeps = substeps;
  Plant plant(model, options, nullptr, nullptr);
  plant.reset(tumbling_state());
  const double e0 = total_energy(model, plant.state());
  const double scale = std::abs(e0) + model.kinetic_energy(plant.state().eta, plant.state().eta_dot);
  double drift = 0.0;
  const int steps = static_cast<int>(std::lround(seconds / h));
  for (int k = 0; k < steps; ++k) {
    plant.step(VectorN::Zero(), h);
    drift = std::max(drift, std::abs(total_energy(model, plant.state()) - e0) / scale);
  }
  return drift;
}

std::string scientific(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3e", x);
  return buffer;
}

class ConstantFunction : public TimeFunction {
 public:
  explicit ConstantFunction(const VectorN& v) : v_(v) {}
  VectorN value(double) const override { return v_; }

 private:
  VectorN v_;
};

class SineFunction : public TimeFunction {
 public:
  VectorN value(double t) const override {
    VectorN v;
    for (int i = 0; i < kDof; ++i) v(i) = 0.3 * std::cos((i + 1) * 0.7 * t);
    return v;
  }
};

TEST(PlantEnergy, GivenFreeMotionFromATumblingStateWhenIntegratedAt1msWith4SubstepsThenEnergyIsConserved) {
  // 3 s of free flight (u = 0, no disturbance): RK4 at 0.25 ms keeps the relative energy error
  // at the rounding floor of the energy evaluation itself.
  const double drift = free_motion_energy_drift(1e-3, 4, 3.0);
  RecordProperty("relative_energy_drift", scientific(drift));
  EXPECT_LT(drift, 1e-12);  // achieved: 2.5e-14 (rounding floor), spec asks ~1e-9
}

TEST(PlantEnergy, GivenLargerStepsThenTheEnergyErrorShrinksAtFourthOrder) {
  // Steps large enough that truncation dominates rounding: halving h divides the error by ~16.
  const double coarse = free_motion_energy_drift(16e-3, 1, 2.048);
  const double fine = free_motion_energy_drift(8e-3, 1, 2.048);
  const double finer = free_motion_energy_drift(4e-3, 1, 2.048);
  RecordProperty("drift_16ms", scientific(coarse));
  RecordProperty("drift_8ms", scientific(fine));
  RecordProperty("drift_4ms", scientific(finer));
  EXPECT_GT(coarse / fine, 12.0);
  EXPECT_LT(coarse / fine, 20.0);
  EXPECT_GT(fine / finer, 12.0);
  EXPECT_LT(fine / finer, 20.0);
}

TEST(PlantEnergy, GivenSubstepsThenAPeriodWithNSubstepsEqualsNPeriodsOfOneSubstep) {
  const Model model{ModelParams{}};
  PlantOptions four;
  four.substeps = 4;
  PlantOptions one;
  one.substeps = 1;
  Plant a(model, four, nullptr, nullptr);
  Plant b(model, one, nullptr, nullptr);
  a.reset(tumbling_state());
  b.reset(tumbling_state());
  const VectorN u = VectorN::Constant(0.2);
  a.step(u, 1e-3);
  for (int s = 0; s < 4; ++s) b.step(u, 0.25e-3);
  EXPECT_LT((a.state().eta - b.state().eta).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((a.state().eta_dot - b.state().eta_dot).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PlantHover, GivenTheHangingPoseAndTheGravityCommandThenThePlantStaysAtRest) {
  const Model model{ModelParams{}};
  Plant plant(model, PlantOptions{}, nullptr, nullptr);
  PlantState s;
  s.eta(2) = 5.0;
  s.eta(6) = kPi / 2.0;  // both links straight down
  plant.reset(s);
  const VectorN u = model.gravity_vector(s.eta);
  for (int k = 0; k < 1000; ++k) plant.step(u, 1e-3);
  EXPECT_NEAR(plant.state().t, 1.0, 1e-12);
  EXPECT_LT((plant.state().eta - s.eta).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(plant.state().eta_dot.cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PlantSaturation, GivenLimitsWhenACommandExceedsThemThenItIsClippedAndReported) {
  const Model model{ModelParams{}};
  PlantOptions options;
  options.actuator_limit(2) = 30.0;
  options.actuator_limit(6) = 1.0;
  Plant plant(model, options, nullptr, nullptr);
  plant.reset(tumbling_state());

  VectorN u = VectorN::Zero();
  u(2) = 50.0;
  u(6) = -3.0;
  u(0) = 1e6;  // unlimited coordinate passes through
  const VectorN applied = plant.step(u, 1e-3);
  EXPECT_TRUE(plant.last_step_saturated());
  EXPECT_EQ(applied(2), 30.0);
  EXPECT_EQ(applied(6), -1.0);
  EXPECT_EQ(applied(0), 1e6);
  EXPECT_EQ(plant.last_applied_command(), applied);
  EXPECT_EQ(plant.saturate(u), applied);

  VectorN inside = VectorN::Zero();
  inside(2) = 29.0;
  inside(6) = 1.0;  // exactly at the limit is not clipping
  EXPECT_EQ(plant.step(inside, 1e-3), inside);
  EXPECT_FALSE(plant.last_step_saturated());
}

TEST(PlantSaturation, GivenTheDefaultOptionsThenNoCommandIsClipped) {
  const Model model{ModelParams{}};
  Plant plant(model, PlantOptions{}, nullptr, nullptr);
  plant.reset(tumbling_state());
  const VectorN u = VectorN::Constant(1e12);
  EXPECT_EQ(plant.step(u, 1e-3), u);
  EXPECT_FALSE(plant.last_step_saturated());
}

TEST(PlantSaturation, GivenASaturatedStepThenTheStateEvolvesUnderTheClippedCommand) {
  const Model model{ModelParams{}};
  PlantOptions limited;
  limited.actuator_limit = VectorN::Constant(2.0);
  Plant a(model, limited, nullptr, nullptr);
  Plant b(model, PlantOptions{}, nullptr, nullptr);
  a.reset(tumbling_state());
  b.reset(tumbling_state());
  const VectorN u = VectorN::Constant(10.0);
  a.step(u, 1e-3);
  b.step(VectorN::Constant(2.0), 1e-3);
  EXPECT_EQ(a.state().eta, b.state().eta);
  EXPECT_EQ(a.state().eta_dot, b.state().eta_dot);
}

TEST(PlantMeasuredAcceleration, GivenAStepThenItEqualsTheTrueAccelerationUnderTheAppliedCommand) {
  const Model model{ModelParams{}};
  const SineFunction disturbance;
  const ConstantFunction force(VectorN::Constant(0.4));
  PlantOptions options;
  options.actuator_limit = VectorN::Constant(5.0);
  Plant plant(model, options, &disturbance, &force);
  plant.reset(tumbling_state());

  // Before the first step u_(-1) = 0.
  EXPECT_EQ(plant.measured_acceleration(),
            plant.acceleration(plant.state().t, plant.state().eta, plant.state().eta_dot, VectorN::Zero()));

  plant.step(VectorN::Constant(9.0), 1e-3);  // clipped to 5
  const PlantState& s = plant.state();
  EXPECT_EQ(plant.measured_acceleration(), plant.acceleration(s.t, s.eta, s.eta_dot, VectorN::Constant(5.0)));
}

TEST(PlantMeasuredAcceleration, GivenForceAndDisturbanceThenAccelerationIsMInverseForcesPlusDelta) {
  const Model model{ModelParams{}};
  const SineFunction disturbance;
  const ConstantFunction force(VectorN::LinSpaced(-1.0, 1.0));
  Plant plant(model, PlantOptions{}, &disturbance, &force);
  StateSampler sampler(81);
  for (int n = 0; n < 50; ++n) {
    const VectorN eta = sampler.eta(), eta_dot = sampler.eta_dot(), u = sampler.eta_dot();
    const double t = 0.1 * n;
    DynamicsTerms terms;
    model.evaluate(eta, eta_dot, &terms);
    // M a = u + f - C eta_dot - G, plus delta in acceleration space.
    const VectorN a = plant.acceleration(t, eta, eta_dot, u);
    const VectorN residual = terms.mass * (a - disturbance.value(t)) -
                             (u + force.value(t) - model.coriolis_vector(eta, eta_dot) -
                              model.gravity_vector(eta));
    EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-11);
  }
}

/// The literal four-stage RK4 of plant.h with every stage evaluated from scratch by
/// Plant::acceleration, at the documented stage times t_s, t_s + dt/2, t_(s+1), t_s = t0 + s dt.
PlantState literal_rk4_period(const Plant& plant, const PlantState& x, const VectorN& u_applied,
                              double h, int n) {
  const double dt = h / n;
  VectorN eta = x.eta, eta_dot = x.eta_dot;
  for (int s = 0; s < n; ++s) {
    const double t = x.t + s * dt;
    const double t_end = x.t + (s + 1) * dt;
    const VectorN k1_x = eta_dot;
    const VectorN k1_v = plant.acceleration(t, eta, eta_dot, u_applied);
    const VectorN k2_x = eta_dot + 0.5 * dt * k1_v;
    const VectorN k2_v = plant.acceleration(t + 0.5 * dt, eta + 0.5 * dt * k1_x, k2_x, u_applied);
    const VectorN k3_x = eta_dot + 0.5 * dt * k2_v;
    const VectorN k3_v = plant.acceleration(t + 0.5 * dt, eta + 0.5 * dt * k2_x, k3_x, u_applied);
    const VectorN k4_x = eta_dot + dt * k3_v;
    const VectorN k4_v = plant.acceleration(t_end, eta + dt * k3_x, k4_x, u_applied);
    eta += (dt / 6.0) * (k1_x + 2.0 * k2_x + 2.0 * k3_x + k4_x);
    eta_dot += (dt / 6.0) * (k1_v + 2.0 * k2_v + 2.0 * k3_v + k4_v);
  }
  PlantState out;
  out.t = x.t + h;
  out.eta = eta;
  out.eta_dot = eta_dot;
  return out;
}

TEST(PlantCaching, GivenForceAndDisturbanceThenStepsEqualTheLiteralRk4WithOrWithoutMeasuring) {
  // step() shares the model terms measured_acceleration() cached at the state, and f and
  // delta_inj between stages at the same time: the result must be the from-scratch RK4 bit for
  // bit, whether or not the acceleration was measured first.
  const Model model{ModelParams{}};
  const SineFunction disturbance;
  const SineFunction force;
  for (const int substeps : {1, 3, 4}) {
    PlantOptions options;
    options.substeps = substeps;
    Plant measured(model, options, &disturbance, &force);
    Plant unmeasured(model, options, &disturbance, &force);
    measured.reset(tumbling_state());
    unmeasured.reset(tumbling_state());
    for (int k = 0; k < 200; ++k) {
      VectorN u;
      for (int i = 0; i < kDof; ++i) u(i) = 3.0 * std::sin(0.05 * k + i);
      const PlantState expected = literal_rk4_period(measured, measured.state(), u, 1e-3, substeps);
      const VectorN a = measured.measured_acceleration();
      EXPECT_EQ(a, measured.acceleration(measured.state().t, measured.state().eta,
                                         measured.state().eta_dot, measured.last_applied_command()));
      measured.step(u, 1e-3);
      unmeasured.step(u, 1e-3);
      ASSERT_EQ(measured.state().t, expected.t) << "substeps " << substeps << " k " << k;
      ASSERT_TRUE(measured.state().eta == expected.eta) << "substeps " << substeps << " k " << k;
      ASSERT_TRUE(measured.state().eta_dot == expected.eta_dot) << "substeps " << substeps << " k " << k;
      ASSERT_TRUE(unmeasured.state().eta == expected.eta) << "substeps " << substeps << " k " << k;
      ASSERT_TRUE(unmeasured.state().eta_dot == expected.eta_dot) << "substeps " << substeps << " k " << k;
    }
  }
}

TEST(PlantDeterminism, GivenIdenticalInputsThenTwoRunsAreBitIdentical) {
  const Model model{ModelParams{}};
  const SineFunction disturbance;
  PlantOptions options;
  // Saturating commands (|u| up to 3 against a limit of 2) from a tumbling state. The limit is
  // small because the arm's links are light: at 20 N m the joints spin up to ~1000 rad/s and
  // the trajectory blows up to NaN near t = 2 s (NaN != NaN would make the comparison vacuous).
  options.actuator_limit = VectorN::Constant(2.0);
  auto run = [&]() {
    Plant plant(model, options, &disturbance, nullptr);
    plant.reset(tumbling_state());
    VectorN checksum = VectorN::Zero();
    for (int k = 0; k < 2000; ++k) {
      VectorN u;
      for (int i = 0; i < kDof; ++i) u(i) = 3.0 * std::sin(0.01 * k + i);
      checksum += plant.step(u, 1e-3) + plant.measured_acceleration();
    }
    return std::make_pair(plant.state(), checksum);
  };
  const auto first = run();
  const auto second = run();
  EXPECT_EQ(first.first.t, second.first.t);
  EXPECT_TRUE(first.first.eta.allFinite()) << first.first.eta.transpose();
  EXPECT_TRUE(first.first.eta == second.first.eta) << first.first.eta.transpose() << "\n"
                                                   << second.first.eta.transpose();
  EXPECT_TRUE(first.first.eta_dot == second.first.eta_dot);
  EXPECT_TRUE(first.second == second.second);
}

TEST(PlantAllocation, GivenAConstructedPlantWhenSteppingAndEvaluatingThenNothingIsAllocated) {
  const Model model{ModelParams{}};
  const SineFunction disturbance;
  const ConstantFunction force(VectorN::Constant(0.1));
  PlantOptions options;
  options.actuator_limit = VectorN::Constant(3.0);
  Plant plant(model, options, &disturbance, &force);
  plant.reset(tumbling_state());
  DynamicsTerms terms;
  const long before = g_allocations.load();
  VectorN sink = VectorN::Zero();
  for (int k = 0; k < 100; ++k) {
    sink += plant.step(VectorN::Constant(5.0), 1e-3);
    sink += plant.measured_acceleration();
    model.evaluate(plant.state().eta, plant.state().eta_dot, &terms);
    sink += terms.acceleration(VectorN::Ones());
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0);
  EXPECT_TRUE(sink.allFinite());
}

TEST(PlantReset, GivenAResetThenTimeStateAndLastCommandAreRestored) {
  const Model model{ModelParams{}};
  PlantOptions options;
  options.actuator_limit = VectorN::Constant(1.0);
  Plant plant(model, options, nullptr, nullptr);
  plant.reset(tumbling_state());
  plant.step(VectorN::Constant(3.0), 1e-3);
  ASSERT_TRUE(plant.last_step_saturated());
  PlantState s = tumbling_state();
  s.t = 2.5;
  plant.reset(s);
  EXPECT_EQ(plant.state().t, 2.5);
  EXPECT_EQ(plant.state().eta, s.eta);
  EXPECT_TRUE(plant.last_applied_command().isZero(0.0));
  EXPECT_FALSE(plant.last_step_saturated());
}

// ---- Options validation. -----------------------------------------------------------------------

std::string message_of(const PlantOptions& o) {
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(PlantOptionsValidation, GivenTheDefaultsThenValid) { EXPECT_NO_THROW(PlantOptions{}.validate()); }

TEST(PlantOptionsValidation, GivenZeroSubstepsThenRejected) {
  PlantOptions o;
  o.substeps = 0;
  EXPECT_EQ(message_of(o), "plant.substeps = 0: must be >= 1");
}

TEST(PlantOptionsValidation, GivenANonPositiveLimitThenRejectedNamingTheCoordinate) {
  PlantOptions o;
  o.actuator_limit(6) = -1.0;
  EXPECT_EQ(message_of(o), "plant.actuator_limit[6] (q1) = -1: must be > 0 (inf = no limit)");
  o.actuator_limit(6) = 0.0;
  EXPECT_EQ(message_of(o), "plant.actuator_limit[6] (q1) = 0: must be > 0 (inf = no limit)");
}

TEST(PlantOptionsValidation, GivenANaNLimitThenRejected) {
  PlantOptions o;
  o.actuator_limit(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message_of(o), "plant.actuator_limit[2] (z) = nan: must be > 0 (inf = no limit)");
}

TEST(PlantOptionsValidation, GivenInvalidOptionsThenThePlantConstructorThrows) {
  const Model model{ModelParams{}};
  PlantOptions o;
  o.substeps = -3;
  EXPECT_THROW(Plant(model, o, nullptr, nullptr), std::invalid_argument);
}

// The coordinate's name is in the message, not in the key a reader reports.
TEST(PlantOptionsValidation, TheErrorCarriesTheKeyWithoutTheCoordinatesName) {
  PlantOptions o;
  o.actuator_limit(3) = 0.0;
  try {
    o.validate();
    FAIL() << "no error";
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.key(), "plant.actuator_limit[3]");
    EXPECT_EQ(e.label(), "phi");
    EXPECT_EQ(e.value(), "0");
    EXPECT_EQ(e.rule(), "must be > 0 (inf = no limit)");
    EXPECT_STREQ(e.what(), "plant.actuator_limit[3] (phi) = 0: must be > 0 (inf = no limit)");
  }
}

}  // namespace
}  // namespace skyarm::dynamics
