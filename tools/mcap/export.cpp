/// @file
/// `skyarm export`: see export.h.
#include "tools/mcap/export.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <stdexcept>

#include "common/mcap/mcap.h"
#include "tools/mcap/decode.h"

namespace skyarm::mcap::tools {
namespace {

struct Field {
  std::string name;
  bool is_sequence = false;
  std::vector<Cell> cells;
};

class CollectSink : public FieldSink {
 public:
  std::vector<Field> fields;
  void field(const std::string& name, Cell cell) override { fields.push_back({name, false, {std::move(cell)}}); }
  void sequence(const std::string& name, const std::vector<Cell>& cells) override {
    fields.push_back({name, true, cells});
  }
};

struct Column {
  std::string name;
  bool is_sequence = false;
  std::size_t width = 1;
};

struct ChannelState {
  const Decoder* decoder = nullptr;
  std::string topic, type;
  bool layout_known = false;
  std::vector<Column> layout;
  bool layout_conflict = false;
  std::size_t export_index = 0;
  std::unique_ptr<std::ofstream> out;
};

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  q += '"';
  return q;
}

void merge_layout(ChannelState& ch, const std::vector<Field>& fields) {
  if (!ch.layout_known) {
    for (const auto& f : fields) ch.layout.push_back({f.name, f.is_sequence, f.is_sequence ? f.cells.size() : 1});
    ch.layout_known = true;
    return;
  }
  if (fields.size() != ch.layout.size()) {
    ch.layout_conflict = true;
    return;
  }
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i].name != ch.layout[i].name) {
      ch.layout_conflict = true;
      return;
    }
    if (fields[i].is_sequence) ch.layout[i].width = std::max(ch.layout[i].width, fields[i].cells.size());
  }
}

}  // namespace

bool ExportResult::complete() const {
  if (!stopped.empty()) return false;
  for (const auto& t : topics) {
    if (t.undecodable > 0) return false;
  }
  return true;
}

std::string csv_file_name(const std::string& topic) {
  std::string n;
  for (char c : topic) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    n += ok ? c : '_';
  }
  if (n.empty()) n = "_";
  return n + ".csv";
}

ExportResult export_csv(const std::string& path, const std::string& out_dir, const std::vector<std::string>& topics) {
  ExportResult result;
  std::map<std::uint16_t, ChannelState> channels;
  const std::set<std::string> wanted(topics.begin(), topics.end());
  std::set<std::string> present;

  // Pass 1: channels, decoders, column layouts (sequence widths).
  {
    Reader reader(path);
    while (auto m = reader.next()) {
      const FileSummary& s = reader.summary();
      auto cit = s.channels.find(m->channel_id);
      if (cit == s.channels.end()) continue;
      auto [it, inserted] = channels.try_emplace(m->channel_id);
      ChannelState& ch = it->second;
      if (inserted) {
        ch.topic = cit->second.topic;
        auto sit = s.schemas.find(cit->second.schema_id);
        ch.type = sit == s.schemas.end() ? "" : sit->second.name;
        if (cit->second.message_encoding == "cdr") ch.decoder = find_decoder(ch.type);
      }
      present.insert(ch.topic);
      if (ch.decoder == nullptr || (!wanted.empty() && wanted.count(ch.topic) == 0)) continue;
      CollectSink sink;
      if (ch.decoder->decode(m->data, sink)) merge_layout(ch, sink.fields);
    }
    const FileSummary& s = reader.summary();
    for (const auto& [id, c] : s.channels) present.insert(c.topic);
    result.stopped = s.stopped;
    result.bytes_read = s.bytes_read;
    result.file_size = s.file_size;
    result.closed_cleanly = s.closed_cleanly;
    for (const auto& [id, c] : s.channels) {
      if (channels.count(id) == 0 && (wanted.empty() || wanted.count(c.topic) > 0)) {
        result.skipped.push_back(c.topic + ": no messages");
      }
    }
  }
  for (const auto& t : wanted) {
    if (present.count(t) == 0) {
      std::string known;
      for (const auto& p : present) known += (known.empty() ? "" : ", ") + p;
      throw std::invalid_argument("export: topic '" + t + "' is not in " + path + " (topics: " +
                                  (known.empty() ? "none" : known) + ")");
    }
  }

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("export: cannot create " + out_dir + ": " + ec.message());
  std::set<std::string> used_names;
  for (auto& [id, ch] : channels) {
    if (!wanted.empty() && wanted.count(ch.topic) == 0) continue;
    if (ch.decoder == nullptr) {
      result.skipped.push_back(ch.topic + " (" + (ch.type.empty() ? "no schema" : ch.type) +
                               "): not a SkyArm CDR type, not exported");
      continue;
    }
    if (ch.layout_conflict) {
      result.skipped.push_back(ch.topic + " (" + ch.type + "): messages decode to different field lists");
      continue;
    }
    std::string name = csv_file_name(ch.topic);
    if (used_names.count(name) > 0) name = name.substr(0, name.size() - 4) + "-" + std::to_string(id) + ".csv";
    used_names.insert(name);
    TopicExport te;
    te.topic = ch.topic;
    te.type = ch.type;
    te.file = (std::filesystem::path(out_dir) / name).string();
    ch.out = std::make_unique<std::ofstream>(te.file, std::ios::binary | std::ios::trunc);
    if (!*ch.out) throw std::runtime_error("export: cannot write " + te.file + ": " + std::strerror(errno));
    std::string header = "mcap.log_time_ns,mcap.publish_time_ns,mcap.sequence";
    for (const auto& c : ch.layout) {
      if (!c.is_sequence) {
        header += "," + csv_quote(c.name);
      } else {
        for (std::size_t k = 0; k < c.width; ++k) header += "," + csv_quote(c.name + "_" + std::to_string(k));
      }
    }
    *ch.out << header << "\n";
    ch.export_index = result.topics.size();
    result.topics.push_back(te);
  }

  // Pass 2: rows.
  Reader reader(path);
  std::string row;
  while (auto m = reader.next()) {
    auto it = channels.find(m->channel_id);
    if (it == channels.end() || !it->second.out) continue;
    ChannelState& ch = it->second;
    TopicExport& te = result.topics[ch.export_index];
    CollectSink sink;
    bool ok = ch.decoder->decode(m->data, sink) && sink.fields.size() == ch.layout.size();
    for (std::size_t i = 0; ok && i < sink.fields.size(); ++i) {
      ok = sink.fields[i].name == ch.layout[i].name && sink.fields[i].cells.size() <= ch.layout[i].width;
    }
    if (!ok) {
      if (te.undecodable++ == 0) {
        te.first_undecodable = "sequence " + std::to_string(m->sequence) + ", log time " + std::to_string(m->log_time);
      }
      continue;
    }
    row = std::to_string(m->log_time) + "," + std::to_string(m->publish_time) + "," + std::to_string(m->sequence);
    for (std::size_t i = 0; i < sink.fields.size(); ++i) {
      const Field& f = sink.fields[i];
      for (std::size_t k = 0; k < ch.layout[i].width; ++k) {
        row += ',';
        if (k < f.cells.size()) row += f.cells[k].is_string ? csv_quote(f.cells[k].text) : f.cells[k].text;
      }
    }
    row += '\n';
    ch.out->write(row.data(), static_cast<std::streamsize>(row.size()));
    ++te.rows;
  }
  for (auto& [id, ch] : channels) {
    if (!ch.out) continue;
    ch.out->flush();
    if (!*ch.out) {
      throw std::runtime_error("export: writing " + result.topics[ch.export_index].file + " failed: " +
                               std::strerror(errno));
    }
  }
  return result;
}

}  // namespace skyarm::mcap::tools
