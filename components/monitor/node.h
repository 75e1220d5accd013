#pragma once
/// @file
/// The guarantee monitor process (docs/monitor.md): watches the loop's topics with DEADLINE QoS, the
/// observer's and controllers' contracts and the plant's truth, checks every predefined-time
/// promise with common/monitor (the DDS-free core, shared with offline re-checks), publishes
/// alarms and writes a JSON report at exit.
///
/// I/O contract (realtime profiles | lockstep profiles)
///   reads      skyarm/plant/state           PlantState          monitor_periodic_reader  | lockstep_reader
///              skyarm/plant/truth           PlantTruth          monitor_periodic_reader  | lockstep_reader
///              skyarm/observer/estimate     DisturbanceEstimate monitor_periodic_reader  | lockstep_reader
///              skyarm/reference/trajectory  ReferenceSegment    status_reader            | status_reader
///              skyarm/controller/command    ControlCommand      monitor_command_reader   | lockstep_recorder_command_reader
///                                           (EXCLUSIVE: the owner's commands only; no DEADLINE:
///                                           re-created to follow the plant's owner,
///                                           supervision::OwnerFollow)
///              skyarm/observer/status       ObserverStatus      status_reader   (Tc1, t0, sigma)
///              skyarm/controller/status     ControllerStatus    monitor_periodic_reader  | lockstep_reader
///                                           (Tc2, Tc3, t0, active, controller_id; realtime:
///                                           through the controllers' filter SKYARM_CONTRACT,
///                                           the active one's contract changes and every 50th;
///                                           the loop drops repeats. Lockstep: every status)
///              skyarm/plant/status          PlantStatus         status_reader   (the plant's loop latency)
///              skyarm/sim/control           SimControl          status_reader   (SIM_SHUTDOWN ends it)
///              skyarm/config/effective      EffectiveConfig     config_reader   (every process's configuration)
///   publishes  skyarm/monitor/alarm         MonitorAlarm        alarm_writer (reliable, transient-local)
///              skyarm/config/effective      EffectiveConfig     config_writer (its own, once)
///
/// The loop takes every sample from its reader's history, stamped with the time Fast DDS
/// received it (the command reader, KEEP_LAST 1, has its listener copy each sample with its
/// arrival time into a queue instead); it wakes when the monitor's next time rule falls due,
/// and at least once per deadline period (Monitor::next_due_ns), feeds common/monitor's
/// Monitor in a fixed topic order, runs its time rules (silences, start watchdog, alarm
/// clearing), then publishes new alarms on the alarm topic (every one) and logs them (at most
/// one line per topic per second; promise verdicts at once): ALARM_DEADLINE_MISS (per silence
/// of a writer, decided on arrival gaps: docs/monitor.md), ALARM_START_TIMEOUT,
/// ALARM_PROMISE_BROKEN (the paper's band, then the operational tolerance, with the cause)
/// ALARM_CLEARED (repeats the id it clears) and ALARM_CONFIG_MISMATCH (a process whose
/// configuration differs from the plant's, naming the keys: logged at once, error level). The alarm topic's cause enum has no host /
/// network split: both travel as CAUSE_LATENCY with the detail naming which. In lockstep
/// mode there is no deadline accounting (a step has no wall-clock period).
///
/// It waits for no peer: the start watchdog is what reports a missing one. At exit (SIGINT,
/// SIGTERM or SIM_SHUTDOWN) it closes the promises and writes the report (--report PATH;
/// every key and unit: docs/monitor.md, "The report").
///
/// Configuration: deploy/config/monitor.yaml: section `monitor` (common/monitor's
/// MonitorConfig) and section `node` (source_id). The paper's bands come from --scenario
/// (metrics.observer_band / tracking_band). --latency-budget overrides
/// monitor.latency_budget_s (the sweep); --quiet (or SKYARM_QUIET=1) keeps only the promise
/// verdicts on the console.

#include <memory>
#include <string>

#include "common/monitor/monitor.h"
#include "common/runtime/app.h"
#include "common/sim/scenario.h"

namespace skyarm::components {

struct MonitorNodeConfig {
  monitor::MonitorConfig checks;
  std::string source_id = "monitor";
  std::string report_path;  ///< --report; empty: no report file
  bool quiet = false;       ///< --quiet or SKYARM_QUIET=1 (skyarm launch -q): the console shows only promise verdicts
  /// deploy/config/monitor.yaml; throws config::ConfigError naming file and key.
  static MonitorNodeConfig load(const std::string& path);
};

class MonitorNode {
 public:
  /// `scenario`: what this process publishes as its configuration (the plant compares it).
  MonitorNode(const MonitorNodeConfig& config, const sim::Scenario& scenario, const runtime::CommonOptions& common);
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
