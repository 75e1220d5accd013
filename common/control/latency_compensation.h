#pragma once
/// @file
/// Latency compensation (beyond the paper, docs/algorithm.md §8): the math core, no DDS.
///
/// The paper's laws assume fresh inputs. Over a network the controller's state is `n` control
/// periods old by the time its command acts: the state it holds is x(t_s), the command it
/// computes now acts over [t_s + n h, t_s + (n+1) h]. The compensator predicts the state
/// forward to t_a = t_s + n h and evaluates the law there:
///
///   1. Prediction (RK4 with the control period h, `substeps` RK4 steps per period), with the
///      nominal model and the current disturbance estimate held constant:
///          eta_ddot = M0(eta)^-1 (u_i - C0(eta, eta_dot) eta_dot - G0(eta)) + delta_hat
///      where u_i, i = 0..n-1, is the command the plant applies over [t_s + i h, t_s + (i+1) h]:
///      a command the controller already sent that is not yet acting. The controller keeps
///      those in a CommandHistory keyed by the step at which each one acts.
///   2. The reference extrapolated from its sample at t_r to t_a by its Taylor polynomial
///      (the Reference message carries eta_d, eta_dot_d, eta_ddot_d):
///          eta_d(t_a) = eta_d + eta_dot_d dt + eta_ddot_d dt^2 / 2,
///          eta_dot_d(t_a) = eta_dot_d + eta_ddot_d dt,  eta_ddot_d(t_a) = eta_ddot_d,  dt = t_a - t_r.
///   3. The law's inputs at t_a: predicted (eta, eta_dot), extrapolated reference, delta_hat and
///      S as estimated (the observer's contract is its own), nominal_terms = null (they belong
///      to the measured state, not the predicted one).
///
/// With n = 0 and dt = 0 the inputs are returned unchanged (bit for bit, nominal_terms kept):
/// compensation on a fresh loop is the paper's law.
///
/// With the exact model, no disturbance and substeps equal to the plant's, the prediction is
/// the plant's own RK4 integration under the same commands: the true future state (test
/// LatencyCompensation.PredictionEqualsPlantFutureWithExactModel).
///
/// Nothing here allocates after construction.

#include <climits>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/control/controllers.h"
#include "common/dynamics/model.h"

namespace skyarm::control {

/// The controller's own commands, keyed by the plant step at which each one acts. Fixed
/// capacity (a ring): a lookup further back than `capacity` steps finds nothing.
class CommandHistory {
 public:
  /// capacity >= 1 (std::invalid_argument otherwise).
  explicit CommandHistory(std::size_t capacity = 1024);

  /// Forgets everything (a re-arm, an epoch change).
  void clear();
  /// The command `u` acts from step `act_step` on (until a later one takes over). A second
  /// record for the same step replaces the first.
  void record(std::int64_t act_step, const VectorN& u);
  /// The command acting over [t_step, t_step + h]: the one recorded for the largest act step
  /// <= `step` within the capacity; zero (the plant's u_(-1) = 0) if there is none.
  VectorN acting_at(std::int64_t step) const;
  /// Whether anything was recorded at or before `step` within the capacity.
  bool has_at_or_before(std::int64_t step) const;
  std::size_t capacity() const { return keys_.size(); }

 private:
  std::vector<std::int64_t> keys_;  ///< act step stored in each slot, or kEmpty
  std::vector<VectorN> values_;
  static constexpr std::int64_t kEmpty = INT64_MIN;
  std::int64_t newest_ = kEmpty;    ///< largest act step recorded
};

/// Reference sample and its Taylor extrapolation by dt seconds (see the file comment).
struct ReferenceSample {
  VectorN eta_d = VectorN::Zero();
  VectorN eta_dot_d = VectorN::Zero();
  VectorN eta_ddot_d = VectorN::Zero();
};
ReferenceSample extrapolate_reference(const ReferenceSample& r, double dt);

class LatencyCompensator {
 public:
  /// `substeps` >= 1 RK4 steps per control period (std::invalid_argument otherwise). Keeps a
  /// copy of the nominal model.
  LatencyCompensator(const dynamics::Model& nominal, int substeps = 1);

  /// Integrates (eta, eta_dot) from t_s = step_s h over n periods, the command over period i
  /// being history.acting_at(step_s + i), with delta_hat held. n = 0: unchanged.
  void predict(const VectorN& eta, const VectorN& eta_dot, const VectorN& delta_hat,
               const CommandHistory& history, std::int64_t step_s, int n, double h,
               VectorN* eta_out, VectorN* eta_dot_out);

  /// The law's inputs for a command that acts n periods after the state in `in` (step
  /// `step_s`): predicted state, reference extrapolated by `reference_dt` (t_a - t_r), the
  /// estimate as is. n = 0 and reference_dt = 0: `in` unchanged.
  ControlInputs compensate(const ControlInputs& in, const CommandHistory& history,
                           std::int64_t step_s, int n, double h, double reference_dt);

  int substeps() const { return substeps_; }

 private:
  VectorN acceleration(const VectorN& eta, const VectorN& eta_dot, const VectorN& u,
                       const VectorN& delta_hat);
  dynamics::Model nominal_;
  int substeps_;
  dynamics::DynamicsTerms terms_;
};

}  // namespace skyarm::control
