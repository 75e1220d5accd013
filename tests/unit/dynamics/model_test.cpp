/// Properties of the Euler-Lagrange model (docs/algorithm.md §1): M matches the per-body Jacobian
/// sum, is symmetric positive definite, its AutoDiff partials are exact, M_dot - 2C is skew,
/// G = dU/deta, and parameter validation names the key, the value and the rule.

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include "common/dynamics/inertia_blocks.h"
#include "common/dynamics/kinematics.h"
#include "common/dynamics/model.h"
#include "tests/unit/dynamics/reference_model.h"
#include "tests/unit/dynamics/test_states.h"

namespace skyarm::dynamics {
namespace {

using testing::kPi;
using testing::StateSampler;

constexpr int kSamples = 200;

double total_mass(const ModelParams& p) { return p.airframe_mass + p.link_mass[0] + p.link_mass[1]; }

/// max |A_ij - B_ij| / max(1, max |B_ij|).
double relative_error(const MatrixN& A, const MatrixN& B) {
  return (A - B).cwiseAbs().maxCoeff() / std::max(1.0, B.cwiseAbs().maxCoeff());
}
double relative_error(const VectorN& a, const VectorN& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

std::string message_of(const ModelParams& p) {
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(MassMatrix, GivenRandomStatesWhenEvaluatedThenEqualsTheLiteralPerBodyJacobianSum) {
  const ModelParams params;
  const Model model(params);
  StateSampler sampler(11);
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    EXPECT_LT(relative_error(model.mass_matrix(eta), testing::reference_mass_matrix(params, eta)), 1e-14)
        << "eta = " << eta.transpose();
  }
}

TEST(MassMatrix, GivenTheReferenceMapsThenQEqualsRbTransposeT) {
  StateSampler sampler(12);
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const Eigen::Matrix3d Q = testing::reference_rotation(eta).transpose() * testing::reference_T(eta);
    EXPECT_LT((Q - testing::reference_Q(eta)).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(MassMatrix, GivenRandomStatesWithinTheThetaRangeThenSymmetricPositiveDefinite) {
  const Model model{ModelParams{}};
  StateSampler sampler(13);
  double smallest = std::numeric_limits<double>::infinity();
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const MatrixN M = model.mass_matrix(eta);
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-15 * M.cwiseAbs().maxCoeff());
    const Eigen::SelfAdjointEigenSolver<MatrixN> eig(M);
    ASSERT_EQ(eig.info(), Eigen::Success);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << "eta = " << eta.transpose();
    smallest = std::min(smallest, eig.eigenvalues().minCoeff());
    EXPECT_EQ(Eigen::LLT<MatrixN>(M).info(), Eigen::Success);
  }
  // The arm's own inertia about the joint axis bounds the spectrum from below.
  EXPECT_GT(smallest, 1e-4);
}

TEST(MassMatrix, GivenAnyStateThenTheTranslationalBlockIsTotalMassTimesIdentity) {
  const ModelParams params;
  const Model model(params);
  StateSampler sampler(14);
  for (int n = 0; n < kSamples; ++n) {
    const MatrixN M = model.mass_matrix(sampler.eta());
    EXPECT_TRUE((M.topLeftCorner<3, 3>() == total_mass(params) * Eigen::Matrix3d::Identity()));
  }
}

TEST(MassMatrix, GivenStatesThatDifferOnlyInPositionThenMIsIdentical) {
  const Model model{ModelParams{}};
  StateSampler sampler(15);
  for (int n = 0; n < 20; ++n) {
    VectorN a = sampler.eta();
    VectorN b = a;
    b.head<3>() = sampler.eta().head<3>();
    EXPECT_EQ(model.mass_matrix(a), model.mass_matrix(b));
  }
}

TEST(MassMatrixPartials, GivenRandomStatesThenAutoDiffAgreesWithCentralFiniteDifferences) {
  const Model model{ModelParams{}};
  StateSampler sampler(21);
  const double step = 1e-6;
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const auto partials = model.mass_matrix_partials(eta);
    for (int i = 0; i < kDof; ++i) {
      VectorN plus = eta, minus = eta;
      plus(i) += step;
      minus(i) -= step;
      const MatrixN fd = (model.mass_matrix(plus) - model.mass_matrix(minus)) / (2.0 * step);
      EXPECT_LT((partials[i] - fd).cwiseAbs().maxCoeff(), 1e-6) << "coordinate " << kCoordinateNames[i];
    }
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(partials[i].isZero(0.0));
  }
}

TEST(MassMatrixPartials, GivenTheYawIdentityThenItMatchesAFullAutoDiffPassIncludingPsi) {
  // The hot path derives dM/dpsi from dM_tr/dpsi = S(e_z) M_tr. Check it against AutoDiff with
  // psi as a sixth active variable.
  using Ad6 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 5, 1>>;
  const ModelParams params;
  const Model model(params);
  StateSampler sampler(22);
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const Ad6 phi(eta(3), 5, 0), theta(eta(4), 5, 1), psi(eta(5), 5, 2);
    Eigen::Matrix<Ad6, kNumJoints, 1> q;
    q << Ad6(eta(6), 5, 3), Ad6(eta(7), 5, 4);
    detail::InertiaBlocks<Ad6> blocks;
    detail::inertia_blocks(params, phi, theta, psi, q, &blocks);
    const MatrixN dpsi = model.mass_matrix_partials(eta)[5];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < detail::kRot; ++c) {
        EXPECT_NEAR(dpsi(r, 3 + c), blocks.coupling(r, c).derivatives()(2), 1e-14);
      }
    }
    for (int a = 0; a < detail::kRot; ++a) {
      for (int c = 0; c < detail::kRot; ++c) {
        EXPECT_NEAR(blocks.rotational(a, c).derivatives()(2), 0.0, 1e-14);
        EXPECT_EQ(dpsi(3 + a, 3 + c), 0.0);
      }
    }
    EXPECT_NEAR(blocks.arm_height_moment.derivatives()(2), 0.0, 1e-15);
  }
}

TEST(MassMatrixPartials, GivenRandomStatesThenTheSplitHotPathEqualsTheGenericTemplateWithSixLanes) {
  // The hot path runs its own (split-lane) AutoDiff over (phi, theta, q); the generic template
  // of inertia_blocks.h, with every rotational coordinate active, is the reference.
  using Ad6 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 5, 1>>;
  const ModelParams params;
  const Model model(params);
  StateSampler sampler(23);
  const int lane_of_eta[kDof] = {-1, -1, -1, 0, 1, 2, 3, 4};
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const Ad6 phi(eta(3), 5, 0), theta(eta(4), 5, 1), psi(eta(5), 5, 2);
    Eigen::Matrix<Ad6, kNumJoints, 1> q;
    q << Ad6(eta(6), 5, 3), Ad6(eta(7), 5, 4);
    detail::InertiaBlocks<Ad6> blocks;
    detail::inertia_blocks(params, phi, theta, psi, q, &blocks);
    const auto partials = model.mass_matrix_partials(eta);
    const MatrixN M = model.mass_matrix(eta);
    for (int i = 3; i < kDof; ++i) {
      const int lane = lane_of_eta[i];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < detail::kRot; ++c) {
          EXPECT_NEAR(partials[i](r, 3 + c), blocks.coupling(r, c).derivatives()(lane), 1e-14);
          EXPECT_NEAR(M(r, 3 + c), blocks.coupling(r, c).value(), 1e-15);
        }
      }
      for (int a = 0; a < detail::kRot; ++a) {
        for (int c = 0; c < detail::kRot; ++c) {
          EXPECT_NEAR(partials[i](3 + a, 3 + c), blocks.rotational(a, c).derivatives()(lane), 1e-14);
          EXPECT_NEAR(M(3 + a, 3 + c), blocks.rotational(a, c).value(), 1e-15);
        }
      }
    }
    // G from the same pass: g times the derivatives of the height moment.
    const VectorN G = model.gravity_vector(eta);
    for (int i = 3; i < kDof; ++i) {
      EXPECT_NEAR(G(i), params.gravity * blocks.arm_height_moment.derivatives()(lane_of_eta[i]), 1e-13);
    }
  }
}

TEST(Coriolis, GivenRandomStatesThenMDotMinusTwoCIsSkewSymmetric) {
  const Model model{ModelParams{}};
  StateSampler sampler(31);
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const VectorN eta_dot = sampler.eta_dot();
    const auto partials = model.mass_matrix_partials(eta);
    MatrixN M_dot = MatrixN::Zero();
    for (int i = 0; i < kDof; ++i) M_dot += eta_dot(i) * partials[i];
    const MatrixN N = M_dot - 2.0 * model.coriolis_matrix(eta, eta_dot);
    const double scale = std::max(1.0, M_dot.cwiseAbs().maxCoeff());
    EXPECT_LT((N + N.transpose()).cwiseAbs().maxCoeff() / scale, 1e-12);
    // Equivalently eta_dot^T (M_dot - 2C) eta_dot = 0 for any eta_dot.
    const VectorN v = sampler.eta_dot();
    EXPECT_LT(std::abs(v.dot(N * v)) / scale, 1e-12);
  }
}

TEST(Coriolis, GivenRandomStatesThenCoriolisVectorEqualsCoriolisMatrixTimesEtaDot) {
  const Model model{ModelParams{}};
  StateSampler sampler(32);
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const VectorN eta_dot = sampler.eta_dot();
    const VectorN expected = model.coriolis_matrix(eta, eta_dot) * eta_dot;
    EXPECT_LT(relative_error(model.coriolis_vector(eta, eta_dot), expected), 1e-13);
  }
}

TEST(Coriolis, GivenRandomStatesThenTheNewtonEulerFormEqualsTheChristoffelReference) {
  // The hot path's C eta_dot (Newton-Euler over the bodies, no derivative of M) against the
  // Christoffel form M_dot eta_dot - 0.5 d/deta (eta_dot^T M eta_dot) with the AutoDiff
  // partials, coordinate by coordinate, over random states and also large rates.
  const Model model{ModelParams{}};
  StateSampler sampler(34);
  double worst = 0.0;
  for (int n = 0; n < 2 * kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const VectorN eta_dot = (n % 2 == 0 ? 1.0 : 20.0) * sampler.eta_dot();
    const VectorN reference = model.christoffel_coriolis_vector(eta, eta_dot);
    const VectorN fast = model.coriolis_vector(eta, eta_dot);
    const double scale = std::max(1e-300, reference.cwiseAbs().maxCoeff());
    const double err = (fast - reference).cwiseAbs().maxCoeff() / scale;
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-12) << "eta = " << eta.transpose() << ", eta_dot = " << eta_dot.transpose();
  }
  // Far from either bound: the two forms differ by rounding only.
  EXPECT_LT(worst, 1e-13);
}

TEST(Coriolis, GivenScaledParametersThenTheNewtonEulerFormEqualsTheChristoffelReference) {
  // Model-error mode runs the hot path on scaled parameters; a link inertia with all three
  // axes non-zero exercises the x-z coupling of the link inertia.
  ModelParams params = ModelParams{}.scaled(1.7, 0.3);
  params.link_inertia[0] = Eigen::Vector3d(0.002, 0.004, 0.003);
  params.link_length[1] = 0.4;
  const Model model(params);
  StateSampler sampler(35);
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const VectorN eta_dot = sampler.eta_dot();
    const VectorN reference = model.christoffel_coriolis_vector(eta, eta_dot);
    const double scale = reference.cwiseAbs().maxCoeff();
    EXPECT_LT((model.coriolis_vector(eta, eta_dot) - reference).cwiseAbs().maxCoeff() / scale, 1e-12);
  }
}

TEST(Coriolis, GivenOneRateAtATimeThenTheNewtonEulerFormEqualsTheChristoffelReference) {
  // Each rate alone (the pure centripetal terms, Christoffel symbols Gamma_kii) and each pair
  // (the Coriolis cross terms Gamma_kij), so a wrong single term cannot hide in a sum.
  const Model model{ModelParams{}};
  StateSampler sampler(36);
  for (int n = 0; n < 10; ++n) {
    const VectorN eta = sampler.eta();
    for (int i = 0; i < kDof; ++i) {
      for (int j = i; j < kDof; ++j) {
        VectorN eta_dot = VectorN::Zero();
        eta_dot(i) = 1.3;
        eta_dot(j) += -0.7;
        const VectorN reference = model.christoffel_coriolis_vector(eta, eta_dot);
        const VectorN fast = model.coriolis_vector(eta, eta_dot);
        EXPECT_LT((fast - reference).cwiseAbs().maxCoeff() / std::max(1e-3, reference.cwiseAbs().maxCoeff()),
                  1e-12)
            << "rates " << kCoordinateNames[i] << ", " << kCoordinateNames[j];
      }
    }
  }
}

TEST(Coriolis, GivenZeroRatesThenCoriolisVanishes) {
  const Model model{ModelParams{}};
  StateSampler sampler(33);
  const VectorN eta = sampler.eta();
  EXPECT_TRUE(model.coriolis_vector(eta, VectorN::Zero()).isZero(0.0));
  EXPECT_TRUE(model.christoffel_coriolis_vector(eta, VectorN::Zero()).isZero(0.0));
  EXPECT_TRUE(model.coriolis_matrix(eta, VectorN::Zero()).isZero(0.0));
}

TEST(Gravity, GivenRandomStatesThenGEqualsFiniteDifferencesOfThePotential) {
  const Model model{ModelParams{}};
  StateSampler sampler(41);
  const double step = 1e-6;
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const VectorN G = model.gravity_vector(eta);
    for (int i = 0; i < kDof; ++i) {
      VectorN plus = eta, minus = eta;
      plus(i) += step;
      minus(i) -= step;
      const double fd = (model.potential_energy(plus) - model.potential_energy(minus)) / (2.0 * step);
      EXPECT_NEAR(G(i), fd, 1e-6) << "coordinate " << kCoordinateNames[i];
    }
  }
}

TEST(Gravity, GivenRandomStatesThenPotentialMatchesTheLiteralSumOverBodies) {
  const ModelParams params;
  const Model model(params);
  StateSampler sampler(42);
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    EXPECT_NEAR(model.potential_energy(eta), testing::reference_potential_energy(params, eta), 1e-12);
  }
}

TEST(Gravity, GivenHoverWithTheArmHangingDownThenGIsTheWeightOnZOnly) {
  const ModelParams params;
  const Model model(params);
  VectorN eta = VectorN::Zero();
  eta(6) = kPi / 2.0;  // Ry(pi/2) e_x = -e_z: link 1 points straight down, link 2 continues it
  VectorN expected = VectorN::Zero();
  expected(2) = params.gravity * total_mass(params);
  EXPECT_LT(relative_error(model.gravity_vector(eta), expected), 1e-15);
}

TEST(Gravity, GivenHoverWithTheArmHorizontalThenPitchAndJointTorquesEqualTheArmMoment) {
  const ModelParams params;
  const Model model(params);
  const double l1 = params.link_length[0], l2 = params.link_length[1];
  const double m1 = params.link_mass[0], m2 = params.link_mass[1];
  const double g = params.gravity;
  const VectorN G = model.gravity_vector(VectorN::Zero());
  VectorN expected = VectorN::Zero();
  expected(2) = g * total_mass(params);
  expected(4) = -g * (m1 * l1 / 2 + m2 * (l1 + l2 / 2));  // theta
  expected(6) = expected(4);                               // q1 (same axis)
  expected(7) = -g * m2 * l2 / 2;                          // q2
  EXPECT_LT(relative_error(G, expected), 1e-15);
}

TEST(Energy, GivenAStateThenKineticEnergyIsHalfTheQuadraticForm) {
  const Model model{ModelParams{}};
  StateSampler sampler(51);
  const VectorN eta = sampler.eta();
  const VectorN eta_dot = sampler.eta_dot();
  EXPECT_DOUBLE_EQ(model.kinetic_energy(eta, eta_dot),
                   0.5 * eta_dot.dot(model.mass_matrix(eta) * eta_dot));
  EXPECT_GT(model.kinetic_energy(eta, eta_dot), 0.0);
}

TEST(Evaluate, GivenRandomStatesThenTermsMatchTheIndividualFunctions) {
  const Model model{ModelParams{}};
  StateSampler sampler(61);
  DynamicsTerms terms;
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const VectorN eta_dot = sampler.eta_dot();
    model.evaluate(eta, eta_dot, &terms);
    EXPECT_LT(relative_error(terms.mass, model.mass_matrix(eta)), 1e-15);
    const VectorN bias = model.coriolis_vector(eta, eta_dot) + model.gravity_vector(eta);
    EXPECT_LT(relative_error(terms.bias, bias), 1e-15);
    ASSERT_TRUE(terms.mass_solver.positive_definite());
    const VectorN u = sampler.eta_dot();
    const VectorN a = terms.acceleration(u);
    EXPECT_LT(relative_error(terms.mass * a + terms.bias, u), 1e-12);
  }
}

TEST(MassSolver, GivenRandomStatesThenTheBlockSolveEqualsADenseLdlt) {
  const Model model{ModelParams{}};
  StateSampler sampler(62);
  MassSolver solver;
  for (int n = 0; n < kSamples; ++n) {
    const MatrixN M = model.mass_matrix(sampler.eta());
    solver.compute(M);
    ASSERT_TRUE(solver.positive_definite());
    const VectorN b = sampler.eta_dot() * 10.0;
    const VectorN expected = M.ldlt().solve(b);
    EXPECT_LT((solver.solve(b) - expected).norm() / expected.norm(), 1e-12) << "sample " << n;
  }
}

TEST(MassSolver, GivenAScaledModelThenTheSolveStillEqualsADenseLdlt) {
  const Model model{ModelParams{}.scaled(7.0, 0.01)};
  StateSampler sampler(63);
  MassSolver solver;
  for (int n = 0; n < kSamples; ++n) {
    const MatrixN M = model.mass_matrix(sampler.eta());
    solver.compute(M);
    ASSERT_TRUE(solver.positive_definite());
    const VectorN b = sampler.eta_dot();
    const VectorN expected = M.ldlt().solve(b);
    EXPECT_LT((solver.solve(b) - expected).norm() / expected.norm(), 1e-12) << "sample " << n;
  }
}

TEST(MassSolver, GivenAnIndefiniteOrNaNMatrixThenNotPositiveDefinite) {
  const Model model{ModelParams{}};
  MassSolver solver;
  MatrixN M = model.mass_matrix(VectorN::Zero());
  solver.compute(M);
  EXPECT_TRUE(solver.positive_definite());
  MatrixN indefinite = M;
  indefinite(7, 7) = -1.0;
  solver.compute(indefinite);
  EXPECT_FALSE(solver.positive_definite());
  MatrixN not_a_number = M;
  not_a_number(4, 4) = std::numeric_limits<double>::quiet_NaN();
  solver.compute(not_a_number);
  EXPECT_FALSE(solver.positive_definite());
  MatrixN zero_mass = M;
  zero_mass(0, 0) = zero_mass(1, 1) = zero_mass(2, 2) = 0.0;
  solver.compute(zero_mass);
  EXPECT_FALSE(solver.positive_definite());
}

// ---- Validation: one test per rule, the message names the key and the value. -----------------

TEST(ModelParamsValidation, GivenTheDefaultsThenValid) { EXPECT_NO_THROW(ModelParams{}.validate()); }

TEST(ModelParamsValidation, GivenNegativeLinkMassThenRejectedWithKeyValueAndRule) {
  ModelParams p;
  p.link_mass[1] = -0.5;
  EXPECT_EQ(message_of(p), "model.link_mass[1] = -0.5: must be > 0");
}

TEST(ModelParamsValidation, GivenZeroAirframeMassThenRejected) {
  ModelParams p;
  p.airframe_mass = 0.0;
  EXPECT_EQ(message_of(p), "model.airframe_mass = 0: must be > 0");
}

TEST(ModelParamsValidation, GivenZeroLinkLengthThenRejected) {
  ModelParams p;
  p.link_length[0] = 0.0;
  EXPECT_EQ(message_of(p), "model.link_length[0] = 0: must be > 0");
}

TEST(ModelParamsValidation, GivenZeroAirframeInertiaThenRejected) {
  ModelParams p;
  p.airframe_inertia(2) = 0.0;
  EXPECT_EQ(message_of(p), "model.airframe_inertia[2] = 0: must be > 0");
}

TEST(ModelParamsValidation, GivenNegativeLinkInertiaThenRejectedButZeroIsAllowed) {
  ModelParams p;
  p.link_inertia[0](0) = 0.0;  // the default's zero about the long axis
  EXPECT_NO_THROW(p.validate());
  p.link_inertia[1](2) = -0.001;
  EXPECT_EQ(message_of(p), "model.link_inertia[1][2] = -0.001: must be >= 0");
}

TEST(ModelParamsValidation, GivenNegativeGravityThenRejectedButZeroIsAllowed) {
  ModelParams p;
  p.gravity = 0.0;
  EXPECT_NO_THROW(p.validate());
  p.gravity = -9.81;
  EXPECT_EQ(message_of(p), "model.gravity = -9.81: must be >= 0");
}

TEST(ModelParamsValidation, GivenNonFiniteNumbersThenRejectedAsNotFinite) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  {
    ModelParams p;
    p.gravity = inf;
    EXPECT_EQ(message_of(p), "model.gravity = inf: must be finite");
  }
  {
    ModelParams p;
    p.airframe_mass = nan;
    EXPECT_EQ(message_of(p), "model.airframe_mass = nan: must be finite");
  }
  {
    ModelParams p;
    p.airframe_inertia(0) = -inf;
    EXPECT_EQ(message_of(p), "model.airframe_inertia[0] = -inf: must be finite");
  }
  {
    ModelParams p;
    p.link_inertia[0](1) = nan;
    EXPECT_EQ(message_of(p), "model.link_inertia[0][1] = nan: must be finite");
  }
  {
    ModelParams p;
    p.link_length[1] = inf;
    EXPECT_EQ(message_of(p), "model.link_length[1] = inf: must be finite");
  }
}

TEST(ModelParamsValidation, GivenInvalidParamsThenTheModelConstructorThrows) {
  ModelParams p;
  p.link_mass[0] = 0.0;
  EXPECT_THROW(Model{p}, std::invalid_argument);
}

TEST(ModelParamsScaled, GivenScalesThenMassesAndInertiasScaleAndGeometryDoesNot) {
  const ModelParams p;
  const ModelParams s = p.scaled(1.5, 0.5);
  EXPECT_DOUBLE_EQ(s.airframe_mass, 3.0);
  EXPECT_DOUBLE_EQ(s.link_mass[0], 0.75);
  EXPECT_DOUBLE_EQ(s.link_mass[1], 0.75);
  EXPECT_EQ(s.airframe_inertia, 0.5 * p.airframe_inertia);
  EXPECT_EQ(s.link_inertia[0], 0.5 * p.link_inertia[0]);
  EXPECT_EQ(s.link_inertia[1], 0.5 * p.link_inertia[1]);
  EXPECT_EQ(s.link_length, p.link_length);
  EXPECT_EQ(s.gravity, p.gravity);
  EXPECT_NO_THROW(s.validate());
}

TEST(ModelParamsScaled, GivenEqualScalesThenMAndGScaleByThatFactor) {
  const ModelParams p;
  const Model nominal(p);
  const Model scaled(p.scaled(0.7, 0.7));
  StateSampler sampler(71);
  for (int n = 0; n < 20; ++n) {
    const VectorN eta = sampler.eta();
    EXPECT_LT(relative_error(scaled.mass_matrix(eta), 0.7 * nominal.mass_matrix(eta)), 1e-15);
    EXPECT_LT(relative_error(scaled.gravity_vector(eta), 0.7 * nominal.gravity_vector(eta)), 1e-15);
  }
}

TEST(ModelParamsScaled, GivenUnitScalesThenTheCopyIsIdentical) {
  const ModelParams p;
  const ModelParams s = p.scaled(1.0, 1.0);
  const Model a(p), b(s);
  const VectorN eta = StateSampler(72).eta();
  EXPECT_EQ(a.mass_matrix(eta), b.mass_matrix(eta));
}

TEST(ModelParamsScaled, GivenNonPositiveOrNonFiniteScalesThenRejectedWithTheKey) {
  const ModelParams p;
  try {
    (void)p.scaled(0.0, 1.0);
    FAIL() << "mass_scale = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "mass_scale = 0: must be > 0");
  }
  try {
    (void)p.scaled(1.0, std::numeric_limits<double>::quiet_NaN());
    FAIL() << "inertia_scale = nan accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "inertia_scale = nan: must be finite");
  }
  EXPECT_THROW((void)p.scaled(1.0, -2.0), std::invalid_argument);
}

}  // namespace
}  // namespace skyarm::dynamics

namespace skyarm::dynamics {
namespace {

// body_poses() (kinematics.h): the display kinematics are the model's own. The centres of mass it returns
// give the model's potential energy, the links form a chain (link 1's distal end is link 2's
// joint, link 1's joint is the airframe's centre), and the rotations are proper.
TEST(BodyPoses, GivenRandomStatesThenTheyGiveTheModelsPotentialEnergyAndAClosedChain) {
  const ModelParams params;
  const Model model(params);
  testing::StateSampler sampler(31);
  for (int n = 0; n < kSamples; ++n) {
    const VectorN eta = sampler.eta();
    const auto poses = body_poses(params, eta);
    double u = params.airframe_mass * poses[0].position.z();
    for (int j = 0; j < kNumJoints; ++j) u += params.link_mass[j] * poses[1 + j].position.z();
    EXPECT_NEAR(params.gravity * u, model.potential_energy(eta), 1e-9 * std::max(1.0, std::abs(u)))
        << "eta = " << eta.transpose();
    EXPECT_LT((poses[0].position - eta.head<3>()).norm(), 1e-15);
    for (int k = 0; k < 1 + kNumJoints; ++k) {
      EXPECT_LT((poses[k].rotation.transpose() * poses[k].rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR(poses[k].rotation.determinant(), 1.0, 1e-12);
    }
    const auto end_of = [&](int j, double sign) {  // joint (-1) or distal end (+1) of link j
      return Eigen::Vector3d(poses[1 + j].position +
                             sign * 0.5 * params.link_length[j] * poses[1 + j].rotation.col(0));
    };
    EXPECT_LT((end_of(0, -1.0) - poses[0].position).norm(), 1e-12);
    EXPECT_LT((end_of(0, 1.0) - end_of(1, -1.0)).norm(), 1e-12);
    // Each link turns about the airframe's y axis (the joints' axis).
    EXPECT_LT((poses[1].rotation.col(1) - poses[0].rotation.col(1)).norm(), 1e-12);
  }
}

TEST(BodyPoses, GivenTheHoverPoseThenTheArmHangsAlongBodyXWithQZero) {
  const ModelParams params;
  const Model model(params);
  VectorN eta = VectorN::Zero();
  eta(0) = 1.0;
  eta(2) = 5.0;
  const auto poses = body_poses(params, eta);
  EXPECT_NEAR(poses[1].position.x(), 1.0 + 0.5 * params.link_length[0], 1e-15);
  EXPECT_NEAR(poses[2].position.x(), 1.0 + params.link_length[0] + 0.5 * params.link_length[1], 1e-15);
  EXPECT_NEAR(poses[2].position.z(), 5.0, 1e-15);
}

}  // namespace
}  // namespace skyarm::dynamics
