#include "common/sim/closed_loop.h"

#include <chrono>

namespace skyarm::sim {

namespace {
const Scenario& validated(const Scenario& scenario) {
  scenario.validate();
  return scenario;
}
}  // namespace

ClosedLoop::ClosedLoop(const Scenario& scenario, control::Law law)
    : scenario_(validated(scenario)),
      law_(law),
      num_periods_(scenario_.num_periods()),
      nominal_(scenario_.model),
      true_model_(scenario_.true_model_params()),
      plant_(true_model_, scenario_.plant, &scenario_.disturbance,
             scenario_.model_error.external_force == Signal() ? nullptr
                                                              : &scenario_.model_error.external_force),
      observer_(nominal_, scenario_.observer),
      controller_(control::make_controller(law, nominal_, scenario_.controller)) {
  reset();
}

void ClosedLoop::reset() {
  dynamics::PlantState initial;
  initial.t = 0.0;
  initial.eta = scenario_.initial.eta;
  initial.eta_dot = scenario_.initial.eta_dot;
  plant_.reset(initial);
  observer_.reset(0.0, scenario_.initial.eta_dot, scenario_.initial.delta_hat);
  controller_->reset(0.0);
  k_ = 0;
}

VectorN ClosedLoop::true_total_disturbance(const VectorN& eta, const VectorN& eta_dot,
                                           const VectorN& eta_ddot, const VectorN& u_prev) {
  nominal_.evaluate(eta, eta_dot, &terms_);
  return eta_ddot - terms_.acceleration(u_prev);
}

StepRecord ClosedLoop::step() {
  const double h = scenario_.control_period;
  const double t = time_of(k_);
  StepRecord rec;
  rec.t = t;

  // 1. The plant reports eta_k, eta_dot_k and eta_ddot_k under u_(k-1).
  const dynamics::PlantState& state = plant_.state();
  rec.eta = state.eta;
  rec.eta_dot = state.eta_dot;
  const VectorN eta_ddot = plant_.measured_acceleration();
  const VectorN u_prev = plant_.last_applied_command();
  // The nominal model at (eta_k, eta_dot_k), evaluated once and shared by the true disturbance,
  // the observer and the controller (each would evaluate exactly these terms itself: the
  // lockstep run, where they do, gets bit-identical numbers).
  nominal_.evaluate(rec.eta, rec.eta_dot, &terms_);
  rec.delta = eta_ddot - terms_.acceleration(u_prev);

  // 2. Observer: S_k, delta_hat_k, then delta_hat_(k+1) by forward Euler.
  const control::ObserverOutput est =
      observer_.step(rec.eta, rec.eta_dot, eta_ddot, u_prev, h, &terms_);
  rec.delta_hat = est.delta_hat;
  rec.S = est.S;

  // 3. Controller with the reference at t_k; rho_k used, then rho_(k+1).
  control::ControlInputs in;
  in.eta = rec.eta;
  in.eta_dot = rec.eta_dot;
  in.eta_d = scenario_.reference.value(t);
  in.eta_dot_d = scenario_.reference.first_derivative(t);
  in.eta_ddot_d = scenario_.reference.second_derivative(t);
  in.delta_hat = est.delta_hat;
  in.S = est.S;
  in.nominal_terms = &terms_;
  const control::ControlOutput out = controller_->step(in, h);
  rec.eta_d = in.eta_d;
  rec.eta_dot_d = in.eta_dot_d;
  rec.rho = out.rho;
  rec.surface_norm = out.surface_norm;

  // 4. The plant integrates [t_k, t_(k+1)] with u_k held (not after the last record).
  if (k_ < num_periods_) {
    rec.u = plant_.step(out.u, h);
    rec.saturated = plant_.last_step_saturated();
  } else {
    rec.u = plant_.saturate(out.u);
    rec.saturated = (rec.u.array() != out.u.array()).any();
  }
  ++k_;
  return rec;
}

std::vector<StepRecord> ClosedLoop::run() {
  std::vector<StepRecord> records;
  records.reserve(static_cast<std::size_t>(num_periods_ - k_ + 1));
  while (!done()) records.push_back(step());
  return records;
}

RunResult simulate(const Scenario& scenario, control::Law law) {
  ClosedLoop loop(scenario, law);
  RunResult result;
  result.law = law;
  const auto start = std::chrono::steady_clock::now();
  result.records = loop.run();
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace skyarm::sim
