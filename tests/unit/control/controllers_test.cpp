// FTSMC, AFTSMC and PT-AFTSMC (docs/algorithm.md §4): each law's command against a direct hand
// evaluation of its formula, the nonsingular continuation, the adaptive schedule, determinism.

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "common/control/controllers.h"

namespace skyarm::control {
namespace {

using dynamics::kDof;
using dynamics::MatrixN;
using dynamics::Model;
using dynamics::ModelParams;

const double kPi = 3.14159265358979323846;

double hsign(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }
double hsig(double x, double a) { return std::pow(std::fabs(x), a) * hsign(x); }
double hsat(double x, double phi) { return std::fabs(x) > phi ? hsign(x) : x / phi; }

ControlInputs random_inputs(std::mt19937* rng) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  ControlInputs in;
  for (int i = 0; i < kDof; ++i) {
    in.eta[i] = 0.6 * U(*rng);
    in.eta_dot[i] = 2.0 * U(*rng);
    const double magnitude = 0.05 + 0.5 * std::fabs(U(*rng));  // |w_i| >= 0.05 > eps_s
    const double direction = U(*rng) > 0 ? 1.0 : -1.0;
    in.eta_d[i] = in.eta[i] + magnitude * direction;
    in.eta_dot_d[i] = U(*rng);
    in.eta_ddot_d[i] = U(*rng);
    in.delta_hat[i] = U(*rng);
    in.S[i] = 0.3 * U(*rng);
  }
  return in;
}

/// u = M0 (v - delta_c) + C0 eta_dot + G0 through the model's separate (non hot-path) API.
VectorN hand_command(const Model& model, const ControlInputs& in, const VectorN& v,
                     Compensation comp) {
  const MatrixN M = model.mass_matrix(in.eta);
  const VectorN bias = model.coriolis_vector(in.eta, in.eta_dot) + model.gravity_vector(in.eta);
  VectorN delta_c = in.delta_hat;
  if (comp == Compensation::kEstimatePlusResidual) delta_c += in.S;
  VectorN u;
  for (int i = 0; i < kDof; ++i) {
    double acc = bias[i];
    for (int j = 0; j < kDof; ++j) acc += M(i, j) * (v[j] - delta_c[j]);
    u[i] = acc;
  }
  return u;
}

/// FTSMC/AFTSMC desired acceleration written out from docs/algorithm.md §4.
VectorN hand_v_fast_terminal(const ControllerParams& p, const ControlInputs& in, double gain,
                             bool adaptive) {
  const double r1 = p.m / p.n, r0 = p.p / p.q;
  VectorN v;
  for (int i = 0; i < kDof; ++i) {
    const double w = in.eta[i] - in.eta_d[i], wd = in.eta_dot[i] - in.eta_dot_d[i];
    const double S2 = wd + p.lambda1 * w + p.lambda2 * hsig(w, r1);
    const double K = adaptive ? gain * hsat(S2, p.phi) : p.c1 * hsign(S2);
    v[i] = in.eta_ddot_d[i] - p.lambda1 * wd - p.lambda2 * r1 * std::pow(std::fabs(w), r1 - 1) * wd -
           K - p.c2 * S2 - p.c3 * hsig(S2, r0);
  }
  return v;
}

/// PT-AFTSMC desired acceleration, outside the continuation radius (plain |w|^-r).
VectorN hand_v_predefined(const ControllerParams& p, const ControlInputs& in, double rho) {
  const double N = kDof;
  const double r = p.m2 / p.n2, hr = r / 2, chi = p.p2 / p.q2;
  const double kappa = kPi * p.n2 / (p.m2 * p.Tc3);
  const double a3 = std::pow(2.0, hr - 1), b3 = std::pow(2.0, -1 - hr) * std::pow(N, hr);
  const double ac = std::pow(2.0, chi / 2 - 1), bc = std::pow(2.0, -1 - chi / 2) * std::pow(N, chi / 2);
  const double g2 = 2.0 / (chi * p.Tc2);
  VectorN v;
  for (int i = 0; i < kDof; ++i) {
    const double w = in.eta[i] - in.eta_d[i], wd = in.eta_dot[i] - in.eta_dot_d[i];
    const double S3 = wd + kappa * (a3 * hsig(w, 1 - r) + b3 * hsig(w, 1 + r));
    v[i] = in.eta_ddot_d[i] -
           kappa * (a3 * (1 - r) * std::pow(std::fabs(w), -r) + b3 * (1 + r) * std::pow(std::fabs(w), r)) * wd -
           rho * hsat(S3, p.phi) - (p.nu + g2) * S3 - g2 * (ac * hsig(S3, 1 - chi) + bc * hsig(S3, 1 + chi));
  }
  return v;
}

void expect_vectors_near(const VectorN& a, const VectorN& b, double rel, const char* what) {
  for (int i = 0; i < kDof; ++i) {
    EXPECT_NEAR(a[i], b[i], rel * (1.0 + std::fabs(b[i]))) << what << "[" << i << "]";
  }
}

class LawFormula : public ::testing::TestWithParam<Compensation> {
 protected:
  Model model_{ModelParams{}};
};

TEST_P(LawFormula, FtsmcCommandEqualsHandEvaluationAtRandomStates) {
  ControllerParams p;
  p.compensation = GetParam();
  auto ctrl = make_controller(Law::kFtsmc, model_, p);
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const ControlInputs in = random_inputs(&rng);
    const ControlOutput out = ctrl->step(in, 1e-3);
    const VectorN v = hand_v_fast_terminal(p, in, p.c1, false);
    expect_vectors_near(out.v, v, 1e-12, "v");
    expect_vectors_near(out.u, hand_command(model_, in, v, p.compensation), 1e-11, "u");
    EXPECT_EQ(out.rho, p.c1);
  }
}

TEST_P(LawFormula, AftsmcCommandEqualsHandEvaluationWithTheCurrentRho) {
  ControllerParams p;
  p.compensation = GetParam();
  auto ctrl = make_controller(Law::kAftsmc, model_, p);
  AdaptiveGain reference_gain(p.adaptive);
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const ControlInputs in = random_inputs(&rng);
    const double rho = reference_gain.rho();
    const ControlOutput out = ctrl->step(in, 0.05);
    const VectorN v = hand_v_fast_terminal(p, in, rho, true);
    EXPECT_EQ(out.rho, rho);  // u_k uses rho_k, then rho_(k+1) is computed
    expect_vectors_near(out.v, v, 1e-12, "v");
    expect_vectors_near(out.u, hand_command(model_, in, v, p.compensation), 1e-11, "u");
    double S2n = 0;
    for (int i = 0; i < kDof; ++i) {
      const double w = in.eta[i] - in.eta_d[i];
      const double S2 = in.eta_dot[i] - in.eta_dot_d[i] + p.lambda1 * w + p.lambda2 * hsig(w, p.m / p.n);
      S2n += S2 * S2;
    }
    EXPECT_NEAR(out.surface_norm, std::sqrt(S2n), 1e-12 * std::sqrt(S2n));
    reference_gain.update(out.surface_norm, 0.05);
  }
  EXPECT_GT(reference_gain.rho(), p.adaptive.rho0);  // the random surfaces are large: rho grew
}

TEST_P(LawFormula, PtAftsmcCommandEqualsHandEvaluationOutsideTheContinuation) {
  ControllerParams p;
  p.compensation = GetParam();
  auto ctrl = make_controller(Law::kPtAftsmc, model_, p);
  AdaptiveGain reference_gain(p.adaptive);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const ControlInputs in = random_inputs(&rng);  // |w_i| >= 0.05 > eps_s
    const double rho = reference_gain.rho();
    const ControlOutput out = ctrl->step(in, 0.05);
    const VectorN v = hand_v_predefined(p, in, rho);
    EXPECT_EQ(out.rho, rho);
    expect_vectors_near(out.v, v, 1e-12, "v");
    expect_vectors_near(out.u, hand_command(model_, in, v, p.compensation), 1e-11, "u");
    reference_gain.update(out.surface_norm, 0.05);
  }
}

TEST_P(LawFormula, PtAftsmcUsesTheContinuationInsideEpsSInBothS3AndV) {
  ControllerParams p;
  p.compensation = GetParam();
  auto ctrl = make_controller(Law::kPtAftsmc, model_, p);
  std::mt19937 rng(4);
  ControlInputs in = random_inputs(&rng);
  const double w0 = 4e-4;  // inside eps_s = 1e-3
  in.eta_d[3] = in.eta[3] - w0;
  const ControlOutput out = ctrl->step(in, 1e-3);
  // Hand evaluation of coordinate 3 with the continuation written out.
  const double r = p.m2 / p.n2, hr = r / 2, chi = p.p2 / p.q2, e = p.eps_s;
  const double kappa = kPi * p.n2 / (p.m2 * p.Tc3);
  const double a3 = std::pow(2.0, hr - 1), b3 = std::pow(2.0, -1 - hr) * std::pow(8.0, hr);
  const double ac = std::pow(2.0, chi / 2 - 1), bc = std::pow(2.0, -1 - chi / 2) * std::pow(8.0, chi / 2);
  const double g2 = 2.0 / (chi * p.Tc2);
  const double wd = in.eta_dot[3] - in.eta_dot_d[3];
  const double cont = (1 + r) * std::pow(e, -r) * w0 - r * std::pow(e, -r - 1) * w0 * w0;
  const double cont_slope = (1 + r) * std::pow(e, -r) - 2 * r * std::pow(e, -r - 1) * w0;
  const double S3 = wd + kappa * (a3 * cont + b3 * hsig(w0, 1 + r));
  const double v3 = in.eta_ddot_d[3] - kappa * (a3 * cont_slope + b3 * (1 + r) * std::pow(w0, r)) * wd -
                    p.adaptive.rho0 * hsat(S3, p.phi) - (p.nu + g2) * S3 -
                    g2 * (ac * hsig(S3, 1 - chi) + bc * hsig(S3, 1 + chi));
  EXPECT_NEAR(out.v[3], v3, 1e-12 * (1 + std::fabs(v3)));
  VectorN v_hand = hand_v_predefined(p, in, p.adaptive.rho0);
  v_hand[3] = v3;
  expect_vectors_near(out.v, v_hand, 1e-12, "v");
}

INSTANTIATE_TEST_SUITE_P(BothCompensations, LawFormula,
                         ::testing::Values(Compensation::kEstimatePlusResidual,
                                           Compensation::kEstimate),
                         [](const auto& info) {
                           return info.param == Compensation::kEstimate ? "Estimate"
                                                                        : "EstimatePlusResidual";
                         });

TEST(Compensation, ModesDifferExactlyByM0TimesS) {
  Model model{ModelParams{}};
  ControllerParams a, b;
  a.compensation = Compensation::kEstimatePlusResidual;
  b.compensation = Compensation::kEstimate;
  std::mt19937 rng(5);
  const ControlInputs in = random_inputs(&rng);
  for (const Law law : {Law::kFtsmc, Law::kAftsmc, Law::kPtAftsmc}) {
    const VectorN ua = make_controller(law, model, a)->step(in, 1e-3).u;
    const VectorN ub = make_controller(law, model, b)->step(in, 1e-3).u;
    const VectorN expected = -model.mass_matrix(in.eta) * in.S;
    expect_vectors_near(ua - ub, expected, 1e-11, to_string(law));
  }
}

// w_i crossing zero at w_dot_i = 5 (attitude coordinate phi, the others on the reference):
// sig^(1-r)'s naive slope (1-r)|w|^-r = 1e4/3 at |w| = 1e-6 would multiply w_dot in v; the
// continuation's slope is at most (1+r) eps_s^-r = 166.7, so
//   |v_3| <= |eta_ddot_d| + kappa (a3 (1+r) eps_s^-r + b3 (1+r) |w|^r) |w_dot|
//            + rho + (nu + g2)|S3| + g2 (a_c |S3|^(1-chi) + b_c |S3|^(1+chi))
// with |S3| <= |w_dot| + kappa (a3 (1+r) eps_s^-r |w| + b3 |w|^(1+r)), about 1.26e3 here.
TEST(NonsingularContinuation, PtAftsmcCommandStaysBoundedAsWCrossesZeroAtNonZeroRate) {
  Model model{ModelParams{}};
  ControllerParams p;
  auto ctrl = make_controller(Law::kPtAftsmc, model, p);
  const double r = p.r(), chi = p.chi(), e = p.eps_s, wd = 5.0;
  const double kappa = kPi * p.n2 / (p.m2 * p.Tc3);
  const double a3 = std::pow(2.0, r / 2 - 1), b3 = std::pow(2.0, -1 - r / 2) * std::pow(8.0, r / 2);
  const double ac = std::pow(2.0, chi / 2 - 1), bc = std::pow(2.0, -1 - chi / 2) * std::pow(8.0, chi / 2);
  const double g2 = 2.0 / (chi * p.Tc2);
  const double slope_bound = kappa * (a3 * (1 + r) * std::pow(e, -r) + b3 * (1 + r) * std::pow(e, r));
  const double S3_bound = wd + kappa * (a3 * (1 + r) * std::pow(e, -r) * e + b3 * std::pow(e, 1 + r));
  const double v_bound = slope_bound * wd + p.adaptive.rho_b + (p.nu + g2) * S3_bound +
                         g2 * (ac * std::pow(S3_bound, 1 - chi) + bc * std::pow(S3_bound, 1 + chi));
  ASSERT_LT(v_bound, 1.3e3);

  ControlInputs in;
  in.eta_dot[3] = wd;  // w_dot_3 = 5, every other coordinate on the reference
  double max_v = 0.0, max_u = 0.0;
  VectorN u_at_zero = VectorN::Zero();
  for (const double w : {-1e-3, -1e-4, -1e-6, -1e-9, -1e-300, 0.0, 1e-300, 1e-12, 1e-9, 1e-6,
                         1e-5, 1e-4, 9.99e-4, 1e-3, 2e-3}) {
    ctrl->reset(0.0);
    in.eta[3] = w;
    const ControlOutput out = ctrl->step(in, 1e-3);
    ASSERT_TRUE(out.u.allFinite()) << w;
    max_v = std::max(max_v, std::fabs(out.v[3]));
    max_u = std::max(max_u, out.u.cwiseAbs().maxCoeff());
    if (w == 0.0) u_at_zero = out.u;
  }
  EXPECT_LE(max_v, v_bound);
  // u = M0 (v - delta_c) + bias with delta_c = 0 here: ||u||_inf <= ||M0||_inf ||v||_inf + ||bias||_inf.
  dynamics::DynamicsTerms terms;
  in.eta[3] = 0.0;
  model.evaluate(in.eta, in.eta_dot, &terms);
  EXPECT_LE(max_u, terms.mass.cwiseAbs().rowwise().sum().maxCoeff() * v_bound * 1.01 +
                       terms.bias.cwiseAbs().maxCoeff() + 1.0);
  // Continuity across w = 0: the command at |w| = 1e-12 is within 1e-6 (relative) of w = 0.
  ctrl->reset(0.0);
  in.eta[3] = 1e-12;
  const VectorN u_tiny = ctrl->step(in, 1e-3).u;
  EXPECT_LT((u_tiny - u_at_zero).norm(), 1e-6 * (1.0 + u_at_zero.norm()));
  // The naive slope term at |w| = 1e-6 is ~1e4 (x w_dot x kappa a3), far above the bound.
  const double naive_term = kappa * a3 * (1 - r) * std::pow(1e-6, -r) * wd;
  EXPECT_GT(naive_term, 15.0 * slope_bound * wd);
  EXPECT_GT(kappa * a3 * (1 - r) * std::pow(1e-12, -r) * wd, 1e4 * v_bound);
}

TEST(Controllers, StepIsBitIdenticalForIdenticalInputs) {
  Model model{ModelParams{}};
  for (const Law law : {Law::kFtsmc, Law::kAftsmc, Law::kPtAftsmc}) {
    auto a = make_controller(law, model, ControllerParams{});
    auto b = make_controller(law, model, ControllerParams{});
    std::mt19937 rng(6);
    for (int k = 0; k < 200; ++k) {
      const ControlInputs in = random_inputs(&rng);
      const ControlOutput oa = a->step(in, 1e-3), ob = b->step(in, 1e-3);
      ASSERT_EQ(std::memcmp(oa.u.data(), ob.u.data(), sizeof(double) * kDof), 0) << to_string(law);
      ASSERT_EQ(std::memcmp(&oa.rho, &ob.rho, sizeof(double)), 0);
    }
    // reset() re-arms: the same sequence again reproduces the same outputs.
    a->reset(0.0);
    b->reset(0.0);
    std::mt19937 rng2(6);
    const ControlInputs in = random_inputs(&rng2);
    EXPECT_EQ(a->step(in, 1e-3).u, b->step(in, 1e-3).u);
  }
}

TEST(Controllers, GivenPrecomputedNominalTermsThenTheCommandIsBitIdenticalToEvaluatingThem) {
  // ControlInputs::nominal_terms (the in-process loop's shared evaluation) vs the controller's
  // own evaluation (the distributed controller): the same bits.
  Model model{ModelParams{}};
  for (const Law law : {Law::kFtsmc, Law::kAftsmc, Law::kPtAftsmc}) {
    auto own = make_controller(law, model, ControllerParams{});
    auto shared = make_controller(law, model, ControllerParams{});
    std::mt19937 rng(7);
    dynamics::DynamicsTerms terms;
    for (int k = 0; k < 200; ++k) {
      const ControlInputs in = random_inputs(&rng);
      ControlInputs in_shared = in;
      model.evaluate(in.eta, in.eta_dot, &terms);
      in_shared.nominal_terms = &terms;
      const ControlOutput oa = own->step(in, 1e-3), ob = shared->step(in_shared, 1e-3);
      ASSERT_EQ(std::memcmp(oa.u.data(), ob.u.data(), sizeof(double) * kDof), 0) << to_string(law);
      ASSERT_EQ(std::memcmp(&oa.rho, &ob.rho, sizeof(double)), 0);
    }
  }
}

TEST(Controllers, ResetRearmsTheAdaptiveGainAndRecordsT0) {
  Model model{ModelParams{}};
  auto ctrl = make_controller(Law::kPtAftsmc, model, ControllerParams{});
  ControlInputs in;
  in.eta_d.setConstant(1.0);  // large surface: rho grows
  for (int k = 0; k < 1000; ++k) ctrl->step(in, 1e-3);
  EXPECT_GT(ctrl->step(in, 1e-3).rho, 2.0);
  ctrl->reset(3.5);
  EXPECT_EQ(ctrl->t0(), 3.5);
  EXPECT_EQ(ctrl->step(in, 1e-3).rho, 1.0);
}

TEST(Controllers, MakeControllerValidates) {
  Model model{ModelParams{}};
  ControllerParams p;
  p.Tc2 = -1.0;
  try {
    make_controller(Law::kPtAftsmc, model, p);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "controller.Tc2 = -1: must be > 0");
  }
}

TEST(Controllers, LawNamesRoundTrip) {
  for (const Law law : {Law::kFtsmc, Law::kAftsmc, Law::kPtAftsmc}) {
    EXPECT_EQ(parse_law(to_string(law)), law);
    Model model{ModelParams{}};
    EXPECT_EQ(make_controller(law, model, ControllerParams{})->law(), law);
  }
  EXPECT_STREQ(to_string(Law::kPtAftsmc), "pt-aftsmc");
  EXPECT_FALSE(parse_law("PT-AFTSMC").has_value());
  EXPECT_FALSE(parse_law("").has_value());
  EXPECT_FALSE(parse_law("pid").has_value());
}

TEST(AftsmcSettlingBound, MatchesTheorem2Formula) {
  ControllerParams p;  // p = 1, q = 3 -> e = 2/3; c2 = c3 = 0.2
  const double e = 2.0 / 3.0, V0 = 12.5;
  const double expected = 1.0 / (2 * 0.2 * (1 - e)) *
                          std::log((2 * 0.2 * std::pow(V0, 1 - e) + std::pow(2.0, e) * 0.2) /
                                   (std::pow(2.0, e) * 0.2));
  EXPECT_NEAR(aftsmc_settling_bound(p, V0), expected, 1e-12 * expected);
  EXPECT_EQ(aftsmc_settling_bound(p, 0.0), 0.0);
  EXPECT_LT(aftsmc_settling_bound(p, 1.0), aftsmc_settling_bound(p, 100.0));
  EXPECT_THROW(aftsmc_settling_bound(p, -1.0), std::invalid_argument);
  EXPECT_THROW(aftsmc_settling_bound(p, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace skyarm::control
