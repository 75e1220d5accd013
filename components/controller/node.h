#pragma once
/// @file
/// The controller process: one control law (FTSMC, AFTSMC or PT-AFTSMC, built by
/// control::make_controller, algorithm.md §4) between the plant's state, the observer's
/// estimate and the reference, publishing generalized-force commands.
///
/// I/O contract
///   reads      skyarm/plant/state           PlantState          periodic_reader  | lockstep_reader
///              skyarm/observer/estimate     DisturbanceEstimate periodic_reader  | lockstep_reader
///              skyarm/reference/trajectory  Reference           reference_reader | lockstep_reader
///              skyarm/controller/status     ControllerStatus    telemetry_reader | lockstep_reader
///                                           (the other controllers: who is stronger)
///              skyarm/sim/control           SimControl          status_reader (shutdown)
///   publishes  skyarm/controller/command    ControlCommand      command_writer | lockstep_command_writer
///                                           (EXCLUSIVE ownership, OWNERSHIP_STRENGTH = --strength)
///              skyarm/controller/status     ControllerStatus    every step (law, active/standby,
///                                           rho, surface norm, Tc2/Tc3, t0, its u)
///
/// When it acts (step k, algorithm.md §6 step 3):
///   lockstep: when it holds state k, the estimate computed from state k (header.state_seq = k)
///     and the reference for k (header.state_seq = k), all of the state's epoch.
///   realtime: on each new state k, as soon as the estimate computed from it arrives, or after
///     realtime.estimate_wait with the newest estimate it has; with the newest reference (the
///     reference runs on its own clock: a controller not told about latency compares its state
///     with eta_d at its own current time, algorithm.md §4). A state older than
///     realtime.max_input_age on arrival-to-use (the process itself stalled, e.g. SIGSTOP) is
///     not acted on: the controller stays silent until fresh state arrives.
/// The command carries header.state_seq/estimate_seq/reference_seq = the samples used, the
/// state's epoch and sim_time, controller_id and law. Controller::step advances rho by
/// h * (k - k_prev). The contract re-arms (Controller::reset(t_k)) at the first state and
/// whenever the state's epoch changes.
///
/// Active or standby: it reports `active` unless a controller with a higher strength published
/// a status within the last realtime.peer_timeout (EXCLUSIVE ownership makes the plant apply
/// only the strongest live writer; a standby keeps computing and adapting: shadow mode).
///
/// Parameters: the scenario's `controller` section (gains, Tc2, Tc3); deploy/config/controller.yaml;
/// --law, --id, --strength.

#include <memory>
#include <string>

#include "common/control/controllers.h"
#include "common/runtime/app.h"
#include "common/sim/scenario.h"

namespace skyarm::components {

struct ControllerConfig {
  control::Law law = control::Law::kPtAftsmc;
  std::string id;                 ///< controller_id; default "controller/<law>"
  int strength = 10;              ///< OWNERSHIP_STRENGTH of its command writer
  double estimate_wait = 0.0005;  ///< realtime.estimate_wait, s
  double max_input_age = 0.02;    ///< realtime.max_input_age, s
  double peer_timeout = 0.1;      ///< realtime.peer_timeout, s
  static ControllerConfig load(const std::string& path);
};

class ControllerNode {
 public:
  ControllerNode(const ControllerConfig& config, const sim::Scenario& scenario,
                 const runtime::CommonOptions& common);
  ~ControllerNode();
  int run();
  std::string summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::components
