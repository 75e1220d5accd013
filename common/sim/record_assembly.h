#pragma once
/// @file
/// Rebuilding the simulator's records (sim::StepRecord) from the samples of a distributed run:
/// the ONE implementation used by the recorder (components/logger, live DDS samples) and by
/// `skyarm export` (tools/mcap/export_run.h, the same samples read back from its MCAP file).
/// No DDS, no logging (math core, layering rule): the callers convert their messages into the
/// plain samples below (common/recording/loop_records.h does it for the IDL types) and report.
///
/// Samples are filed into per-step slots, indexed by the plant's state sequence number k:
///   add_state(k)      state k: t, eta, eta_dot, u_applied (u_(k-1)), saturated, applied_controller
///   add_truth(k)      the true disturbance delta_k
///   add_estimate(k)   the estimate computed from state k (its header.state_seq)
///   add_status(k)     a controller's status computed from state k (every controller, standby too)
///   add_command(k)    a command computed from state k
///   add_reference     a reference trajectory segment (in sim time, so of no epoch: kept across resets)
/// The others take the sample's epoch: the first epoch seen is the recording's; a later (larger)
/// one means the plant was reset: every slot is dropped and the recording
/// restarts (restarts() counts it, the add returns kRestarted); a sample of an older epoch is
/// ignored (kOldEpoch). A later sample for the same slot overwrites the earlier one (states,
/// truths, estimates) or is appended (statuses, commands).
///
/// build() turns the slots into records (step k -> record k):
///   t, eta, eta_dot      state k
///   delta                truth k
///   delta_hat, S         the estimate for state k
///   rho, surface_norm    the status for state k of the controller whose command the plant applied
///                        after state k (state k+1's applied_controller); without state k+1 (or
///                        an empty applied_controller) the first status of the step
///   eta_d, eta_dot_d     eta_d(t_k), eta_dot_d(t_k) from the recorded segment in force at t_k
///                        (lockstep: exactly what the controller compared with; realtime: the
///                        plant's true tracking error, while the controller evaluated the
///                        reference at its own time: that lead, the status's reference_time -
///                        t_k, is returned per step in Assembly::reference_leads)
///   u, saturated         state k+1's u_applied and saturated flag; for the last step the command
///                        for state k (the chosen controller's, else the first) through the plant's
///                        actuator limit (dynamics::Plant::saturate), as the simulator records it
/// A missing piece keeps the previous record's value and is counted in Assembly::missing under
/// "state" (the step is left out), "truth", "estimate", "controller_status", "reference" or
/// "command". Assembly::law is the law named by the last status used, t0 the first status's t0.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/dynamics/model.h"
#include "common/dynamics/plant.h"
#include "common/sim/closed_loop.h"
#include "common/sim/reference_track.h"
#include "common/sim/scenario.h"

namespace skyarm::sim {

struct StateSample {
  double t = 0.0;
  dynamics::VectorN eta = dynamics::VectorN::Zero();
  dynamics::VectorN eta_dot = dynamics::VectorN::Zero();
  dynamics::VectorN u_applied = dynamics::VectorN::Zero();  ///< u_(k-1), applied over [t_(k-1), t_k]
  bool saturated = false;           ///< u_(k-1) was clipped by the actuator limit
  std::string applied_controller;   ///< whose command produced state k
};

struct EstimateSample {
  dynamics::VectorN delta_hat = dynamics::VectorN::Zero();
  dynamics::VectorN S = dynamics::VectorN::Zero();
};

struct StatusSample {
  std::string controller_id;
  std::string law;  ///< "ftsmc" | "aftsmc" | "pt-aftsmc" (control::to_string)
  double rho = 0.0;
  double surface_norm = 0.0;
  double t0 = 0.0;
  double reference_time = 0.0;  ///< s, sim time at which it evaluated eta_d (NaN: it did not)
};

struct CommandSample {
  std::string controller_id;
  dynamics::VectorN u = dynamics::VectorN::Zero();
};

/// What build() returns.
struct Assembly {
  std::vector<StepRecord> records;
  double t0 = 0.0;        ///< the first status's t0 (the controller's start, for the metrics)
  std::string law;        ///< the law of the last status used ("" if none)
  /// Steps without a piece, by piece: state, truth, estimate, controller_status, reference, command.
  std::map<std::string, std::uint64_t> missing;
  /// Per step whose status names its reference time: that time - t_k (s), in step order.
  std::vector<double> reference_leads;
  std::uint64_t gaps() const;  ///< sum of `missing`
};

/// Samples accepted per kind (for summary.json distributed.samples).
struct SampleCounts {
  std::uint64_t state = 0, truth = 0, estimate = 0, reference = 0, command = 0, controller_status = 0;
};

class RecordAssembler {
 public:
  enum class Added { kUsed, kRestarted, kOldEpoch };

  /// `scenario`: the run's (the plant's actuator limit for the last step). `lockstep`: the run's
  /// clock mode.
  RecordAssembler(const Scenario& scenario, bool lockstep);
  RecordAssembler(const RecordAssembler&) = delete;
  RecordAssembler& operator=(const RecordAssembler&) = delete;

  Added add_state(std::uint32_t epoch, std::uint64_t seq, const StateSample& s);
  Added add_truth(std::uint32_t epoch, std::uint64_t seq, const dynamics::VectorN& delta);
  Added add_estimate(std::uint32_t epoch, std::uint64_t state_seq, const EstimateSample& e);
  Added add_status(std::uint32_t epoch, std::uint64_t state_seq, const StatusSample& s);
  Added add_command(std::uint32_t epoch, std::uint64_t state_seq, const CommandSample& c);
  /// False (nothing filed, counted as rejected) if its t_start is not a time >= 0.
  bool add_reference(ReferenceSegment segment);
  /// The epoch check alone (true: a sample of this epoch would be used; may restart).
  bool accept_epoch(std::uint32_t epoch);
  /// Counts a sample the caller could not convert (wrong size, not finite).
  void count_rejected() { ++rejected_; }
  /// The same for a state, truth or estimate sample of step k: the slot exists (so a rejected
  /// state counts as a missing state of step k), its piece stays missing.
  void count_rejected(std::uint64_t k) {
    slot(k);
    ++rejected_;
  }

  Assembly build() const;

  const SampleCounts& counts() const { return counts_; }
  std::uint64_t rejected() const { return rejected_; }
  std::uint64_t restarts() const { return restarts_; }
  std::uint32_t epoch() const { return epoch_; }
  bool lockstep() const { return lockstep_; }
  /// Slots with a state (the records build() would return).
  std::uint64_t states() const;
  /// True once any controller status was filed (a loop, together with a state).
  bool has_status() const { return counts_.controller_status > 0; }

 private:
  struct Slot {
    bool has_state = false;
    StateSample state;
    bool has_truth = false;
    dynamics::VectorN delta = dynamics::VectorN::Zero();
    bool has_estimate = false;
    EstimateSample estimate;
    std::vector<StatusSample> statuses;
    std::vector<CommandSample> commands;
  };
  Added check(std::uint32_t epoch);
  Slot& slot(std::uint64_t k);

  Scenario scenario_;
  bool lockstep_;
  dynamics::Model true_model_;
  dynamics::Plant limiter_;  // only for saturate(): the plant's actuator limit
  std::vector<Slot> slots_;
  ReferenceTrack references_;
  std::uint32_t epoch_ = 0;
  bool epoch_known_ = false;
  SampleCounts counts_;
  std::uint64_t rejected_ = 0, restarts_ = 0;
};

}  // namespace skyarm::sim
