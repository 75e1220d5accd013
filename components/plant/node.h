#pragma once
/// @file
/// The plant process: the true aerial manipulator (dynamics::Plant with the scenario's model
/// error and disturbance), stepped by a clock, reading commands and publishing what its sensors
/// report.
///
/// I/O contract
///   publishes  skyarm/plant/state    PlantState   periodic_writer  | lockstep_writer
///              skyarm/plant/truth    PlantTruth   telemetry_writer | lockstep_writer
///              skyarm/plant/status   PlantStatus  status_writer (every status_period, on change)
///              skyarm/sim/control    SimControl   status_writer (SIM_SHUTDOWN at the end of a run)
///   reads      skyarm/controller/command  ControlCommand  command_reader | lockstep_command_reader
///              skyarm/sim/control    SimControl   status_reader (pause, resume, reset, shutdown)
///              skyarm/controller/switch  SwitchRequest  request_reader (only to time the handover)
///
/// Step k (docs/algorithm.md §6), t_k = k h: publish state k = (eta_k, eta_dot_k, measured
/// eta_ddot_k under u_(k-1), u_applied = u_(k-1)) with header.seq = k, and truth k
/// (delta_k = eta_ddot_k - M0^-1 (u_(k-1) - C0 eta_dot_k - G0), the nominal-model total
/// disturbance, exactly as sim::ClosedLoop records it); then integrate [t_k, t_(k+1)] with the
/// command chosen below held.
///
/// Clock modes
///   lockstep: after state k, wait for a command with header.state_seq = k (and the plant's
///     epoch); apply it. The last step K also waits for its command (the logger records it)
///     but does not integrate. No command within lockstep.republish_after -> state k (and truth
///     k) is written again, every republish_after: a reader that missed it (Fast DDS 2.9.1's
///     data-sharing can drop the first sample after a match, docs/decisions.md) gets it, and
///     every stage answers a repeated state by resending its own output for it (reference,
///     estimate, command), computing nothing twice. No command within lockstep.command_timeout
///     -> exit 1.
///   realtime: state 0 is republished every period until the first command computed from it
///     arrives (the loop closes, the timer starts); then every tick of an absolute-deadline
///     timer (period h) applies the newest good command and publishes the next state. Ticks
///     the process was too late for are caught up (sim time stays on the wall-clock base).
///
/// Command checks (a rejected command is counted, logged (rate-limited) and never
/// integrated; the last good command stays): wrong size or non-finite u; epoch other than the
/// plant's; computed from a state older than the one of the command already held (out of
/// order); realtime only: computed from a state published more than stale.hold_after ago
/// (a resumed, stalled controller's stale output).
///
/// Divergence: a state that is not finite (the loop diverged, e.g. under too much latency) is
/// published as it is, and every reader rejects it by name; the plant says once, at error
/// level, from which t, and its summary ends with "DIVERGED at t = ...". It runs to its end.
///
/// Stale command stream (realtime): no fresh good command for stale.hold_after -> PLANT_HOLDING
/// (the last good command stays applied); for stale.safe_after -> PLANT_SAFE, the safe action
/// control::safe_action (gravity compensation with damping); the first fresh good command
/// returns to PLANT_NORMAL. hold_after defaults to 50 ms: ten times the command DEADLINE, longer
/// than a planned failover (deadline + one period).
///
/// Loop latency, on the plant's own monotonic clock: state k published -> command with
/// state_seq = k received (a ring of publish times indexed by seq). The applied command's age
/// (tick time - publish time of the state it was computed from) is in every state message.
///
/// Owner changes (hot swap, realtime; docs/failover.md; measured by supervision::Handover,
/// common/supervision/handover.h). Several controllers write the command topic; EXCLUSIVE
/// ownership (strength, deadline, KEEP_LAST 1: the QoS profile)
/// delivers only the strongest live writer's commands, so the plant applies whatever arrives and
/// watches whose it is. A *fresh applied command* is a newly taken good command at the tick that
/// first applies it (re-applying the held command is not one). At every fresh applied command:
///   gap          tick time since the previous fresh applied command (also in plant steps);
///                the run's longest is max_command_gap.
///   step change  ||u_k - u_(k-1)|| when both are the same owner's: p50/p99 in PlantStatus.
///   owner change when its controller_id differs from the previous one's (counted only after
///                the loop closed): jump = ||u_new - u_old||, gap as above, and the switch time
///                - requested: the newest SwitchRequest (skyarm/controller/switch) named the new
///                  owner and arrived within hotswap.request_window: wall clock now minus the
///                  request's header.publish_time_ns (exact on one host; across hosts it
///                  includes the clock offset);
///                - failover (anything else): plant clock from receiving the old owner's last
///                  command to applying the new owner's first (a SIGKILLed owner: kill ->
///                  takeover, to within the one period between its last command and the kill).
///                Logged ("owner change N: ..."), in the summary ("switch N ...") and published
///                at once in PlantStatus (last_switch_*; owner, owner_changes).
/// Blend (realtime; common/supervision/command_blend.h, docs/failover.md): at every owner change
/// the plant does not step to the new owner's command; it applies the new owner's command plus
/// the difference (last applied - new owner's first), decaying linearly to zero over
/// hotswap.blend_time (40 ms; 0 turns it off). So no applied step exceeds the new owner's own
/// step change + (h / blend_time) x the unblended jump. The same blend follows the safe action.
/// Owner changes in the loop's first blend_time are not blended (start-up settles on the
/// strongest controller; the first command was whichever arrived first).
/// The change is recorded when its blend ends: "jump" (last_switch_jump in PlantStatus, the
/// summary's "switch N ... jump") is then the largest applied step from the change to the
/// blend's end; "unblended" is ||u_new - u_old||, the jump without the blend; "bound" the bound.
/// Stale guard: a resumed (SIGSTOPped) controller regains ownership silently in Fast DDS 2.9;
/// commands it computed from states published more than stale.hold_after ago are rejected
/// (counted: commands_rejected_stale); the controller itself also stays silent after a stall
/// (components/controller/node.h).
///
/// Configuration consistency (docs/architecture.md): the plant publishes its effective
/// configuration (skyarm/config/effective) and reads every other process's. Its start waits,
/// after the readers and writers above, until it has the configuration of every process with a
/// configuration writer (one still missing after 3 s is read again by a new reader, logged as a
/// warning naming whose it has); any that differs from its own (a controller tuned for another h, an
/// observer with another Tc1, another clock mode) is named with the differing keys and, under
/// plant.config_mismatch = refuse, the plant exits 2 without closing the loop. A process that
/// joins later with another configuration is logged; a controller's commands are then rejected
/// (counted as "config" in the summary's rejections): a mismatched owner brings the plant to
/// HOLDING and SAFE, as a silent one does.
///
/// Parameters: deploy/config/plant.yaml (see PlantConfig), scenario YAML, common flags.

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "common/convert/convert.h"
#include "common/dynamics/plant.h"
#include "common/runtime/app.h"
#include "common/runtime/participant.h"
#include "common/stats/latency_histogram.h"
#include "common/sim/scenario.h"

namespace skyarm::components {

struct PlantConfig {
  double duration = -1.0;         ///< s of sim time; < 0: the scenario's duration; 0: until stopped (realtime)
  double hold_after = 0.05;       ///< stale.hold_after, s
  double safe_after = 0.25;       ///< stale.safe_after, s (> hold_after)
  dynamics::VectorN damping = (dynamics::VectorN() << 4, 4, 4, 2, 2, 2, 0.05, 0.05).finished();  ///< safe.damping
  double status_period = 0.2;     ///< s of wall time between PlantStatus samples
  bool publish_acceleration = true;  ///< measured eta_ddot in the state (observer mode a)
  int min_state_readers = 1;      ///< startup: readers of the state topic to wait for
  int min_truth_readers = 0;      ///< startup: readers of the truth topic to wait for (recorder, monitor)
  double command_timeout = 10.0;  ///< lockstep.command_timeout, s of wall time
  double republish_after = 0.25;  ///< lockstep.republish_after, s of wall time (< command_timeout)
  std::string source_id = "plant";
  double request_window = 5.0;    ///< hotswap.request_window, s: a SwitchRequest explains an owner change this long
  double blend_time = 0.04;       ///< hotswap.blend_time, s (>= 0; 0: off): bumpless transfer at owner changes
  /// plant.config_mismatch: "refuse" (default): a process whose configuration differs from the
  /// plant's stops the start (exit 2) and a controller's commands are rejected if it appears
  /// later; "warn": logged at error level only (the monitor alarms either way).
  std::string config_mismatch = "refuse";

  /// Reads deploy/config/plant.yaml. Throws config::ConfigError naming file and key.
  static PlantConfig load(const std::string& path);
};

class PlantNode {
 public:
  PlantNode(const PlantConfig& config, const sim::Scenario& scenario,
            const runtime::CommonOptions& common);
  ~PlantNode();

  /// Runs until the duration elapses, a stop is requested or SIM_SHUTDOWN arrives. Returns the
  /// exit code (0, or 1 on a lockstep command timeout).
  int run();

  /// One line per counter: samples, deadline misses, loop latency p50/p99/max, ...
  std::string summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::components
