#pragma once
/// @file
/// The in-process closed loop: docs/algorithm.md §6, step for step. This is the oracle the lockstep
/// distributed run must reproduce to 1e-9, so the order of calls below is the contract, and the
/// pieces (plant, observer, controller, reference) are exposed for the distributed components
/// to make the same calls on the same classes.
///
/// Step k, t_k = k h (computed as k * h, never accumulated), u_(-1) = 0:
///   1. plant reports eta_k, eta_dot_k (Plant::state()) and
///      eta_ddot_k = Plant::measured_acceleration()  (uses u_(k-1) = Plant::last_applied_command())
///   2. [delta_hat_k, S_k] = Observer::step(eta_k, eta_dot_k, eta_ddot_k, u_(k-1), h)
///      (returns the estimate at t_k, then advances it by forward Euler)
///   3. ControlInputs{eta_k, eta_dot_k, eta_d(t_k), eta_dot_d(t_k), eta_ddot_d(t_k),
///      delta_hat_k, S_k}; out = Controller::step(inputs, h)  (rho_k used, then rho_(k+1))
///   4. for k < K: u_k applied = Plant::step(out.u, h) (saturates, RK4 with u_k held)
///
/// The record of step k also holds the true total disturbance the observer faces,
///     delta_k = eta_ddot_k - (alpha0 + beta0 u_(k-1)) = eta_ddot_k - M0^-1 (u_(k-1) - C0 eta_dot_k - G0)
/// with the NOMINAL model (equals delta_inj(t_k) to rounding in paper mode).
/// The run records k = 0..K with K = Scenario::num_periods(); the plant does not integrate
/// after the last record, and the last record's `u` is the command that would be applied.
///
/// Input delays (LoopDelays, docs/algorithm.md §6; all zero by default = the schedule above, bit for bit):
///   - state delay d_s: at step k the controller sees the state of step s = max(0, k - d_s)
///     (eta_s, eta_dot_s; before step d_s the first sample, as a sensor's first reading is held)
///     and, with observer_delayed (the default: a sensor-to-ground delay slows every consumer of
///     the state), the observer's output computed from that state (delta_hat_s, S_s). The
///     observer itself runs on every state as it is measured: fed the delayed sequence it would
///     compute exactly the same numbers d_s steps later. The reference is eta_d(t_k): a
///     controller not told about latency compares its state with eta_d at its own time
///     (docs/algorithm.md §4), which is what the distributed controller does.
///   - command delay d_c: the command computed at step k is applied over [t_(k+d_c),
///     t_(k+d_c+1)]; the plant applies u = 0 over the first d_c periods (u_(-1) = 0). The
///     observer gets the command actually applied (Plant::last_applied_command()), as the
///     distributed observer reads u_applied from the plant's state.
///   - compensation (control::LatencyCompensator): the command computed at k acts
///     n = (k - s) + d_c periods after the state it was computed from; the controller predicts
///     that state from (eta_s, eta_dot_s) with the nominal model, its delta_hat and the commands
///     it already computed for steps s .. s+n-1 (its CommandHistory), and extrapolates
///     eta_d(t_k) by d_c h with the reference's derivatives. Exact knowledge of n stands in for
///     the distributed controller's measurement of it.
/// The records hold the true state, the true reference eta_d(t_k) and the command as applied,
/// so the metrics measure what the plant did.

#include <memory>
#include <vector>

#include "common/control/controllers.h"
#include "common/control/latency_compensation.h"
#include "common/control/observer.h"
#include "common/dynamics/model.h"
#include "common/dynamics/plant.h"
#include "common/sim/scenario.h"

namespace skyarm::sim {

/// One control period, as seen at t_k.
struct StepRecord {
  double t = 0.0;
  VectorN eta = VectorN::Zero();
  VectorN eta_dot = VectorN::Zero();
  VectorN eta_d = VectorN::Zero();
  VectorN eta_dot_d = VectorN::Zero();
  VectorN delta = VectorN::Zero();      ///< true total disturbance delta_k (nominal model)
  VectorN delta_hat = VectorN::Zero();  ///< observer estimate delta_hat_k
  VectorN S = VectorN::Zero();          ///< observer S_k
  VectorN u = VectorN::Zero();          ///< u_k as applied (after the actuator limit)
  double rho = 0.0;                     ///< adaptive gain used at k (c1 for FTSMC)
  double surface_norm = 0.0;            ///< ||S2|| or ||S3|| at k
  bool saturated = false;               ///< the actuator limit clipped u_k
};

/// Input delays of the in-process loop, in control periods (see the file comment).
struct LoopDelays {
  int state_steps = 0;          ///< d_s >= 0
  int command_steps = 0;        ///< d_c >= 0
  bool observer_delayed = true; ///< the controller's delta_hat, S come from the delayed state
  bool compensation = false;    ///< predict the state to the time the command acts
  int compensation_substeps = 1;///< RK4 steps per period in the prediction, >= 1
  /// Largest accepted delay (steps): 100000 (100 s at 1 ms; a larger value is a typo).
  static constexpr int kMaxSteps = 100000;
  bool any() const { return state_steps != 0 || command_steps != 0 || compensation; }
  /// Throws std::invalid_argument naming the field, the value and the rule.
  void validate() const;
  /// A delay in seconds as a whole number of periods h: std::invalid_argument unless
  /// seconds >= 0, finite and within 1e-6 h of a multiple of h. `what` names it in errors.
  static int steps_of(double seconds, double h, const char* what);
};

class ClosedLoop {
 public:
  /// Validates the scenario and the delays (std::invalid_argument) and builds plant, observer
  /// and controller, then reset().
  ClosedLoop(const Scenario& scenario, control::Law law, const LoopDelays& delays = {});
  ClosedLoop(const ClosedLoop&) = delete;  // the plant points into scenario_
  ClosedLoop& operator=(const ClosedLoop&) = delete;

  /// Back to k = 0: plant at the initial state, observer and controller re-armed at t0 = 0.
  void reset();

  /// Runs one step k (§6 steps 1-4) and returns its record. Does not allocate.
  /// Precondition: !done().
  StepRecord step();
  /// k > K.
  bool done() const { return k_ > num_periods_; }
  long k() const { return k_; }
  long num_periods() const { return num_periods_; }
  double time_of(long k) const { return static_cast<double>(k) * scenario_.control_period; }

  /// Runs the remaining steps (k .. K) and returns their records.
  std::vector<StepRecord> run();

  const Scenario& scenario() const { return scenario_; }
  control::Law law() const { return law_; }
  const dynamics::Model& nominal_model() const { return nominal_; }
  const dynamics::Model& true_model() const { return true_model_; }
  dynamics::Plant& plant() { return plant_; }
  control::Observer& observer() { return observer_; }
  control::Controller& controller() { return *controller_; }
  const Signal& reference() const { return scenario_.reference; }
  const LoopDelays& delays() const { return delays_; }

  /// delta = eta_ddot - M0^-1 (u_prev - C0 eta_dot - G0), the nominal-model total disturbance.
  VectorN true_total_disturbance(const VectorN& eta, const VectorN& eta_dot,
                                 const VectorN& eta_ddot, const VectorN& u_prev);

 private:
  const Scenario scenario_;
  const control::Law law_;
  const long num_periods_;
  const dynamics::Model nominal_;
  const dynamics::Model true_model_;
  dynamics::Plant plant_;
  control::Observer observer_;
  std::unique_ptr<control::Controller> controller_;
  dynamics::DynamicsTerms terms_;
  long k_ = 0;

  // Input delays (all unused when !delays_.any()).
  StepRecord delayed_control(StepRecord rec, const control::ObserverOutput& est);
  struct Seen {
    VectorN eta = VectorN::Zero();
    VectorN eta_dot = VectorN::Zero();
    VectorN delta_hat = VectorN::Zero();
    VectorN S = VectorN::Zero();
  };
  const LoopDelays delays_;
  std::vector<Seen> seen_;              ///< ring of d_s + 1 measured samples
  std::vector<VectorN> command_queue_;  ///< ring of d_c commands in flight
  control::CommandHistory history_;     ///< the controller's commands by act step
  std::unique_ptr<control::LatencyCompensator> compensator_;
};

struct RunResult {
  control::Law law = control::Law::kPtAftsmc;
  std::vector<StepRecord> records;  ///< k = 0..K
  double wall_seconds = 0.0;        ///< time spent in the loop (steady clock)
};

/// One full run of `law` over the scenario (with input delays, if any).
RunResult simulate(const Scenario& scenario, control::Law law, const LoopDelays& delays = {});

}  // namespace skyarm::sim
