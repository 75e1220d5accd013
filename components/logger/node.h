#pragma once
/// @file
/// The logger process, i.e. the recorder: it subscribes to EVERY SkyArm topic
/// (runtime::kAllTopics) with pass-through readers (common/recording/raw_topic.h: the CDR
/// bytes exactly as received), writes them to an MCAP file (--mcap PATH or logger.mcap), and at
/// the end writes the SAME outputs as the in-process simulator (`skyarm sim`), rebuilt from the
/// decoded samples through common/sim's writers and the same plot script: <out>/<law>.csv,
/// <out>/summary.json, <out>/scenario.yaml, <out>/fig*.png. The rebuild is sim::RecordAssembler
/// fed by common/recording/loop_records.h, shared with `skyarm export`. Its participant is
/// UDPv4-only by default (main.cpp says why).
///
/// I/O contract (every reader a raw queue: every sample is taken, recorded, then decoded)
///   reads  skyarm/plant/state           PlantState          recorder_reader | lockstep_reader
///          skyarm/plant/truth           PlantTruth          recorder_reader | lockstep_reader
///          skyarm/plant/status          PlantStatus         status_reader
///          skyarm/reference/trajectory  ReferenceSegment    status_reader (transient-local: the segment
///                                                           sent before the recorder matched too)
///          skyarm/observer/estimate     DisturbanceEstimate recorder_reader | lockstep_reader
///          skyarm/observer/status       ObserverStatus      status_reader
///          skyarm/controller/command    ControlCommand      recorder_command_reader (EXCLUSIVE: the
///                                                           owner's commands; re-created to follow
///                                                           the plant's owner, supervision::OwnerFollow)
///                                                           | lockstep_recorder_command_reader
///          skyarm/controller/status     ControllerStatus    recorder_reader | lockstep_reader (every
///                                                           controller's own u, standby ones too)
///          skyarm/sim/control           SimControl          status_reader (SIM_SHUTDOWN ends the recording)
///          skyarm/controller/switch     SwitchRequest       request_reader
///          skyarm/monitor/alarm         MonitorAlarm        alarm_reader
///
/// The MCAP file (common/mcap): one channel per topic (message encoding "cdr", schema: the
/// type's ROS 2 msg definition, recorder_schemas.h; channel metadata dds_type, qos_profile,
/// mode). Each message: the payload bytes as received, log_time = the sample's reception
/// timestamp, publish_time = its source timestamp (both ns since 1970), sequence = the
/// writer's RTPS sequence number (low 32 bits). The run's configuration: metadata
/// "skyarm.run" (mode, domain, profiles, scenario file, netem spec from --netem or
/// SKYARM_NETEM, command line, host, start time), "skyarm.controller" (the scenario's
/// controller parameters), "skyarm.controllers" at close (every controller seen: law,
/// strength), attachments "scenario.yaml" (resolved; what `skyarm replay` loads),
/// "scenario.source.yaml", "qos_profiles.xml", "logger.yaml".
///
/// Crash safety: the loop polls every poll_period (5 ms) and calls Writer::flush_if_due(), so
/// a chunk is closed and flushed at most flush_period (0.5 s, must be <= 1 s) after it was
/// opened; a SIGKILLed recorder leaves every closed chunk readable. The file is opened before
/// any DDS entity: an unwritable path exits 2 naming it. A write failure during the run (disk
/// full) stops the recording with an error naming the file and the OS error, the CSV outputs
/// are still attempted, and the process exits 1; everything flushed before stays readable, and
/// the count reported ("N messages in the file stay readable", summary.json messages_written)
/// is what the file holds (mcap::Writer::messages_in_file).
///
/// Losses: per topic and per writer (GUID), received vs. the writer's RTPS sequence numbers
/// between the first and last sample received ("lost"), plus what DDS reports (on_sample_lost)
/// and what the writer published before the first sample received ("before_first"), in
/// summary.json distributed.recording and the summary line. The EXCLUSIVE command reader only
/// sees the owner's samples: after an ownership change the new owner's earlier (standby)
/// commands count as before_first, never as lost.
///
/// Rebuilding sim::StepRecord k (the simulator's record of step k) from samples:
///   t, eta, eta_dot      state k (header.seq = k)
///   delta                truth k
///   delta_hat, S         the estimate with header.state_seq = k
///   rho, surface_norm    the status, with state_seq = k, of the controller whose command the
///                        plant applied after state k (state k+1's applied_controller; the only
///                        controller in a plain run)
///   eta_d, eta_dot_d     eta_d(t_k) from the recorded reference segment in force at t_k, so w is
///                        the plant's true tracking error at t_k. In lockstep that is what the
///                        controller compared with; in realtime the controller evaluates the
///                        reference at its own current time (its status's reference_time): that
///                        lead is reported as distributed.reference_lead_s in summary.json.
///   u, saturated         state k+1's u_applied and saturated (what was really integrated over
///                        [t_k, t_(k+1)]); for the last step, the command computed from state k
///                        through the plant's actuator limit (dynamics::Plant::saturate), as the
///                        simulator records it.
/// In lockstep every piece must be present (a gap is an error: exit 1). In realtime a lost
/// best-effort sample is filled with the previous step's value and counted in the summary
/// ("distributed" section of summary.json). A plant reset (new epoch) restarts the recording.
///
/// Parameters: --out, --no-plots, --csv-stride, --exact-csv, --mcap; deploy/config/logger.yaml
/// (out, plots, csv_stride, drain_quiet, source_id, mcap, mcap_compression, flush_period,
/// poll_period).

#include <memory>
#include <string>

#include "common/runtime/app.h"
#include "common/sim/scenario.h"

namespace skyarm::components {

struct LoggerConfig {
  std::string out_dir = "out/distributed";
  bool plots = true;
  int csv_stride = 1;
  std::string exact_csv;       ///< if set: every record with 17 significant digits (bit-level comparisons)
  double drain_quiet = 0.3;    ///< s without new samples after SIM_SHUTDOWN before writing
  std::string source_id = "logger";
  std::string mcap;                     ///< MCAP output file ("" = no recording)
  std::string mcap_compression = "none";  ///< none | zstd
  double flush_period = 0.5;            ///< s: a chunk is closed and flushed at least this often (<= 1)
  double poll_period = 0.005;           ///< s between takes from the readers
  std::string command_line;             ///< the process's argv, recorded in the file's metadata
  static LoggerConfig load(const std::string& path);
};

class LoggerNode {
 public:
  LoggerNode(const LoggerConfig& config, const sim::Scenario& scenario, const runtime::CommonOptions& common);
  ~LoggerNode();
  /// Records until SIM_SHUTDOWN or a stop, then writes the outputs. Exit code.
  int run();
  std::string summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::components
