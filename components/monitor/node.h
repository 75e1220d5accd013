#pragma once
/// @file
/// The guarantee monitor process (issue 4): watches the loop's topics with DEADLINE QoS, the
/// observer's and controllers' contracts and the plant's truth, checks every predefined-time
/// promise with common/monitor (the DDS-free core, shared with offline re-checks), publishes
/// alarms and writes a JSON report at exit.
///
/// I/O contract (realtime profiles | lockstep profiles)
///   reads      skyarm/plant/state           PlantState          monitor_periodic_reader  | lockstep_reader
///              skyarm/plant/truth           PlantTruth          monitor_periodic_reader  | lockstep_reader
///              skyarm/observer/estimate     DisturbanceEstimate monitor_periodic_reader  | lockstep_reader
///              skyarm/reference/trajectory  Reference           monitor_reference_reader | lockstep_reader
///              skyarm/controller/command    ControlCommand      monitor_command_reader   | lockstep_recorder_command_reader
///                                           (EXCLUSIVE: the owner's commands only)
///              skyarm/observer/status       ObserverStatus      status_reader   (Tc1, t0, sigma)
///              skyarm/controller/status     ControllerStatus    telemetry_reader | lockstep_reader
///                                           (Tc2, Tc3, t0, active, controller_id)
///              skyarm/plant/status          PlantStatus         status_reader   (the plant's loop latency)
///              skyarm/sim/control           SimControl          status_reader   (SIM_SHUTDOWN ends it)
///   publishes  skyarm/monitor/alarm         MonitorAlarm        alarm_writer (reliable, transient-local)
///
/// Every reader's listener (Fast DDS's thread, entity locks held) only copies each sample with
/// its arrival time, or the deadline-miss count, into a queue and wakes the loop; the loop
/// feeds common/monitor's Monitor in a fixed topic order, runs its time rules (start
/// watchdog, alarm clearing) at least every millisecond, then publishes and logs new alarms:
/// ALARM_DEADLINE_MISS (per topic and writer, one per episode), ALARM_START_TIMEOUT (a
/// required topic with no first sample after start_timeout_s, CAUSE_NOT_STARTED),
/// ALARM_PROMISE_BROKEN (with the cause) and ALARM_CLEARED (repeats the id it clears).
/// Lockstep profiles carry no DEADLINE, so lockstep runs count no misses.
///
/// It waits for no peer: the start watchdog is what reports a missing one. At exit (SIGINT,
/// SIGTERM or SIM_SHUTDOWN) it closes the promises and writes the report (--report PATH):
///   {"duration_s", "latency_budget_s", "all_held",
///    "deadline_misses": {"<topic>": {"total", "by_writer": {"<source_id>": n}}},
///    "latency": {"<link>": {"count", "p50_ms", "p99_ms", "max_ms"}}  (state, truth, estimate,
///        command, reference: receive - publish; state_to_command, state_to_estimate: publish
///        time of the output - publish time of the state it came from (header state_seq);
///        plant_loop: the plant's latest PlantStatus, count = reports, max over reports),
///    "promises": [{"subject", "kind", "epoch", "t0", "deadline", "tolerance",
///        "worst_after_deadline", "margin", "raw_max_after_deadline", "checks_after_deadline",
///        "verdict", "cause", "superseded", "detail"(, "source": "truth" | "S")}],
///    "alarms": [{"alarm_id", "kind", "cause", "subject", "writer", "value", "bound",
///        "t_check", "wall_time_s", "detail"}],
///    "start_watchdog": {"timeout_s", "fired", "missing": [topics], "started_late": [topics]},
///    "samples": {"<topic>": n}, "unmatched_estimates", "unmatched_states", "stale_epoch_samples"}
///
/// Configuration: deploy/config/monitor.yaml: section `monitor` (common/monitor's
/// MonitorConfig: tolerances, latency budget, window, start timeout, required topics) and
/// section `node` (source_id). --latency-budget overrides monitor.latency_budget_s (the sweep).

#include <memory>
#include <string>

#include "common/monitor/monitor.h"
#include "common/runtime/app.h"

namespace skyarm::components {

struct MonitorNodeConfig {
  monitor::MonitorConfig checks;
  std::string source_id = "monitor";
  std::string report_path;  ///< --report; empty: no report file
  /// deploy/config/monitor.yaml; throws config::ConfigError naming file and key.
  static MonitorNodeConfig load(const std::string& path);
};

class MonitorNode {
 public:
  MonitorNode(const MonitorNodeConfig& config, const runtime::CommonOptions& common);
  ~MonitorNode();
  /// Until a stop or SIM_SHUTDOWN; then writes the report. Returns the exit code (0; 1 if the
  /// report cannot be written).
  int run();
  std::string summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::components
