#pragma once
/// @file
/// `skyarm export FILE --out DIR` (library skyarm_mcap_export, Fast DDS builds): one CSV per
/// topic, each message's CDR payload decoded into its SkyArm type (tools/mcap/decode.h).
///
/// CSV layout (RFC 4180: fields with a comma, quote, CR or LF are double-quoted, quotes
/// doubled), one header row, one row per message in file order:
///   mcap.log_time_ns, mcap.publish_time_ns, mcap.sequence   (the MCAP message record; the
///   prefix keeps them apart from the type's own fields, e.g. SampleHeader.publish_time_ns)
///   header.seq, header.epoch, ..., eta_0 .. eta_(n-1), ..., every field of the type in IDL order
/// A sequence field becomes a column group name_0..name_(n-1), n the longest it is in that
/// topic; a shorter sequence leaves the rest of its group empty. Integers decimal, doubles
/// %.17g (exact round trip; nan, inf, -inf), booleans 1/0, enums as their numeric value.
/// File name: the topic with every character other than [A-Za-z0-9_-] replaced by '_', plus
/// ".csv" (skyarm/plant/state -> skyarm_plant_state.csv).
///
/// The file is read twice (column widths, then rows). Topics of a type that is not a SkyArm
/// type are skipped (listed in `skipped`). A payload that does not deserialize is counted per
/// topic and left out of the CSV.
///
/// `skyarm export` then also writes the simulator's outputs for a recorded control loop
/// (<law>.csv, summary.json, scenario.yaml, fig*.png): tools/mcap/export_run.h.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace skyarm::mcap::tools {

struct TopicExport {
  std::string topic, type, file;
  std::uint64_t rows = 0;
  std::uint64_t undecodable = 0;         ///< payloads that failed to deserialize
  std::string first_undecodable;         ///< "sequence 17, log time ..." of the first
};

struct ExportResult {
  std::vector<TopicExport> topics;       ///< exported, in channel id order
  std::vector<std::string> skipped;      ///< "topic (type): why"
  std::string stopped;                   ///< the reader's stop reason ("" if read to the end)
  std::uint64_t bytes_read = 0, file_size = 0;
  bool closed_cleanly = false;
  /// Everything was exported: read to the end and every payload decoded.
  bool complete() const;
};

/// Exports `path` into `out_dir` (created if missing). `topics`: only these (every one must
/// exist in the file: std::invalid_argument otherwise); empty: all. Throws McapError for a file
/// that cannot be opened or is not MCAP, std::runtime_error if a CSV cannot be written.
ExportResult export_csv(const std::string& path, const std::string& out_dir, const std::vector<std::string>& topics);

/// The CSV file name for a topic.
std::string csv_file_name(const std::string& topic);

}  // namespace skyarm::mcap::tools
