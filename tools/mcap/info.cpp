/// @file
/// `skyarm info`: see info.h.
#include "tools/mcap/info.h"

#include <ctime>
#include <iomanip>
#include <sstream>

namespace skyarm::mcap::tools {

double ChannelInfo::rate_hz() const {
  if (messages < 2 || last_log_time <= first_log_time) return 0.0;
  return static_cast<double>(messages - 1) / (static_cast<double>(last_log_time - first_log_time) * 1e-9);
}

double InfoReport::duration_s() const {
  const Statistics& s = summary.statistics;
  if (s.message_count == 0 || s.message_end_time < s.message_start_time) return 0.0;
  return static_cast<double>(s.message_end_time - s.message_start_time) * 1e-9;
}

InfoReport inspect(const std::string& path) {
  InfoReport r;
  r.path = path;
  Reader reader(path);
  while (auto m = reader.next()) {
    if (reader.summary().channels.count(m->channel_id) == 0) {
      ++r.unknown_channel_messages;
      continue;
    }
    ChannelInfo& c = r.channels[m->channel_id];
    if (c.messages == 0) {
      c.first_log_time = c.last_log_time = m->log_time;
    } else {
      if (m->log_time < c.first_log_time) c.first_log_time = m->log_time;
      if (m->log_time > c.last_log_time) c.last_log_time = m->log_time;
    }
    ++c.messages;
    c.bytes += m->data.size();
  }
  r.summary = reader.summary();
  if (r.summary.recorded_statistics) {
    const Statistics& a = *r.summary.recorded_statistics;
    const Statistics& b = r.summary.statistics;
    std::ostringstream d;
    if (a.message_count != b.message_count) {
      d << "message count " << a.message_count << " in the summary, " << b.message_count << " read; ";
    }
    if (a.chunk_count != b.chunk_count) {
      d << "chunk count " << a.chunk_count << " in the summary, " << b.chunk_count << " read; ";
    }
    if (a.channel_message_counts != b.channel_message_counts) d << "per-channel message counts differ; ";
    if (b.message_count > 0 && (a.message_start_time != b.message_start_time || a.message_end_time != b.message_end_time)) {
      d << "message time range differs; ";
    }
    r.statistics_mismatch = d.str();
    if (!r.statistics_mismatch.empty()) r.statistics_mismatch.resize(r.statistics_mismatch.size() - 2);
  }
  return r;
}

std::string format_time(std::uint64_t ns) {
  const std::time_t secs = static_cast<std::time_t>(ns / 1000000000ull);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  std::ostringstream o;
  o << buf << '.' << std::setw(9) << std::setfill('0') << (ns % 1000000000ull) << 'Z';
  return o.str();
}

std::string format_info(const InfoReport& r) {
  const FileSummary& s = r.summary;
  const Statistics& st = s.statistics;
  std::ostringstream o;
  o << "file:           " << r.path << " (" << s.file_size << " bytes)\n";
  o << "header:         profile \"" << s.profile << "\", library \"" << s.library << "\"\n";
  o << "closed cleanly: " << (s.closed_cleanly ? "yes" : "no") << "\n";
  o << "read:           ";
  if (s.stopped.empty()) {
    o << "to the end (" << s.bytes_read << " bytes)\n";
  } else {
    o << "stopped at byte " << s.bytes_read << " of " << s.file_size << ": " << s.stopped << "\n";
  }
  std::string compressions;
  for (const auto& c : s.compressions) compressions += (compressions.empty() ? "" : ", ") + (c.empty() ? "none" : c);
  o << "chunks:         " << st.chunk_count << (compressions.empty() ? "" : " (" + compressions + ")") << "\n";
  o << "messages:       " << st.message_count << "\n";
  if (st.message_count > 0) {
    o << "start:          " << format_time(st.message_start_time) << "\n";
    o << "end:            " << format_time(st.message_end_time) << "\n";
    o << "duration:       " << std::fixed << std::setprecision(3) << r.duration_s() << " s\n";
    o.unsetf(std::ios::floatfield);
  }
  if (s.recorded_statistics) {
    o << "summary:        "
      << (r.statistics_mismatch.empty() ? "statistics agree with the data" : "MISMATCH: " + r.statistics_mismatch)
      << "\n";
  } else {
    o << "summary:        none (file not closed, or written without one)\n";
  }
  o << "channels:       " << s.channels.size() << "\n";
  std::size_t topic_w = 5, type_w = 4;
  for (const auto& [id, c] : s.channels) {
    topic_w = std::max(topic_w, c.topic.size());
    auto it = s.schemas.find(c.schema_id);
    type_w = std::max(type_w, it == s.schemas.end() ? std::size_t{9} : it->second.name.size());
  }
  o << "  " << std::left << std::setw(4) << "id" << std::setw(static_cast<int>(topic_w) + 2) << "topic"
    << std::setw(static_cast<int>(type_w) + 2) << "type" << std::right << std::setw(10) << "messages"
    << std::setw(12) << "rate (Hz)" << std::setw(14) << "bytes" << "  encoding\n";
  for (const auto& [id, c] : s.channels) {
    auto it = s.schemas.find(c.schema_id);
    const std::string type = it == s.schemas.end() ? (c.schema_id == 0 ? "(none)" : "(unknown)") : it->second.name;
    ChannelInfo ci;
    if (auto ct = r.channels.find(id); ct != r.channels.end()) ci = ct->second;
    std::ostringstream rate;
    rate << std::fixed << std::setprecision(1) << ci.rate_hz();
    o << "  " << std::left << std::setw(4) << id << std::setw(static_cast<int>(topic_w) + 2) << c.topic
      << std::setw(static_cast<int>(type_w) + 2) << type << std::right << std::setw(10) << ci.messages
      << std::setw(12) << rate.str() << std::setw(14) << ci.bytes << "  " << c.message_encoding
      << (it == s.schemas.end() ? "" : "/" + it->second.encoding) << "\n";
  }
  if (r.unknown_channel_messages > 0) {
    o << "  (" << r.unknown_channel_messages << " messages of undefined channels)\n";
  }
  for (const auto& [name, entries] : s.metadata) {
    o << "metadata:       " << name << "\n";
    for (const auto& [k, v] : entries) o << "  " << k << ": " << v << "\n";
  }
  for (const auto& a : s.attachment_names) o << "attachment:     " << a << "\n";
  return o.str();
}

}  // namespace skyarm::mcap::tools
