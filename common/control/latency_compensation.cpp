#include "common/control/latency_compensation.h"

#include <algorithm>
#include <climits>
#include <stdexcept>
#include <string>

namespace skyarm::control {

CommandHistory::CommandHistory(std::size_t capacity) {
  if (capacity < 1) throw std::invalid_argument("CommandHistory capacity must be >= 1");
  keys_.assign(capacity, kEmpty);
  values_.assign(capacity, VectorN::Zero());
}

void CommandHistory::clear() {
  std::fill(keys_.begin(), keys_.end(), kEmpty);
  newest_ = kEmpty;
}

namespace {
std::size_t slot_of(std::int64_t step, std::size_t capacity) {
  const auto c = static_cast<std::int64_t>(capacity);
  return static_cast<std::size_t>(((step % c) + c) % c);
}
}  // namespace

void CommandHistory::record(std::int64_t act_step, const VectorN& u) {
  const std::size_t i = slot_of(act_step, keys_.size());
  keys_[i] = act_step;
  values_[i] = u;
  if (newest_ == kEmpty || act_step > newest_) newest_ = act_step;
}

bool CommandHistory::has_at_or_before(std::int64_t step) const {
  if (newest_ == kEmpty) return false;
  const auto cap = static_cast<std::int64_t>(keys_.size());
  const std::int64_t from = std::min(step, newest_);
  for (std::int64_t m = from; m > from - cap; --m) {
    if (keys_[slot_of(m, keys_.size())] == m) return true;
  }
  return false;
}

VectorN CommandHistory::acting_at(std::int64_t step) const {
  if (newest_ == kEmpty) return VectorN::Zero();
  const auto cap = static_cast<std::int64_t>(keys_.size());
  // Nothing is recorded above newest_: start there (a far-future step finds the newest).
  const std::int64_t from = std::min(step, newest_);
  for (std::int64_t m = from; m > from - cap; --m) {
    const std::size_t i = slot_of(m, keys_.size());
    if (keys_[i] == m) return values_[i];
  }
  return VectorN::Zero();
}

ReferenceSample extrapolate_reference(const ReferenceSample& r, double dt) {
  if (dt == 0.0) return r;
  ReferenceSample out;
  out.eta_d = r.eta_d + dt * r.eta_dot_d + (0.5 * dt * dt) * r.eta_ddot_d;
  out.eta_dot_d = r.eta_dot_d + dt * r.eta_ddot_d;
  out.eta_ddot_d = r.eta_ddot_d;
  return out;
}

LatencyCompensator::LatencyCompensator(const dynamics::Model& nominal, int substeps)
    : nominal_(nominal), substeps_(substeps) {
  if (substeps < 1) {
    throw std::invalid_argument("compensation.substeps = " + std::to_string(substeps) +
                                ": must be >= 1");
  }
}

VectorN LatencyCompensator::acceleration(const VectorN& eta, const VectorN& eta_dot,
                                         const VectorN& u, const VectorN& delta_hat) {
  nominal_.evaluate(eta, eta_dot, &terms_);
  return terms_.acceleration(u) + delta_hat;
}

void LatencyCompensator::predict(const VectorN& eta0, const VectorN& eta_dot0,
                                 const VectorN& delta_hat, const CommandHistory& history,
                                 std::int64_t step_s, int n, double h, VectorN* eta_out,
                                 VectorN* eta_dot_out) {
  VectorN eta = eta0;
  VectorN eta_dot = eta_dot0;
  const double dt = h / substeps_;
  for (int i = 0; i < n; ++i) {
    const VectorN u = history.acting_at(step_s + i);
    for (int s = 0; s < substeps_; ++s) {
      // Classic RK4 on y = (eta, eta_dot), the same stages as dynamics::Plant::step.
      const VectorN k1_x = eta_dot;
      const VectorN k1_v = acceleration(eta, eta_dot, u, delta_hat);
      const VectorN k2_x = eta_dot + 0.5 * dt * k1_v;
      const VectorN k2_v = acceleration(eta + 0.5 * dt * k1_x, k2_x, u, delta_hat);
      const VectorN k3_x = eta_dot + 0.5 * dt * k2_v;
      const VectorN k3_v = acceleration(eta + 0.5 * dt * k2_x, k3_x, u, delta_hat);
      const VectorN k4_x = eta_dot + dt * k3_v;
      const VectorN k4_v = acceleration(eta + dt * k3_x, k4_x, u, delta_hat);
      eta += (dt / 6.0) * (k1_x + 2.0 * k2_x + 2.0 * k3_x + k4_x);
      eta_dot += (dt / 6.0) * (k1_v + 2.0 * k2_v + 2.0 * k3_v + k4_v);
    }
  }
  *eta_out = eta;
  *eta_dot_out = eta_dot;
}

ControlInputs LatencyCompensator::compensate(const ControlInputs& in, const CommandHistory& history,
                                             std::int64_t step_s, int n, double h,
                                             double reference_dt) {
  if (n <= 0 && reference_dt == 0.0) return in;
  ControlInputs out = in;
  if (n > 0) {
    predict(in.eta, in.eta_dot, in.delta_hat, history, step_s, n, h, &out.eta, &out.eta_dot);
    out.nominal_terms = nullptr;
  }
  ReferenceSample r{in.eta_d, in.eta_dot_d, in.eta_ddot_d};
  r = extrapolate_reference(r, reference_dt);
  out.eta_d = r.eta_d;
  out.eta_dot_d = r.eta_dot_d;
  out.eta_ddot_d = r.eta_ddot_d;
  return out;
}

}  // namespace skyarm::control
