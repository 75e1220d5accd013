#pragma once
/// @file
/// The in-process closed loop: algorithm.md §6, step for step. This is the oracle the lockstep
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

#include <memory>
#include <vector>

#include "common/control/controllers.h"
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

class ClosedLoop {
 public:
  /// Validates the scenario (std::invalid_argument) and builds plant, observer and controller,
  /// then reset().
  ClosedLoop(const Scenario& scenario, control::Law law);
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
};

struct RunResult {
  control::Law law = control::Law::kPtAftsmc;
  std::vector<StepRecord> records;  ///< k = 0..K
  double wall_seconds = 0.0;        ///< time spent in the loop (steady clock)
};

/// One full run of `law` over the scenario.
RunResult simulate(const Scenario& scenario, control::Law law);

}  // namespace skyarm::sim
