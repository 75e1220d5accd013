/// @file
/// `skyarm export`: the simulator's outputs from a recorded loop, see export_run.h.
#include "tools/mcap/export_run.h"

#include <filesystem>
#include <optional>
#include <stdexcept>

#include "common/config/scenario_loader.h"
#include "common/mcap/mcap.h"
#include "common/runtime/topics.h"
#include "common/recording/raw_topic.h"

namespace skyarm::mcap::tools {
namespace {

std::string metadata_value(const FileSummary& s, const std::string& name, const std::string& key) {
  for (const auto& [n, m] : s.metadata) {
    if (n != name) continue;
    auto it = m.find(key);
    if (it != m.end()) return it->second;
  }
  return {};
}

/// Whether a message is a loop sample (without an assembler: no scenario to build one).
struct LoopProbe {
  std::uint64_t states = 0, statuses = 0;
  void see(const std::string& topic, const std::string& bytes) {
    if (topic == runtime::topic::kPlantState) {
      msg::PlantState s;
      if (recording::decode(bytes, &s)) ++states;
    } else if (topic == runtime::topic::kControllerStatus) {
      msg::ControllerStatus s;
      if (recording::decode(bytes, &s) && s.header().state_seq() != msg::kNoInput) ++statuses;
    }
  }
};

}  // namespace

RunExportResult export_run(const RunExportOptions& o, const recording::LogFn& log) {
  using recording::Fed;
  RunExportResult result;
  if (!o.mode.empty() && o.mode != "lockstep" && o.mode != "realtime") {
    throw std::invalid_argument("export: --mode '" + o.mode + "' is not lockstep or realtime");
  }
  // Pass 1: metadata and attachments.
  std::optional<sim::Scenario> scenario;
  std::string missing;
  std::string mode = o.mode;
  bool closed_cleanly = false;
  {
    Reader probe(o.file);
    const FileSummary& s = probe.read_all();
    closed_cleanly = s.closed_cleanly;
    if (!o.scenario.empty()) {
      scenario = config::load_scenario(o.scenario);
    } else if (std::optional<std::string> text = probe.attachment("scenario.yaml")) {
      scenario = config::load_scenario_from_string(*text, o.file + " (attachment scenario.yaml)");
    } else {
      missing = "the attachment \"scenario.yaml\" (the run's scenario; give --scenario FILE)";
    }
    if (mode.empty()) mode = metadata_value(s, "skyarm.run", "mode");
    if (mode.empty()) {
      missing += std::string(missing.empty() ? "" : " and ") +
                 "the metadata \"skyarm.run\" key \"mode\" (the clock mode; give --mode lockstep|realtime)";
    } else if (mode != "lockstep" && mode != "realtime") {
      missing += std::string(missing.empty() ? "" : " and ") + "a valid clock mode (metadata \"skyarm.run\" mode is '" +
                 mode + "'; give --mode lockstep|realtime)";
    }
  }
  result.mode = mode;

  // Pass 2: every message in file order.
  std::optional<sim::RecordAssembler> assembler;
  if (scenario && missing.empty()) assembler.emplace(*scenario, mode == "lockstep");
  LoopProbe probe;
  Reader reader(o.file);
  std::uint64_t messages = 0, first_ns = 0, last_ns = 0;
  bool any = false;
  std::string error;
  std::map<std::uint16_t, std::string> topic_of;
  while (std::optional<Message> m = reader.next()) {
    ++messages;
    auto t = topic_of.find(m->channel_id);
    if (t == topic_of.end()) {
      auto it = reader.summary().channels.find(m->channel_id);
      t = topic_of.emplace(m->channel_id, it == reader.summary().channels.end() ? std::string() : it->second.topic).first;
    }
    if (!assembler) {
      probe.see(t->second, m->data);
      continue;
    }
    const std::uint32_t before = assembler->epoch();
    const Fed f = recording::feed_raw(*assembler, t->second, m->data, &error);
    switch (f) {
      case Fed::kNotLoopTopic:
        continue;
      case Fed::kUndecodable:
        ++result.undecodable;
        continue;
      case Fed::kRejected:
        ++result.rejected;
        break;
      case Fed::kRestarted:
        log(recording::LogLevel::kInfo, "epoch " + std::to_string(before) + " -> " + std::to_string(assembler->epoch()) +
                                             ": the plant was reset, the rebuilt run restarts there");
        break;
      default:
        break;
    }
    if (!any) first_ns = m->log_time;
    any = true;
    last_ns = std::max(last_ns, m->log_time);
  }
  const FileSummary& s = reader.summary();
  const bool loop = assembler ? assembler->counts().state > 0 && assembler->counts().controller_status > 0
                              : probe.states > 0 && probe.statuses > 0;
  const std::uint64_t states = assembler ? assembler->counts().state : probe.states;
  const std::uint64_t statuses = assembler ? assembler->counts().controller_status : probe.statuses;
  if (!loop) {
    result.status = RunExportResult::Status::kNoLoop;
    result.message = "no simulator CSV or plots: " + o.file + " holds no control loop (" + std::to_string(states) +
                     " decodable " + runtime::topic::kPlantState + " and " + std::to_string(statuses) + " " +
                     runtime::topic::kControllerStatus + " samples; both are needed)";
    return result;
  }
  if (!missing.empty()) {
    result.status = RunExportResult::Status::kMissingConfig;
    result.message = "cannot rebuild <law>.csv, summary.json and the plots: " + o.file + " has no " + missing;
    return result;
  }

  recording::LoopOutputOptions out;
  out.out_dir = o.out_dir;
  out.plots = o.plots;
  out.title = scenario->name + " (recording " + std::filesystem::path(o.file).filename().string() + ", " + mode + ")";
  out.wall_seconds = last_ns > first_ns ? static_cast<double>(last_ns - first_ns) * 1e-9 : 0.0;
  out.no_state_hint = " in " + o.file;
  nlohmann::json recording;
  recording["mcap"] = o.file;
  recording["messages_read"] = messages;
  recording["undecodable"] = result.undecodable;
  recording["closed_cleanly"] = closed_cleanly;
  if (!s.stopped.empty()) recording["stopped"] = s.stopped;
  out.distributed_extra["recording"] = recording;
  nlohmann::json from = recording;
  from["file"] = o.file;
  from["tool"] = "skyarm export";
  from["note"] = "rebuilt by `skyarm export` from the samples recorded in " + o.file +
                 " (the recorder's own record assembly, common/recording/loop_records.h)";
  from.erase("mcap");
  out.summary_extra["rebuilt_from"] = from;
  const recording::LoopOutputResult r = recording::write_loop_outputs(*assembler, *scenario, out, log);
  result.records = r.records;
  result.gaps = r.gaps;
  result.csv = r.csv;
  using S = recording::LoopOutputResult::Status;
  switch (r.status) {
    case S::kWritten:
      result.status = RunExportResult::Status::kWritten;
      break;
    case S::kNoState:
    case S::kNoLaw:
      result.status = RunExportResult::Status::kNoLaw;
      result.message = "no simulator CSV: the recorded controller statuses name no known law";
      break;
    case S::kNoMatplotlib:
    case S::kPlotFailed:
      result.status = RunExportResult::Status::kNoPlots;
      result.message = "no plots (see above; --no-plots skips them): " + r.csv + " and summary.json are written";
      break;
  }
  return result;
}

}  // namespace skyarm::mcap::tools
