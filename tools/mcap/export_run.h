#pragma once
/// @file
/// `skyarm export FILE --out DIR`, second half (the first is the CSV per topic): from a
/// recording of a control loop, the outputs `skyarm sim` and the recorder write, rebuilt from the recorded samples by the SAME code as the recorder
/// (common/recording/loop_records.h -> sim::RecordAssembler, common/sim/record_assembly.h):
///   DIR/<law>.csv      the simulator's CSV (sim::write_csv; law from the controller status)
///   DIR/summary.json   the §7 metrics and the "distributed" section as the recorder computes
///                      them, plus "rebuilt_from" {file, tool, closed_cleanly, stopped,
///                      messages_read, undecodable}; distributed.recording names the file.
///                      The real-time factor comes from the loop samples' recorded log times
///                      (the recorder's own uses its wall clock between first and last take)
///   DIR/scenario.yaml  the recording's scenario (attachment "scenario.yaml", or --scenario)
///   DIR/fig*.png       tools/plot/plot_run.py, unless --no-plots
/// A loop = at least one decodable plant state (skyarm/plant/state) and one controller status
/// computed from a state (skyarm/controller/status). The clock mode (lockstep: eta_d from the
/// recorded references; realtime: from the scenario's reference signal) is the metadata
/// "skyarm.run" key "mode" (or --mode). The recording is read twice: the summary, metadata
/// and attachments first, then every message in file order (exactly the order the recorder
/// took them in, so a lockstep recording rebuilds the recorder's <law>.csv byte for byte).
/// A partial file (killed recorder) gives what was read.

#include <cstdint>
#include <string>

#include "common/recording/loop_records.h"

namespace skyarm::mcap::tools {

struct RunExportOptions {
  std::string file;      ///< the MCAP recording
  std::string out_dir;
  bool plots = true;
  std::string scenario;  ///< scenario YAML instead of the recording's attachment ("" = attachment)
  std::string mode;      ///< "lockstep" | "realtime" instead of the metadata ("" = metadata)
};

struct RunExportResult {
  enum class Status {
    kWritten,       ///< <law>.csv, summary.json, scenario.yaml (and the plots if asked)
    kNoLoop,        ///< no loop in the file: nothing written (see `message`)
    kMissingConfig, ///< a loop, but the scenario or the clock mode is missing (see `message`)
    kNoLaw,         ///< no usable controller status (cannot happen with a loop; kept for safety)
    kNoPlots,       ///< CSV/JSON written; the plots failed or python3-matplotlib is missing
  };
  Status status = Status::kNoLoop;
  std::string message;         ///< one line: why nothing (or no plot) was written
  std::string csv;             ///< DIR/<law>.csv when written
  std::string mode;            ///< the clock mode used
  std::uint64_t records = 0;
  std::uint64_t gaps = 0;      ///< steps with a missing piece (a lockstep run should have none)
  std::uint64_t undecodable = 0, rejected = 0;
};

/// Throws McapError (not MCAP / unreadable), config::ConfigError (--scenario file invalid, or
/// the attachment does not load), std::invalid_argument (--mode value), std::runtime_error
/// (an output cannot be written).
RunExportResult export_run(const RunExportOptions& options, const recording::LogFn& log);

}  // namespace skyarm::mcap::tools
