#pragma once
/// @file
/// The IDL side of rebuilding a distributed run's simulator outputs, shared by the recorder
/// (components/logger, live samples) and `skyarm export` (tools/mcap/export_run.h, the same
/// samples read back from the recording): library skyarm_loop_records.
///
///   feed(...)          one decoded sample (PlantState, PlantTruth, DisturbanceEstimate,
///                      ReferenceSegment, ControllerStatus, ControlCommand) -> convert::from_msg
///                      (size/finiteness checks) -> sim::RecordAssembler (common/sim/
///                      record_assembly.h: the slots, the epoch rule, build()). Samples with
///                      state_seq == kNoInput are not steps (ignored).
///   feed_raw(...)      the same from a topic name and CDR bytes (decode<T>, raw_topic.h).
///   write_loop_outputs the simulator's outputs from the assembler: <out>/scenario.yaml (the
///                      resolved scenario, config::emit_scenario_yaml), <out>/<law>.csv
///                      (sim::write_csv, every csv_stride-th record), optionally an exact CSV
///                      (every record, %.17g), <out>/summary.json (sim::summary_json with the
///                      §7 metrics of sim::compute_metrics, plus a "distributed" section: mode,
///                      records, samples per kind, missing pieces, rejected samples, recording
///                      restarts, reference_lead_s p50/p99/max/steps_behind_state, and what the
///                      caller adds), and with plots the figures of tools/plot/plot_run.py
///                      (--dir --tc1 --tc23 --title --laws, as `skyarm sim` runs it).
///                      Messages go through the caller's log function (the logger: spdlog).

#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/sim/record_assembly.h"
#include "common/sim/scenario.h"
#include "idl/skyarm.h"

namespace skyarm::recording {

enum class Fed {
  kUsed,          ///< filed into the assembler
  kRestarted,     ///< filed; a new epoch restarted the recording (the plant was reset)
  kOldEpoch,      ///< a late sample of an older epoch: ignored
  kNoInput,       ///< state_seq == kNoInput (not computed from a state): ignored
  kRejected,      ///< converts to no valid sample (error says why): counted, not used
  kUndecodable,   ///< feed_raw: the bytes do not deserialize as the topic's type
  kNotLoopTopic,  ///< feed_raw: not one of the six topics above
};

Fed feed(sim::RecordAssembler& a, const msg::PlantState& s, std::string* error);
Fed feed(sim::RecordAssembler& a, const msg::PlantTruth& s, std::string* error);
Fed feed(sim::RecordAssembler& a, const msg::DisturbanceEstimate& s, std::string* error);
Fed feed(sim::RecordAssembler& a, const msg::ReferenceSegment& s, std::string* error);
Fed feed(sim::RecordAssembler& a, const msg::ControllerStatus& s, std::string* error);
Fed feed(sim::RecordAssembler& a, const msg::ControlCommand& s, std::string* error);
Fed feed_raw(sim::RecordAssembler& a, const std::string& topic, const std::string& bytes, std::string* error);

enum class LogLevel { kInfo, kWarn, kError };
using LogFn = std::function<void(LogLevel, const std::string&)>;

struct LoopOutputOptions {
  std::string out_dir;
  int csv_stride = 1;
  std::string exact_csv;        ///< "" = none
  bool plots = true;
  std::string title;            ///< the plots' title
  double wall_seconds = 0.0;    ///< wall time the samples span (real-time factor; 0: unknown -> 0)
  std::string no_state_hint;    ///< appended to "nothing recorded: no plant state arrived"
  nlohmann::json distributed_extra = nlohmann::json::object();  ///< merged into summary.distributed
  nlohmann::json summary_extra = nlohmann::json::object();      ///< merged into the summary's top level
};

struct LoopOutputResult {
  enum class Status {
    kWritten,       ///< CSV, summary, scenario (and plots if asked) written
    kNoState,       ///< no plant state: nothing written
    kNoLaw,         ///< no controller status: cannot tell the law, nothing written
    kNoMatplotlib,  ///< plots asked, python3 or its matplotlib missing: CSV/JSON written
    kPlotFailed,    ///< plot_run.py failed: CSV/JSON written
  };
  Status status = Status::kNoState;
  std::string csv;              ///< <out>/<law>.csv
  std::uint64_t records = 0;
  std::uint64_t gaps = 0;       ///< steps with a missing piece (sum of missing)
  bool ok() const { return status == Status::kWritten; }
};

/// Builds the records and writes the outputs (see the file comment). Throws std::runtime_error
/// naming the path when a file cannot be written.
LoopOutputResult write_loop_outputs(const sim::RecordAssembler& assembler, const sim::Scenario& scenario,
                                    const LoopOutputOptions& options, const LogFn& log);

}  // namespace skyarm::recording
