#include "common/sim/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace skyarm::sim {

namespace {
const Scenario& validated(const Scenario& scenario) {
  scenario.validate();
  return scenario;
}
}  // namespace

void LoopDelays::validate() const {
  auto check = [](int v, const char* name) {
    if (v < 0 || v > kMaxSteps) {
      throw std::invalid_argument(std::string(name) + " = " + std::to_string(v) +
                                  " steps: must be in [0, " + std::to_string(kMaxSteps) + "]");
    }
  };
  check(state_steps, "state delay");
  check(command_steps, "command delay");
  if (compensation_substeps < 1 || compensation_substeps > 1000) {
    throw std::invalid_argument("compensation substeps = " + std::to_string(compensation_substeps) +
                                ": must be in [1, 1000]");
  }
}

int LoopDelays::steps_of(double seconds, double h, const char* what) {
  if (!std::isfinite(seconds) || seconds < 0.0) {
    throw std::invalid_argument(std::string(what) + " = " + std::to_string(seconds) +
                                " s: must be finite and >= 0");
  }
  const double steps = seconds / h;
  const double rounded = std::round(steps);
  if (std::abs(steps - rounded) > 1e-6 || rounded > kMaxSteps) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "%s = %g s: must be a whole number of control periods (h = %g s) up to %d periods",
                  what, seconds, h, kMaxSteps);
    throw std::invalid_argument(buf);
  }
  return static_cast<int>(rounded);
}

namespace {
const LoopDelays& validated(const LoopDelays& d) {
  d.validate();
  return d;
}
}  // namespace

ClosedLoop::ClosedLoop(const Scenario& scenario, control::Law law, const LoopDelays& delays)
    : scenario_(validated(scenario)),
      law_(law),
      num_periods_(scenario_.num_periods()),
      nominal_(scenario_.model),
      true_model_(scenario_.true_model_params()),
      plant_(true_model_, scenario_.plant, &scenario_.disturbance,
             scenario_.model_error.external_force == Signal() ? nullptr
                                                              : &scenario_.model_error.external_force),
      observer_(nominal_, scenario_.observer),
      controller_(control::make_controller(law, nominal_, scenario_.controller)),
      delays_(validated(delays)),
      seen_(static_cast<std::size_t>(delays_.state_steps) + 1),
      command_queue_(static_cast<std::size_t>(std::max(delays_.command_steps, 1)), VectorN::Zero()),
      history_(static_cast<std::size_t>(delays_.state_steps) + delays_.command_steps + 8) {
  if (delays_.compensation) {
    compensator_ = std::make_unique<control::LatencyCompensator>(nominal_, delays_.compensation_substeps);
  }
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
  history_.clear();
  for (VectorN& u : command_queue_) u.setZero();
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
  if (delays_.any()) return delayed_control(std::move(rec), est);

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

StepRecord ClosedLoop::delayed_control(StepRecord rec, const control::ObserverOutput& est) {
  const double h = scenario_.control_period;
  const double t = rec.t;
  const long ds = delays_.state_steps;
  const long dc = delays_.command_steps;
  // What the sensor path delivers: the sample of step s = max(0, k - d_s).
  const std::size_t ring = seen_.size();
  Seen& fresh = seen_[static_cast<std::size_t>(k_) % ring];
  fresh.eta = rec.eta;
  fresh.eta_dot = rec.eta_dot;
  fresh.delta_hat = est.delta_hat;
  fresh.S = est.S;
  const long s = std::max(0L, k_ - ds);
  const Seen& seen = seen_[static_cast<std::size_t>(s) % ring];

  // 3. Controller on the delayed inputs, reference at its own time t_k.
  control::ControlInputs in;
  in.eta = seen.eta;
  in.eta_dot = seen.eta_dot;
  in.eta_d = scenario_.reference.value(t);
  in.eta_dot_d = scenario_.reference.first_derivative(t);
  in.eta_ddot_d = scenario_.reference.second_derivative(t);
  in.delta_hat = delays_.observer_delayed ? seen.delta_hat : est.delta_hat;
  in.S = delays_.observer_delayed ? seen.S : est.S;
  in.nominal_terms = (s == k_) ? &terms_ : nullptr;
  rec.eta_d = in.eta_d;
  rec.eta_dot_d = in.eta_dot_d;
  if (compensator_) {
    const int n = static_cast<int>((k_ - s) + dc);
    in = compensator_->compensate(in, history_, s, n, h, static_cast<double>(dc) * h);
  }
  const control::ControlOutput out = controller_->step(in, h);
  history_.record(k_ + dc, out.u);
  rec.rho = out.rho;
  rec.surface_norm = out.surface_norm;

  // The command in flight d_c periods: u_(k - d_c) acts now (zero before any arrives).
  VectorN u_act = out.u;
  if (dc > 0) {
    VectorN& slot = command_queue_[static_cast<std::size_t>(k_ % dc)];
    u_act = slot;  // computed at k - d_c (zero for k < d_c: reset() zeroes the ring)
    slot = out.u;
  }

  // 4. The plant integrates [t_k, t_(k+1)] with the command that arrived.
  if (k_ < num_periods_) {
    rec.u = plant_.step(u_act, h);
    rec.saturated = plant_.last_step_saturated();
  } else {
    rec.u = plant_.saturate(u_act);
    rec.saturated = (rec.u.array() != u_act.array()).any();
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

RunResult simulate(const Scenario& scenario, control::Law law, const LoopDelays& delays) {
  ClosedLoop loop(scenario, law, delays);
  RunResult result;
  result.law = law;
  const auto start = std::chrono::steady_clock::now();
  result.records = loop.run();
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace skyarm::sim
