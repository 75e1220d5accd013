#pragma once
/// @file
/// `skyarm info FILE` (library skyarm_mcap_info, no Fast DDS): what an MCAP file holds and
/// whether it is complete. Reads the whole file front to back with skyarm::mcap::Reader (so a
/// file from a killed recorder, without summary, is described up to its last closed chunk) and
/// reports topics, types, message counts, rates, duration, metadata, attachments, whether the
/// file was closed cleanly, whether the summary's statistics agree with the data, and where
/// and why reading stopped.

#include <cstdint>
#include <map>
#include <string>

#include "common/mcap/mcap.h"

namespace skyarm::mcap::tools {

struct ChannelInfo {
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;          ///< payload bytes
  std::uint64_t first_log_time = 0, last_log_time = 0;
  /// Messages per second over [first, last] ((n - 1) / span); 0 with fewer than two messages.
  double rate_hz() const;
};

struct InfoReport {
  std::string path;
  FileSummary summary;
  std::map<std::uint16_t, ChannelInfo> channels;  ///< by channel id (messages seen)
  std::uint64_t unknown_channel_messages = 0;      ///< messages of a channel never defined
  /// Empty if the summary's Statistics record agrees with what was read (or there is none);
  /// else what differs.
  std::string statistics_mismatch;
  double duration_s() const;
};

/// Reads `path` completely. Throws McapError if it cannot be opened or is not MCAP.
InfoReport inspect(const std::string& path);

/// The human-readable report `skyarm info` prints.
std::string format_info(const InfoReport& report);

/// "2026-12-15T12:54:25.123456789Z" for ns since 1970.
std::string format_time(std::uint64_t ns);

}  // namespace skyarm::mcap::tools
