#pragma once
/// @file
/// The controller's latency compensation (beyond the paper, docs/algorithm.md §8): off by default (the
/// paper's law). The math is control::LatencyCompensator (common/control/latency_compensation.h);
/// this file decides the horizon and keeps the controller's own command history.
///
/// Horizon (how many periods after the state it was computed from a command acts), from the
/// plant's own measurement: PlantState.applied_command_age = (tick at which the plant applied
/// the command) - (publish time of the state it was computed from), both on the plant's
/// monotonic clock, so no clock synchronization between hosts is needed. The plant publishes
/// state j right after the tick that starts period j, and applies at tick m a command that acts
/// over [t_m, t_(m+1)]; a command from state j applied at tick m has age ~ (m - j + 1) h, hence
///     n = clamp(round(median(age) / h) - 1, 0, max_horizon)
/// with the median over the last `age_window` nonzero ages (a zero age: no command applied yet,
/// or the plant in SAFE mode). The median smooths the scheduling jitter of this 2-core VM.
/// Before the first measurement n = 0 (the paper's law).
///
/// The command computed from state k is recorded as acting from step k + n (the CommandHistory
/// key); the prediction from state k integrates the commands acting at steps k .. k+n-1. The
/// reference sample (at its header's sim_time t_r) is extrapolated to t_k + n h.
///
/// A standby controller (hot swap) predicts with its own commands, which the plant does not
/// apply: its prediction is wrong while it is standby (its output is not applied either) and
/// right again n periods after it becomes active. The history and the age window are cleared
/// at every re-arm (epoch change, or the state sequence going backwards).
///
/// Cost: 4 nominal-model evaluations per RK4 substep per period of horizon (about 2 us each
/// here): 200 us at n = 25, so max_horizon (default 250) bounds the step's cost.
///
/// Config (deploy/config/controller.yaml, section `compensation`): enabled (false), substeps (1),
/// max_horizon (250 periods), age_window (25 samples).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/control/controllers.h"
#include "common/control/latency_compensation.h"
#include "common/convert/convert.h"
#include "common/dynamics/model.h"

namespace skyarm::components {

struct CompensationConfig {
  bool enabled = false;   ///< compensation.enabled: false = the paper's law
  int substeps = 1;       ///< compensation.substeps: RK4 steps per period in the prediction
  int max_horizon = 250;  ///< compensation.max_horizon: periods, cap on n
  int age_window = 25;    ///< compensation.age_window: samples of applied_command_age in the median
};

class ControllerCompensation {
 public:
  ControllerCompensation(const CompensationConfig& config, const dynamics::Model& nominal, double h);
  ~ControllerCompensation();

  /// The law's inputs for state k (epoch, the plant's applied_command_age carried by the state),
  /// the reference (its sample time t_r) and the estimate. Disabled: exactly
  /// convert::control_inputs(state, reference, estimate).
  control::ControlInputs inputs(const convert::PlantStateData& state, std::uint64_t k,
                                std::uint32_t epoch, double applied_command_age,
                                const sim::ReferencePoint& reference, double reference_time,
                                const convert::EstimateData& estimate);
  /// The command computed from the state passed to the last inputs() call, as published.
  void record_sent(const dynamics::VectorN& u);

  bool enabled() const { return config_.enabled; }
  /// Current horizon n (periods).
  int horizon() const { return horizon_; }
  /// "latency compensation off" or "... on: horizon n p50/max, predictions N".
  std::string summary() const;

 private:
  void clear();
  CompensationConfig config_;
  double h_;
  control::LatencyCompensator compensator_;
  control::CommandHistory history_;
  std::vector<double> ages_;        ///< ring of the last age_window nonzero ages
  std::vector<double> sorted_;      ///< scratch for the median (no allocation per step)
  std::size_t age_count_ = 0, age_next_ = 0;
  int horizon_ = 0;
  bool have_epoch_ = false;
  std::uint32_t epoch_ = 0;
  std::uint64_t last_k_ = 0;
  std::uint64_t pending_k_ = 0;
  int pending_n_ = 0;
  bool pending_ = false;
  std::uint64_t predictions_ = 0;
  std::vector<std::uint64_t> horizon_counts_;  ///< histogram of n, 0..max_horizon
};

}  // namespace skyarm::components
