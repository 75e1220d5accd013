/// @file
/// Record assembly from a distributed run's samples: see record_assembly.h.
#include "common/sim/record_assembly.h"

#include <cmath>
#include <optional>
#include <utility>

namespace skyarm::sim {

using dynamics::VectorN;

std::uint64_t Assembly::gaps() const {
  std::uint64_t n = 0;
  for (const auto& [what, count] : missing) n += count;
  return n;
}

RecordAssembler::RecordAssembler(const Scenario& scenario, bool lockstep)
    : scenario_(scenario), lockstep_(lockstep), true_model_(scenario_.true_model_params()),
      limiter_(true_model_, scenario_.plant, nullptr, nullptr) {}

bool RecordAssembler::accept_epoch(std::uint32_t epoch) { return check(epoch) != Added::kOldEpoch; }

RecordAssembler::Added RecordAssembler::check(std::uint32_t e) {
  if (!epoch_known_) {
    epoch_ = e;
    epoch_known_ = true;
    return Added::kUsed;
  }
  if (e == epoch_) return Added::kUsed;
  if (e > epoch_) {
    epoch_ = e;
    slots_.clear();
    ++restarts_;
    return Added::kRestarted;
  }
  return Added::kOldEpoch;  // a late sample of an older epoch
}

RecordAssembler::Slot& RecordAssembler::slot(std::uint64_t k) {
  if (k >= slots_.size()) slots_.resize(static_cast<std::size_t>(k) + 1);
  return slots_[static_cast<std::size_t>(k)];
}

RecordAssembler::Added RecordAssembler::add_state(std::uint32_t epoch, std::uint64_t seq, const StateSample& s) {
  const Added a = check(epoch);
  if (a == Added::kOldEpoch) return a;
  Slot& sl = slot(seq);
  sl.state = s;
  sl.has_state = true;
  ++counts_.state;
  return a;
}

RecordAssembler::Added RecordAssembler::add_truth(std::uint32_t epoch, std::uint64_t seq, const VectorN& delta) {
  const Added a = check(epoch);
  if (a == Added::kOldEpoch) return a;
  Slot& sl = slot(seq);
  sl.delta = delta;
  sl.has_truth = true;
  ++counts_.truth;
  return a;
}

RecordAssembler::Added RecordAssembler::add_estimate(std::uint32_t epoch, std::uint64_t state_seq,
                                                     const EstimateSample& e) {
  const Added a = check(epoch);
  if (a == Added::kOldEpoch) return a;
  Slot& sl = slot(state_seq);
  sl.estimate = e;
  sl.has_estimate = true;
  ++counts_.estimate;
  return a;
}

RecordAssembler::Added RecordAssembler::add_status(std::uint32_t epoch, std::uint64_t state_seq,
                                                   const StatusSample& s) {
  const Added a = check(epoch);
  if (a == Added::kOldEpoch) return a;
  slot(state_seq).statuses.push_back(s);
  ++counts_.controller_status;
  return a;
}

RecordAssembler::Added RecordAssembler::add_command(std::uint32_t epoch, std::uint64_t state_seq,
                                                    const CommandSample& c) {
  const Added a = check(epoch);
  if (a == Added::kOldEpoch) return a;
  slot(state_seq).commands.push_back(c);
  ++counts_.command;
  return a;
}

bool RecordAssembler::add_reference(ReferenceSegment segment) {
  if (!references_.add(std::move(segment))) {
    ++rejected_;
    return false;
  }
  ++counts_.reference;
  return true;
}

std::uint64_t RecordAssembler::states() const {
  std::uint64_t n = 0;
  for (const Slot& s : slots_) n += s.has_state ? 1 : 0;
  return n;
}

Assembly RecordAssembler::build() const {
  Assembly out;
  std::optional<StepRecord> prev;
  bool t0_set = false;
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    const Slot& s = slots_[k];
    if (!s.has_state) {
      ++out.missing["state"];
      continue;
    }
    StepRecord r = prev.value_or(StepRecord());
    r.t = s.state.t;
    r.eta = s.state.eta;
    r.eta_dot = s.state.eta_dot;
    if (s.has_truth) r.delta = s.delta; else ++out.missing["truth"];
    if (s.has_estimate) {
      r.delta_hat = s.estimate.delta_hat;
      r.S = s.estimate.S;
    } else {
      ++out.missing["estimate"];
    }
    // Whose command acted after state k: state k+1 says; else the only/first one.
    const Slot* next = k + 1 < slots_.size() && slots_[k + 1].has_state ? &slots_[k + 1] : nullptr;
    const std::string owner = next ? next->state.applied_controller : std::string();
    const StatusSample* status = nullptr;
    for (const auto& st : s.statuses) {
      if (st.controller_id == owner || (owner.empty() && status == nullptr)) status = &st;
    }
    if (!status && !s.statuses.empty()) status = &s.statuses.front();
    if (status) {
      r.rho = status->rho;
      r.surface_norm = status->surface_norm;
      out.law = status->law;
      if (!t0_set) {
        out.t0 = status->t0;
        t0_set = true;
      }
      if (std::isfinite(status->reference_time)) out.reference_leads.push_back(status->reference_time - s.state.t);
    } else {
      ++out.missing["controller_status"];
    }
    if (const ReferenceSegment* seg = references_.at(r.t)) {
      r.eta_d = seg->signal.value(r.t);
      r.eta_dot_d = seg->signal.first_derivative(r.t);
    } else {
      ++out.missing["reference"];
    }
    if (next) {
      r.u = next->state.u_applied;
      r.saturated = next->state.saturated;
    } else if (!s.commands.empty()) {
      const CommandSample* cmd = &s.commands.front();
      for (const auto& c : s.commands) {
        if (status && c.controller_id == status->controller_id) cmd = &c;
      }
      r.u = limiter_.saturate(cmd->u);
      r.saturated = (r.u.array() != cmd->u.array()).any();
    } else {
      ++out.missing["command"];
    }
    out.records.push_back(r);
    prev = r;
  }
  return out;
}

}  // namespace skyarm::sim
