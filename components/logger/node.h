#pragma once
/// @file
/// The logger process: records what the distributed loop published and, at the end, writes the
/// SAME outputs as the in-process simulator (`skyarm sim`), through common/sim's writers and the
/// same plot script: <out>/<law>.csv, <out>/summary.json, <out>/scenario.yaml, <out>/fig*.png.
///
/// I/O contract (all readers in queue mode: every sample is kept)
///   reads  skyarm/plant/state           PlantState          recorder_reader | lockstep_reader
///          skyarm/plant/truth           PlantTruth          recorder_reader | lockstep_reader
///          skyarm/observer/estimate     DisturbanceEstimate recorder_reader | lockstep_reader
///          skyarm/reference/trajectory  Reference           recorder_reader | lockstep_reader
///          skyarm/controller/command    ControlCommand      recorder_command_reader | lockstep_recorder_command_reader
///          skyarm/controller/status     ControllerStatus    recorder_reader | lockstep_reader
///          skyarm/sim/control           SimControl          status_reader (SIM_SHUTDOWN ends the recording)
///
/// Rebuilding sim::StepRecord k (the simulator's record of step k) from samples:
///   t, eta, eta_dot      state k (header.seq = k)
///   delta                truth k
///   delta_hat, S         the estimate with header.state_seq = k
///   rho, surface_norm    the status, with state_seq = k, of the controller whose command the
///                        plant applied after state k (state k+1's applied_controller; the only
///                        controller in a plain run)
///   eta_d, eta_dot_d     lockstep: the reference that status names (header.reference_seq,
///                        the one for t_k). Realtime: eta_d(t_k) from the scenario's reference
///                        signal, so w is the plant's true tracking error at t_k; the reference
///                        the controller used may be later (it runs on its own clock): that
///                        lead is reported as distributed.reference_lead_s in summary.json.
///   u, saturated         state k+1's u_applied and saturated (what was really integrated over
///                        [t_k, t_(k+1)]); for the last step, the command computed from state k
///                        through the plant's actuator limit (dynamics::Plant::saturate), as the
///                        simulator records it.
/// In lockstep every piece must be present (a gap is an error: exit 1). In realtime a lost
/// best-effort sample is filled with the previous step's value and counted in the summary
/// ("distributed" section of summary.json). A plant reset (new epoch) restarts the recording.
///
/// Parameters: --out, --no-plots, --csv-stride, --exact-csv; deploy/config/logger.yaml.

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
