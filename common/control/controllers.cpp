/// @file
/// FTSMC, AFTSMC and PT-AFTSMC (docs/algorithm.md §4, §6 step 3). The formulas are in
/// controllers.h; this file evaluates them elementwise on fixed-size vectors (no allocation).
///
/// Decisions where the spec is silent:
/// - FTSMC has no adaptive gain; it reports rho = c1 and its step() does not advance anything.
/// - The nonsingular continuation (radius eps_s) replaces sig^(1-r) in S3 and its derivative
///   in v together, so v stays the exact time derivative of the S3 that is driven to zero.
/// - diag(|w|^(r1-1)) in FTSMC/AFTSMC is bounded (r1 > 1) and used as written; at w_i = 0 it
///   is 0.
/// - Powers are fused where exact (|x|^(1-a) = |x| / |x|^a, one pow per coordinate and term
///   pair); results match the plain formulas to ~1e-15 relative and are deterministic.
///
/// Compensation trade-off (docs/algorithm.md §4). kEstimatePlusResidual (the paper's u1) subtracts
/// delta_hat + S; with S = delta - delta_hat this cancels delta exactly in continuous time, and
/// in measured-acceleration mode delta_hat + S is the raw one-step disturbance measurement, so
/// the observer's estimate cancels out of the command. Under model error it closes a loop on
/// the previous command (u_k depends on (I - M0 M_true^-1) u_(k-1)), unstable when the true
/// inertia is below half the nominal. kEstimate (delta_hat only) stays stable there but tracks
/// worse while the estimate converges.

#include "common/control/controllers.h"

#include <cmath>
#include <stdexcept>

#include "common/control/functions.h"

namespace skyarm::control {

using dynamics::kDof;

constexpr double kPi = 3.14159265358979323846;

const char* to_string(Law law) {
  switch (law) {
    case Law::kFtsmc:
      return "ftsmc";
    case Law::kAftsmc:
      return "aftsmc";
    case Law::kPtAftsmc:
      return "pt-aftsmc";
  }
  return "unknown";
}

std::optional<Law> parse_law(const std::string& name) {
  if (name == "ftsmc") return Law::kFtsmc;
  if (name == "aftsmc") return Law::kAftsmc;
  if (name == "pt-aftsmc") return Law::kPtAftsmc;
  return std::nullopt;
}

Controller::Controller(const dynamics::Model& nominal, const ControllerParams& params)
    : nominal_(nominal), params_(params) {
  params_.validate();
  nominal_.evaluate(VectorN::Zero(), VectorN::Zero(), &terms_);
}

VectorN Controller::command_from_acceleration(const ControlInputs& in, const VectorN& v) {
  const dynamics::DynamicsTerms* terms = in.nominal_terms;
  if (terms == nullptr) {
    nominal_.evaluate(in.eta, in.eta_dot, &terms_);
    terms = &terms_;
  }
  // u = M0 (v - alpha - delta_c) = M0 (v - delta_c) + C0 eta_dot + G0.
  VectorN v_minus_delta_c = v - in.delta_hat;
  if (params_.compensation == Compensation::kEstimatePlusResidual) v_minus_delta_c -= in.S;
  return terms->mass * v_minus_delta_c + terms->bias;
}

namespace {

/// FTSMC (eq. 58, K = c1 sign(S2)) and AFTSMC (Theorem 2, K = rho Sat(S2)):
///     S2 = w_dot + lambda1 w + lambda2 sig^r1(w)
///     v  = eta_ddot_d - lambda1 w_dot - lambda2 r1 diag(|w|^(r1-1)) w_dot - K(S2)
///          - c2 S2 - c3 sig^r0(S2)
class FastTerminalSmc final : public Controller {
 public:
  FastTerminalSmc(Law law, const dynamics::Model& nominal, const ControllerParams& params)
      : Controller(nominal, params), law_(law), gain_(params.adaptive) {}

  Law law() const override { return law_; }

  ControlOutput step(const ControlInputs& in, double h) override {
    const ControllerParams& p = params_;
    const double r1 = p.r1();
    const double r0 = p.r0();
    const VectorN w = in.eta - in.eta_d;
    const VectorN w_dot = in.eta_dot - in.eta_dot_d;

    VectorN S2;
    VectorN w_term;  // lambda1 w_dot + lambda2 r1 |w|^(r1-1) w_dot
    for (int i = 0; i < kDof; ++i) {
      const double abs_w_r1m1 = std::pow(std::abs(w[i]), r1 - 1.0);  // 0 at w = 0 (r1 > 1)
      S2[i] = w_dot[i] + p.lambda1 * w[i] + p.lambda2 * abs_w_r1m1 * w[i];  // sig^r1(w)
      w_term[i] = (p.lambda1 + p.lambda2 * r1 * abs_w_r1m1) * w_dot[i];
    }
    const double rho = law_ == Law::kFtsmc ? p.c1 : gain_.rho();
    VectorN v;
    for (int i = 0; i < kDof; ++i) {
      const double K = law_ == Law::kFtsmc ? p.c1 * sign(S2[i]) : rho * sat(S2[i], p.phi);
      v[i] = in.eta_ddot_d[i] - w_term[i] - K - p.c2 * S2[i] - p.c3 * sig(S2[i], r0);
    }

    ControlOutput out;
    out.v = v;
    out.u = command_from_acceleration(in, v);
    out.surface_norm = S2.norm();
    out.rho = rho;
    if (law_ == Law::kAftsmc) gain_.update(out.surface_norm, h);
    return out;
  }

  void reset(double t0) override {
    t0_ = t0;
    gain_.reset();
  }

 private:
  Law law_;
  AdaptiveGain gain_;
};

/// PT-AFTSMC (Theorem 3), with the nonsingular continuation of sig^(1-r):
///     S3 = w_dot + kappa (a3 sigc(w) + b3 sig^(1+r)(w))
///     v  = eta_ddot_d - kappa (a3 sigc'(w) + b3 (1+r) diag(|w|^r)) w_dot
///          - rho Sat(S3) - (nu + g2) S3 - g2 (a_c sig^(1-chi)(S3) + b_c sig^(1+chi)(S3))
/// where sigc = sig_continued (= sig^(1-r) for |w_i| >= eps_s) and sigc' its derivative.
class PredefinedTimeAftsmc final : public Controller {
 public:
  PredefinedTimeAftsmc(const dynamics::Model& nominal, const ControllerParams& params)
      : Controller(nominal, params), gain_(params.adaptive) {
    const double N = static_cast<double>(kDof);
    r_ = params_.r();
    const double hr = r_ / 2.0;
    kappa_ = kPi * params_.n2 / (params_.m2 * params_.Tc3);
    a3_ = std::pow(2.0, hr - 1.0);
    b3_ = std::pow(2.0, -1.0 - hr) * std::pow(N, hr);
    chi_ = params_.chi();
    a_c_ = std::pow(2.0, chi_ / 2.0 - 1.0);
    b_c_ = std::pow(2.0, -1.0 - chi_ / 2.0) * std::pow(N, chi_ / 2.0);
    g2_ = 2.0 / (chi_ * params_.Tc2);
    continuation_lin_ = (1.0 + r_) * std::pow(params_.eps_s, -r_);
    continuation_quad_ = r_ * std::pow(params_.eps_s, -r_ - 1.0);
  }

  Law law() const override { return Law::kPtAftsmc; }

  ControlOutput step(const ControlInputs& in, double h) override {
    const ControllerParams& p = params_;
    const double rho = gain_.rho();
    const VectorN w = in.eta - in.eta_d;
    const VectorN w_dot = in.eta_dot - in.eta_dot_d;

    VectorN S3;
    VectorN v;
    for (int i = 0; i < kDof; ++i) {
      // One pow per coordinate: with P = |w|^r, |w|^(1-r) = |w|/P, |w|^-r = 1/P.
      const double wi = w[i];
      const double abs_w = std::abs(wi);
      const double P = std::pow(abs_w, r_);
      double sig_c;        // sig_continued(w, r, eps_s) (functions.h)
      double sig_c_slope;  // sig_continued_derivative(w, r, eps_s)
      if (abs_w >= p.eps_s) {
        sig_c = sign(wi) * abs_w / P;
        sig_c_slope = (1.0 - r_) / P;
      } else {
        sig_c = continuation_lin_ * wi - continuation_quad_ * wi * abs_w;
        sig_c_slope = continuation_lin_ - 2.0 * continuation_quad_ * abs_w;
      }
      S3[i] = w_dot[i] + kappa_ * (a3_ * sig_c + b3_ * P * wi);
      const double surface_slope = kappa_ * (a3_ * sig_c_slope + b3_ * (1.0 + r_) * P);
      const double s = S3[i];
      v[i] = in.eta_ddot_d[i] - surface_slope * w_dot[i] - rho * sat(s, p.phi) -
             (p.nu + g2_) * s - g2_ * sig_pair(s, chi_, a_c_, b_c_);
    }

    ControlOutput out;
    out.v = v;
    out.u = command_from_acceleration(in, v);
    out.surface_norm = S3.norm();
    out.rho = rho;
    gain_.update(out.surface_norm, h);
    return out;
  }

  void reset(double t0) override {
    t0_ = t0;
    gain_.reset();
  }

 private:
  AdaptiveGain gain_;
  double r_ = 0.0;
  double kappa_ = 0.0;  ///< pi n2 / (m2 Tc3)
  double a3_ = 0.0;     ///< 2^(r/2 - 1)
  double b3_ = 0.0;     ///< 2^(-1 - r/2) N^(r/2)
  double chi_ = 0.0;
  double a_c_ = 0.0;    ///< 2^(chi/2 - 1)
  double b_c_ = 0.0;    ///< 2^(-1 - chi/2) N^(chi/2)
  double g2_ = 0.0;     ///< 2 / (chi Tc2)
  double continuation_lin_ = 0.0;   ///< (1+r) eps_s^-r
  double continuation_quad_ = 0.0;  ///< r eps_s^(-r-1)
};

}  // namespace

std::unique_ptr<Controller> make_controller(Law law, const dynamics::Model& nominal,
                                            const ControllerParams& params) {
  params.validate();
  switch (law) {
    case Law::kFtsmc:
    case Law::kAftsmc:
      return std::make_unique<FastTerminalSmc>(law, nominal, params);
    case Law::kPtAftsmc:
      return std::make_unique<PredefinedTimeAftsmc>(nominal, params);
  }
  throw std::invalid_argument("make_controller: unknown law");
}

double aftsmc_settling_bound(const ControllerParams& params, double V0) {
  params.validate();
  if (!std::isfinite(V0) || V0 < 0.0) {
    throw std::invalid_argument("aftsmc_settling_bound: V0 must be finite and >= 0");
  }
  const double e = (params.p + params.q) / (2.0 * params.q);
  const double c2 = params.c2;
  const double two_e_c3 = std::pow(2.0, e) * params.c3;
  return 1.0 / (2.0 * c2 * (1.0 - e)) *
         std::log((2.0 * c2 * std::pow(V0, 1.0 - e) + two_e_c3) / two_e_c3);
}

}  // namespace skyarm::control
