#pragma once
/// @file
/// The observer process: control::Observer (predefined-time disturbance observer, paper
/// Theorem 1, docs/algorithm.md §3) over the plant's state stream.
///
/// I/O contract
///   reads      skyarm/plant/state        PlantState           periodic_reader | lockstep_reader
///              skyarm/sim/control        SimControl           status_reader (shutdown)
///   publishes  skyarm/observer/estimate  DisturbanceEstimate  periodic_writer | lockstep_writer
///              skyarm/observer/status    ObserverStatus       status_writer (start, re-arm, 1 Hz)
///
/// For each new state k (every one in lockstep; the newest in realtime) it runs
/// Observer::step(eta_k, eta_dot_k, eta_ddot_k, u_applied, h_k) and publishes delta_hat_k, S_k
/// with header.state_seq = k, sim_time = t_k, the state's epoch. u_applied is the command the
/// plant applied over the last period (carried in the state, so the observer needs no command
/// stream). h_k = h * (k - k_prev): a skipped state (realtime) is one longer Euler step.
///
/// Contract (ObserverStatus): S = 0 for t >= t0 + Tc1. t0 is the time of the first state and
/// of every re-arm; it re-arms (delta_hat = initial, xi = eta_dot) when the state's epoch
/// changes (a plant reset). A state the observer cannot use (wrong size, non-finite, no
/// acceleration in measured mode, older than the last one) is rejected, counted and logged.
///
/// Parameters: the scenario's `observer` section (gains, Tc1, mode); deploy/config/observer.yaml.

#include <memory>
#include <string>

#include "common/runtime/app.h"
#include "common/sim/scenario.h"

namespace skyarm::components {

struct ObserverConfig {
  double status_period = 1.0;       ///< s between ObserverStatus samples
  std::string source_id = "observer";
  static ObserverConfig load(const std::string& path);
};

class ObserverNode {
 public:
  ObserverNode(const ObserverConfig& config, const sim::Scenario& scenario,
               const runtime::CommonOptions& common);
  ~ObserverNode();
  /// Until stop / SIM_SHUTDOWN. Returns the exit code.
  int run();
  std::string summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::components
