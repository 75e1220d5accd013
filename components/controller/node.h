#pragma once
/// @file
/// The controller process: one control law (FTSMC, AFTSMC or PT-AFTSMC, built by
/// control::make_controller, docs/algorithm.md §4) between the plant's state, the observer's
/// estimate and the reference, publishing generalized-force commands.
///
/// I/O contract
///   reads      skyarm/plant/state           PlantState          periodic_reader  | lockstep_reader
///              skyarm/observer/estimate     DisturbanceEstimate periodic_reader  | lockstep_reader
///              skyarm/reference/trajectory  ReferenceSegment    status_reader (every segment, queued)
///              skyarm/controller/status     ControllerStatus    telemetry_reader | lockstep_reader
///                                           (the other controllers: who is stronger)
///              skyarm/sim/control           SimControl          status_reader (shutdown)
///              skyarm/controller/switch     SwitchRequest       request_reader (`skyarm switch`)
///   publishes  skyarm/controller/command    ControlCommand      command_writer | lockstep_command_writer
///                                           (EXCLUSIVE ownership, OWNERSHIP_STRENGTH = --strength)
///              skyarm/controller/status     ControllerStatus    every step (law, active/standby,
///                                           rho, surface norm, Tc2/Tc3, t0, its u)
///
/// When it acts (step k, docs/algorithm.md §6 step 3):
///   lockstep: when it holds state k and the estimate computed from state k (header.state_seq =
///     k) of the state's epoch; eta_d is evaluated at the state's t_k.
///   realtime: on each new state k, as soon as the estimate computed from it arrives, or after
///     realtime.estimate_wait with the newest estimate it has; eta_d is evaluated at this
///     process's current time on the plant's time base (sim::PlantTimeBase: a controller not told
///     about latency compares its state with eta_d at its own current time, docs/algorithm.md
///     §4), and the status reports that time (reference_time). A state older than
///     realtime.max_input_age on arrival-to-use (the process itself stalled, e.g. SIGSTOP) is
///     not acted on: the controller stays silent until fresh state arrives.
/// Reference: the reference generator's trajectory segments (sim::ReferenceTrack); the one in
///   force at the evaluation time gives eta_d, eta_dot_d and eta_ddot_d in closed form. No step
///   is computed before a segment covers it (the segment is transient-local: a controller that
///   starts late gets it at match).
/// The command carries header.state_seq/estimate_seq/reference_seq = the samples used (the
/// reference: the segment's seq), the
/// state's epoch and sim_time, controller_id and law. Controller::step advances rho by
/// h * (k - k_prev). The contract re-arms (Controller::reset(t_k)) at the first state and
/// whenever the state's epoch changes.
///
/// Hot swap (docs/failover.md). Several controllers run side by side; the plant's command reader is
/// EXCLUSIVE and applies the strongest live writer (OWNERSHIP_STRENGTH = --strength, DEADLINE
/// 5 ms: deploy/qos/skyarm_profiles.xml command_*).
///   active/standby  `active` = the plant's newest state says it applied this controller's
///     command (PlantState.applied_controller); before the plant applied anything: no controller
///     with a higher strength published a status within realtime.peer_timeout.
///   shadow mode (controller.shadow: true, the default) a standby runs its law on the same
///     inputs and adapts rho. Whether it WRITES is the failover policy's call
///     (common/supervision/failover_policy.h, docs/failover.md): a standby of the owner's law
///     writes at its lower strength (EXCLUSIVE ownership filters it out at the plant; its
///     deadline stays alive), so it takes over by ownership alone one command
///     DEADLINE after the owner's last command (SIGKILL); a standby of another law withholds its
///     commands until the command the plant applies is older than realtime.takeover_confirm
///     (20 ms: the owner has been silent that long) or it becomes the strongest (switch). The
///     summary counts the withheld commands; the log says when it starts and stops writing.
///   --no-shadow (controller.shadow: false, the comparison case) a standby does not run its law
///     and writes nothing; it starts it (Controller::reset: rho = rho0, t0 = now) when it is
///     the strongest live controller, i.e. after a switch request, or realtime.peer_timeout
///     after the stronger controller's status stopped (so its failover is slower than a
///     deadline: a silent standby has no ownership presence).
///   takeover  when the plant's state first shows this controller's command applied, the
///     contract is re-armed at the time the plant started applying it (status t0 =
///     takeover_time = t - h) WITHOUT Controller::reset: rho and the law's state are kept
///     (bumpless); for PT-AFTSMC the promise is w = 0 by t0 + Tc2 + Tc3 from there.
///   switch request  SwitchRequest naming this controller: strength = max(known strengths) + 1
///     (Writer::set_strength; not changed if already strictly the strongest); the others keep
///     theirs (strengths only grow, by one per switch). request_id is echoed in the status.
///   stalls (realtime)  the loop measures its own progress (supervision::StallWatch): if two consecutive loop iterations
///     are further apart than the wait it asked for plus realtime.stall_after (50 ms; idle waits
///     are capped at max_input_age / 2), the process was stopped or starved (not counted before
///     its first command: start-up holds nothing stale that could reach the plant). It drops every
///     input it holds, stays silent for realtime.stall_recovery (what piled up in the sockets
///     is drained, a strength change propagates), and, if the plant's newest state named it the
///     applied controller and
///     another controller is live, lowers its strength to one below the strongest other one
///     (which took over at its DEADLINE): a SIGSTOPped owner therefore never takes the aircraft
///     back on SIGCONT; `skyarm switch <id>` makes it active again. The next step advances rho
///     by one period (not by the stall). A command is also never written if its state became
///     older than max_input_age while it was being computed. The plant backs this up
///     (stale.hold_after, epoch and order checks: components/plant/node.h).
///
/// Parameters: the scenario's `controller` section (gains, Tc2, Tc3); deploy/config/controller.yaml;
/// --law, --id, --strength, --no-shadow.

#include <memory>
#include <string>

#include "common/control/controllers.h"
#include "common/runtime/app.h"
#include "common/sim/scenario.h"
#include "components/controller/compensation.h"

namespace skyarm::components {

struct ControllerConfig {
  control::Law law = control::Law::kPtAftsmc;
  std::string id;                 ///< controller_id; default "controller/<law>"
  int strength = 10;              ///< OWNERSHIP_STRENGTH of its command writer
  double estimate_wait = 0.0005;  ///< realtime.estimate_wait, s
  double max_input_age = 0.02;    ///< realtime.max_input_age, s
  double peer_timeout = 0.1;      ///< realtime.peer_timeout, s
  double stall_recovery = 0.1;    ///< realtime.stall_recovery, s of silence after a detected stall
  double stall_after = 0.05;      ///< realtime.stall_after, s: a loop gap this long is a stall
  double takeover_confirm = 0.02; ///< realtime.takeover_confirm, s (< peer_timeout): another law's owner silent this long
  bool shadow = true;             ///< controller.shadow (--no-shadow): a standby runs its law
  CompensationConfig compensation;  ///< compensation.*: latency compensation (compensation.h), off by default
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
