/// @file
/// Recording tools over the MCAP files the recorder (components/logger) writes:
///
///   skyarm play FILE [--rate R] [--loop] [--topics T,..] [--start S] [--duration D]
///       Republishes the recorded CDR bytes unchanged (pass-through writers registered under
///       the real type names, common/recording/raw_topic.h) with the original timing: message
///       i goes out at wall start + (log_time_i - log_time_first) / R. Each topic's writer uses
///       the topic's own writer profile for the recording's clock mode (metadata skyarm.run, or
///       --mode). Order per topic is the file's order. --start skips the first S s of the
///       recording, --duration plays D s of it, --loop repeats until Ctrl-C. Before the first
///       message it waits up to --wait s for every played topic to have a matched reader.
///
///   skyarm replay FILE --law L [--scenario FILE] [--controller ID] [--require-identical]
///       Controller replay, open loop and in-process: for every recorded command (the command
///       topic, or with --controller the ControllerStatus of that controller, standby ones
///       too), takes the state and estimate it was computed from (its header's state_seq and
///       estimate_seq) and eta_d from the recorded reference segments at the time the controller
///       evaluated it (the status's reference_time: for a command, its controller's status of the
///       same step), feeds them to control::make_controller(L,
///       scenario.model, scenario.controller) exactly as the controller process does (reset at
///       the first state of an epoch, step h * (k - k_prev)), and reports how the commands
///       differ: max and mean |u_replay - u_recorded| over every element, and how many
///       commands are bit-identical. The scenario is the recording's "scenario.yaml"
///       attachment unless --scenario is given. With the recorded law and parameters on a
///       lockstep recording every command is bit-identical (e2e test). --require-identical:
///       exit 1 unless they all are.
///
///   skyarm recheck FILE [--config monitor.yaml | --live-report R] [--json OUT] [--allow-partial]
///       Runs the guarantee monitor's checks (common/monitor, the same code as the live monitor
///       process) over a recording: every sample decoded and fed in file order with its log
///       time (the recorder's arrival time) as the arrival time, Monitor::tick at every sample,
///       up to the plant's SIM_SHUTDOWN as the live monitor. The configuration is the live
///       monitor's by default (docs/monitor.md). Prints every promise's verdicts, the misses
///       per topic and cause, the alarms, and (--json) the monitor's report.
///       Exit 0 if every promise held (paper band), 1 if one was broken or none could be
///       checked, 3 if the file is truncated or corrupt ("partial: stopped at byte N, verdicts
///       cover t <= T"; --allow-partial: 0/1 on the verdicts), 2 bad input.
///
/// Malformed or truncated files: the reader's error (exit 2), or a partial read that says
/// where it stopped (printed; the tools still use what was read).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "common/config/config_error.h"
#include "common/config/duration.h"
#include "common/config/scenario_loader.h"
#include "common/control/controllers.h"
#include "common/convert/convert.h"
#include "common/mcap/mcap.h"
#include "common/monitor/monitor.h"
#include "common/runtime/app.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/recording/raw_topic.h"
#include "tools/skyarm/commands.h"

namespace skyarm::tools {
namespace {

using recording::decode;
using recording::RawSample;

/// Opens a recording; a missing or foreign file is bad input (exit 2).
std::unique_ptr<mcap::Reader> open_recording(const std::string& path) {
  try {
    return std::make_unique<mcap::Reader>(path);
  } catch (const mcap::McapError& e) {
    throw std::invalid_argument(e.what());
  }
}

/// Prints where a partial read stopped (truncated / corrupt file), if it did.
void report_stop(const mcap::Reader& reader, const std::string& path) {
  const auto& s = reader.summary();
  if (!s.stopped.empty()) {
    std::cerr << "skyarm: " << path << ": partial read: " << s.stopped << " (" << s.statistics.message_count
              << " messages read before)\n";
  }
}

std::string metadata_value(const mcap::FileSummary& s, const std::string& name, const std::string& key) {
  for (const auto& [n, m] : s.metadata) {
    if (n != name) continue;
    auto it = m.find(key);
    if (it != m.end()) return it->second;
  }
  return {};
}

std::vector<std::string> split_list(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const auto& item : items) {
    std::stringstream ss(item);
    std::string t;
    while (std::getline(ss, t, ',')) {
      if (!t.empty()) out.push_back(t);
    }
  }
  return out;
}

// ---- play ---------------------------------------------------------------------------------

struct PlayOptions {
  std::string file;
  double rate = 1.0;
  bool loop = false;
  std::vector<std::string> topics;
  double start = 0.0;
  double duration = 0.0;  // 0: to the end
  double wait = 2.0;
  std::string mode;       // "" = the recording's
  runtime::DdsOptions dds;
};

/// One pass-through writer per played topic.
class RawWriter {
 public:
  RawWriter(runtime::Participant& participant, const runtime::TopicDescription& topic, const std::string& profile)
      : participant_(participant), topic_(topic), listener_(&counters_, nullptr) {
    writer_ = runtime::detail::create_writer(participant_, topic.name, recording::make_raw_type(topic), profile, -1,
                                             &listener_);
  }
  ~RawWriter() { runtime::detail::delete_writer(participant_, writer_); }
  bool write(RawSample& s) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = writer_->write(&s);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_time_ += dt;
    write_max_ = std::max(write_max_, dt);
    if (ok) {
      ++written_;
      return true;
    }
    ++failed_;
    return false;
  }
  int matched() const { return counters_.matched.load(); }
  std::uint64_t written() const { return written_; }
  std::uint64_t failed() const { return failed_; }
  const runtime::TopicDescription& topic() const { return topic_; }

 private:
  runtime::Participant& participant_;
  const runtime::TopicDescription& topic_;
  runtime::WriterCounters counters_;
  runtime::detail::WriterListener listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::uint64_t written_ = 0, failed_ = 0;

 public:
  double write_time_ = 0.0, write_max_ = 0.0;  ///< s in write(): total, worst
};

int play(const PlayOptions& o) {
  if (o.dds.security_dir()) {
    // Replaying a recording publishes every topic, commands included: no identity of a secured
    // domain may do that (common/runtime/security.cpp role_permissions), by design.
    throw config::ConfigError("(environment)", "SKYARM_SECURITY",
                              "skyarm play publishes every recorded topic, which no identity of a secured "
                              "domain may (docs/security.md); play into an unsecured domain");
  }
  if (!(o.rate > 0.0) || !std::isfinite(o.rate)) {
    throw config::ConfigError("(command line)", "--rate", "must be a finite number > 0");
  }
  // First pass over the file: channels, mode, and the topics to play.
  std::unique_ptr<mcap::Reader> probe = open_recording(o.file);
  const mcap::FileSummary& summary = probe->read_all();
  report_stop(*probe, o.file);
  std::string mode_name = o.mode.empty() ? metadata_value(summary, "skyarm.run", "mode") : o.mode;
  if (mode_name.empty()) mode_name = "realtime";
  if (mode_name != "realtime" && mode_name != "lockstep") {
    throw config::ConfigError("(command line)", "--mode", "'" + mode_name + "' is not realtime or lockstep");
  }
  const runtime::ClockMode mode = mode_name == "lockstep" ? runtime::ClockMode::kLockstep : runtime::ClockMode::kRealtime;
  const std::vector<std::string> wanted = split_list(o.topics);
  for (const auto& t : wanted) {
    if (!runtime::find_topic(t)) throw config::ConfigError("(command line)", "--topics", "'" + t + "' is not a SkyArm topic");
  }

  runtime::Participant participant(o.dds.participant("skyarm/play"));  // unsecured: refused above
  std::map<std::uint16_t, std::unique_ptr<RawWriter>> writers;  // channel id -> writer
  for (const auto& [id, ch] : summary.channels) {
    const runtime::TopicDescription* t = runtime::find_topic(ch.topic);
    if (!t) {
      std::cerr << "skyarm: " << o.file << ": channel " << id << " topic '" << ch.topic << "' is not a SkyArm topic: skipped\n";
      continue;
    }
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), ch.topic) == wanted.end()) continue;
    if (ch.message_encoding != "cdr") {
      std::cerr << "skyarm: " << o.file << ": channel " << ch.topic << " has encoding '" << ch.message_encoding
                << "', not cdr: skipped\n";
      continue;
    }
    const std::string profile = mode == runtime::ClockMode::kLockstep ? t->lockstep_writer : t->realtime_writer;
    writers[id] = std::make_unique<RawWriter>(participant, *t, profile);
  }
  if (writers.empty()) {
    throw std::invalid_argument(o.file + ": no recorded SkyArm topic to play" + (wanted.empty() ? "" : " among --topics"));
  }
  // Give the subscribers a chance to match (discovery takes a few hundred ms).
  const auto wait_until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait);
  while (std::chrono::steady_clock::now() < wait_until && !runtime::stop_requested()) {
    bool all = true;
    for (const auto& [id, w] : writers) all = all && w->matched() > 0;
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  std::uint64_t played = 0, passes = 0;
  RawSample sample;
  do {
    std::unique_ptr<mcap::Reader> reader = open_recording(o.file);
    std::optional<std::uint64_t> t_first;
    const auto wall_start = std::chrono::steady_clock::now();
    std::uint64_t this_pass = 0;
    while (!runtime::stop_requested()) {
      std::optional<mcap::Message> m = reader->next();
      if (!m) break;
      if (!t_first) t_first = m->log_time;
      const double t_rec = config::to_seconds(static_cast<std::int64_t>(m->log_time - std::min(m->log_time, *t_first)));
      if (t_rec < o.start) continue;
      if (o.duration > 0.0 && t_rec - o.start > o.duration) break;
      auto it = writers.find(m->channel_id);
      if (it == writers.end()) continue;
      const auto due = wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>((t_rec - o.start) / o.rate));
      std::this_thread::sleep_until(due);
      sample.bytes.swap(m->data);
      it->second->write(sample);
      ++this_pass;
    }
    if (passes == 0) report_stop(*reader, o.file);
    played += this_pass;
    ++passes;
    if (this_pass == 0) break;  // nothing in range: do not spin on --loop
  } while (o.loop && !runtime::stop_requested());
  std::uint64_t failed = 0;
  for (const auto& [id, w] : writers) {
    std::cout << w->topic().name << ": " << w->written() << " published"
              << (w->failed() ? ", " + std::to_string(w->failed()) + " refused" : "") << ", " << w->matched()
              << " reader(s); " << w->write_time_ << " s in write(), worst " << w->write_max_ * 1e3 << " ms\n";
    failed += w->failed();
  }
  std::cout << "played " << played << " messages in " << passes << " pass(es) at rate " << o.rate << "\n";
  // Let reliable writers deliver what is still in flight before the participant goes.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  return failed > 0 ? 1 : 0;
}

// ---- replay -------------------------------------------------------------------------------

struct ReplayOptions {
  std::string file;
  std::string law;
  std::string scenario;
  std::string controller;  // "" = the command topic
  bool require_identical = false;
};

struct RecordedCommand {
  std::uint32_t epoch = 0;
  std::uint64_t state_seq = 0, estimate_seq = 0;
  double reference_time = std::nan("");  // NaN: take it from the controller's status of the step
  dynamics::VectorN u = dynamics::VectorN::Zero();
  std::string controller_id;
};

int replay(const ReplayOptions& o) {
  const std::optional<control::Law> law = control::parse_law(o.law);
  if (!law) throw config::ConfigError("(command line)", "--law", "'" + o.law + "' is not ftsmc, aftsmc or pt-aftsmc");
  std::unique_ptr<mcap::Reader> reader = open_recording(o.file);

  using Key = std::pair<std::uint32_t, std::uint64_t>;  // (epoch, seq)
  std::map<Key, convert::PlantStateData> states;
  std::map<Key, convert::EstimateData> estimates;
  sim::ReferenceTrack references;
  std::map<std::tuple<std::uint32_t, std::uint64_t, std::string>, double> reference_times;  // (epoch, state_seq, id)
  std::vector<RecordedCommand> recorded;
  std::set<Key> seen_command;  // republished duplicates (same state) are one command
  std::uint64_t undecodable = 0, rejected = 0;
  std::map<std::uint16_t, std::string> topic_of;
  std::string error;
  while (std::optional<mcap::Message> m = reader->next()) {
    if (topic_of.find(m->channel_id) == topic_of.end()) {
      auto it = reader->summary().channels.find(m->channel_id);
      topic_of[m->channel_id] = it == reader->summary().channels.end() ? std::string() : it->second.topic;
    }
    const std::string& topic = topic_of[m->channel_id];
    if (topic == runtime::topic::kPlantState) {
      msg::PlantState s;
      if (!decode(m->data, &s)) { ++undecodable; continue; }
      convert::PlantStateData d;
      if (!convert::from_msg(s, &d, &error)) { ++rejected; continue; }
      states[{s.header().epoch(), s.header().seq()}] = d;
    } else if (topic == runtime::topic::kEstimate) {
      msg::DisturbanceEstimate s;
      if (!decode(m->data, &s)) { ++undecodable; continue; }
      convert::EstimateData d;
      if (!convert::from_msg(s, &d, &error)) { ++rejected; continue; }
      estimates[{s.header().epoch(), s.header().seq()}] = d;
    } else if (topic == runtime::topic::kReference) {
      msg::ReferenceSegment s;
      if (!decode(m->data, &s)) { ++undecodable; continue; }
      sim::ReferenceSegment d;
      if (!convert::from_msg(s, &d, &error)) { ++rejected; continue; }
      references.add(std::move(d));
    } else if (topic == runtime::topic::kCommand && o.controller.empty()) {
      msg::ControlCommand s;
      if (!decode(m->data, &s)) { ++undecodable; continue; }
      RecordedCommand c;
      if (!convert::from_msg(s, &c.u, &error)) { ++rejected; continue; }
      const auto& h = s.header();
      if (!seen_command.insert({h.epoch(), h.state_seq()}).second) continue;
      c.epoch = h.epoch();
      c.state_seq = h.state_seq();
      c.estimate_seq = h.estimate_seq();
      c.controller_id = s.controller_id().to_string();
      recorded.push_back(c);
    } else if (topic == runtime::topic::kControllerStatus) {
      msg::ControllerStatus s;
      if (!decode(m->data, &s)) { ++undecodable; continue; }
      const auto& h = s.header();
      if (h.state_seq() == msg::kNoInput) continue;
      reference_times[{h.epoch(), h.state_seq(), s.controller_id().to_string()}] = s.reference_time();
      if (s.controller_id().to_string() != o.controller) continue;
      if (!seen_command.insert({h.epoch(), h.state_seq()}).second) continue;
      RecordedCommand c;
      if (s.u().size() != static_cast<std::size_t>(dynamics::kDof) ||
          !std::all_of(s.u().begin(), s.u().end(), [](double v) { return std::isfinite(v); })) {
        ++rejected;
        continue;
      }
      for (int i = 0; i < dynamics::kDof; ++i) c.u[i] = s.u()[static_cast<std::size_t>(i)];
      c.epoch = h.epoch();
      c.state_seq = h.state_seq();
      c.estimate_seq = h.estimate_seq();
      c.reference_time = s.reference_time();
      c.controller_id = o.controller;
      recorded.push_back(c);
    }
  }
  report_stop(*reader, o.file);

  sim::Scenario scenario;
  if (!o.scenario.empty()) {
    scenario = config::load_scenario(o.scenario);
  } else {
    std::optional<std::string> text = reader->attachment("scenario.yaml");
    if (!text) {
      throw std::invalid_argument(o.file + ": no scenario.yaml attachment (not recorded by the SkyArm recorder?): give --scenario");
    }
    scenario = config::load_scenario_from_string(*text, o.file + " (attachment scenario.yaml)");
  }
  if (recorded.empty()) {
    throw std::invalid_argument(o.file + ": no recorded " +
                                (o.controller.empty() ? std::string("commands") : "status of controller '" + o.controller + "'"));
  }

  const dynamics::Model nominal(scenario.model);
  std::unique_ptr<control::Controller> controller = control::make_controller(*law, nominal, scenario.controller);
  const double h = scenario.control_period;
  bool armed = false;
  std::uint32_t epoch = 0;
  std::uint64_t last_k = 0;
  std::uint64_t compared = 0, identical = 0, missing_inputs = 0, out_of_order = 0;
  double max_diff = 0.0, sum_diff = 0.0;
  std::uint64_t worst_k = 0;
  for (const RecordedCommand& c : recorded) {
    const auto st = states.find({c.epoch, c.state_seq});
    const auto es = estimates.find({c.epoch, c.estimate_seq});
    double t_ref = c.reference_time;
    if (std::isnan(t_ref)) {
      const auto rt = reference_times.find({c.epoch, c.state_seq, c.controller_id});
      if (rt != reference_times.end()) t_ref = rt->second;
    }
    sim::ReferencePoint reference;
    if (st == states.end() || es == estimates.end() || !references.evaluate(t_ref, &reference)) {
      ++missing_inputs;
      continue;
    }
    double step_h = h;
    if (!armed || c.epoch != epoch) {
      epoch = c.epoch;
      controller->reset(st->second.t);
      armed = true;
    } else if (c.state_seq > last_k + 1) {
      step_h = static_cast<double>(c.state_seq - last_k) * h;
    } else if (c.state_seq <= last_k) {
      ++out_of_order;
      continue;
    }
    last_k = c.state_seq;
    const control::ControlOutput out = controller->step(convert::control_inputs(st->second, reference, es->second), step_h);
    ++compared;
    bool same = true;
    for (int i = 0; i < dynamics::kDof; ++i) {
      const double d = std::abs(out.u[i] - c.u[i]);
      if (std::memcmp(&out.u[i], &c.u[i], sizeof(double)) != 0) same = false;
      sum_diff += d;
      if (!(d <= max_diff)) {
        max_diff = std::isnan(d) ? INFINITY : d;
        worst_k = c.state_seq;
      }
    }
    if (same) ++identical;
  }
  const double mean = compared ? sum_diff / static_cast<double>(compared * dynamics::kDof) : 0.0;
  std::cout << "replayed " << control::to_string(*law) << " against "
            << (o.controller.empty() ? std::string("the recorded commands (") + recorded.front().controller_id + ")"
                                     : "controller '" + o.controller + "' (its status)")
            << " of " << o.file << "\n";
  std::cout << "commands: " << recorded.size() << " recorded, " << compared << " compared, " << missing_inputs
            << " without their recorded inputs, " << out_of_order << " out of order\n";
  char line[256];
  std::snprintf(line, sizeof line, "|u_replay - u_recorded|: max %.6g (state %llu), mean %.6g\n", max_diff,
                static_cast<unsigned long long>(worst_k), mean);
  std::cout << line;
  std::cout << "bit-identical: " << identical << " of " << compared << (identical == compared ? " (all)" : "") << "\n";
  if (undecodable || rejected) {
    std::cout << "samples skipped: " << undecodable << " undecodable, " << rejected << " rejected (size/finiteness)\n";
  }
  if (o.require_identical && (identical != compared || compared == 0 || missing_inputs > 0)) return 1;
  return 0;
}

// ---- recheck ------------------------------------------------------------------------------

struct RecheckOptions {
  std::string file;
  std::string config;
  std::string live_report;
  std::string json;
  bool allow_partial = false;
};

template <class H>
monitor::Meta meta_of(const H& h, std::uint64_t log_time) {
  monitor::Meta m;
  m.seq = h.seq();
  m.epoch = h.epoch();
  m.sim_time = h.sim_time();
  m.publish_ns = h.publish_time_ns();
  m.receive_ns = static_cast<std::int64_t>(log_time);
  m.source_id = h.source_id().to_string();
  m.state_seq = h.state_seq();
  return m;
}

/// Exit code of a re-check that could not read the whole file (documented in docs/monitor.md).
constexpr int kRecheckPartial = 3;

/// The configuration a recheck uses, and where it came from: --config; else the live
/// monitor's own (the "config" of --live-report, or of monitor_report.json beside the file);
/// else the built-in defaults (= deploy/config/monitor.yaml).
monitor::MonitorConfig recheck_config(const RecheckOptions& o, std::string* from) {
  if (!o.config.empty()) {
    *from = o.config + " (--config)";
    return monitor::MonitorConfig::load(o.config);
  }
  std::string report = o.live_report;
  if (report.empty()) {
    const std::filesystem::path beside = std::filesystem::path(o.file).parent_path() / "monitor_report.json";
    if (std::filesystem::exists(beside)) report = beside.string();
  }
  if (!report.empty()) {
    std::ifstream in(report);
    if (!in) throw config::ConfigError(report, "<file>", "cannot read the live monitor's report");
    nlohmann::json j;
    try {
      in >> j;
    } catch (const nlohmann::json::exception& e) {
      throw config::ConfigError(report, "<document>", std::string("not valid JSON: ") + e.what());
    }
    if (!j.is_object() || !j.contains("config")) {
      if (!o.live_report.empty()) throw config::ConfigError(report, "config", "missing: not a report of this monitor");
      *from = "built-in defaults (" + report + " holds no \"config\")";
      return monitor::MonitorConfig();
    }
    *from = report + " (the live monitor's configuration)";
    return monitor::MonitorConfig::from_json(j.at("config"), report + ": config");
  }
  *from = "built-in defaults (= deploy/config/monitor.yaml)";
  return monitor::MonitorConfig();
}

int recheck(const RecheckOptions& o) {
  std::string config_from;
  monitor::MonitorConfig config = recheck_config(o, &config_from);
  std::unique_ptr<mcap::Reader> reader = open_recording(o.file);
  if (config_from.find("live monitor") == std::string::npos) {
    // Not the live monitor's own configuration: the paper's bands from the recorded scenario,
    // as the live monitor takes them from its --scenario.
    mcap::Reader probe(o.file);
    while (probe.next() && !probe.attachment("scenario.yaml")) {
    }
    if (std::optional<std::string> text = probe.attachment("scenario.yaml")) {
      const sim::Scenario scenario = config::load_scenario_from_string(*text, o.file + " (attachment scenario.yaml)");
      config.observer_band = scenario.metrics.observer_band;
      config.tracking_band = scenario.metrics.tracking_band;
      config_from += "; bands from the recording's scenario.yaml";
    }
    if (metadata_value(probe.summary(), "skyarm.run", "mode") == "lockstep") {
      config.check_deadlines = false;  // as the live monitor in lockstep
      config_from += "; lockstep: no deadline accounting";
    }
  }
  std::optional<monitor::Monitor> mon;
  std::map<std::uint16_t, std::string> topic_of;
  std::uint64_t undecodable = 0, fed = 0;
  std::int64_t last_ns = 0;
  double last_sim_time = 0.0;
  bool shutdown = false;
  // The recorder writes each topic's queued samples in turn, so the file is in arrival order
  // per topic but not across topics: re-order by log time within kReorder_ns before feeding,
  // as the live monitor sees them (its time rules must not run ahead of a topic's samples).
  constexpr std::uint64_t kReorder_ns = 500'000'000;
  std::multimap<std::uint64_t, mcap::Message> pending;
  bool file_done = false;
  auto next_in_time_order = [&]() -> std::optional<mcap::Message> {
    while (!file_done && (pending.empty() || pending.rbegin()->first - pending.begin()->first < kReorder_ns)) {
      std::optional<mcap::Message> m = reader->next();
      if (!m) {
        file_done = true;
        break;
      }
      const std::uint64_t t = m->log_time;
      pending.emplace(t, std::move(*m));
    }
    if (pending.empty()) return std::nullopt;
    auto first = pending.begin();
    mcap::Message m = std::move(first->second);
    pending.erase(first);
    return m;
  };
  while (std::optional<mcap::Message> m = next_in_time_order()) {
    const std::int64_t t = static_cast<std::int64_t>(m->log_time);
    if (!mon) mon.emplace(config, t);
    if (topic_of.find(m->channel_id) == topic_of.end()) {
      auto it = reader->summary().channels.find(m->channel_id);
      topic_of[m->channel_id] = it == reader->summary().channels.end() ? std::string() : it->second.topic;
    }
    const std::string& topic = topic_of[m->channel_id];
    bool ok = true;
    if (topic == runtime::topic::kPlantState) {
      msg::PlantState s;
      if ((ok = decode(m->data, &s))) {
        mon->on_state({meta_of(s.header(), m->log_time), s.eta(), s.saturated(), s.applied_command_seq(),
                       s.applied_command_age()});
        last_sim_time = std::max(last_sim_time, s.header().sim_time());
      }
    } else if (topic == runtime::topic::kPlantTruth) {
      msg::PlantTruth s;
      if ((ok = decode(m->data, &s))) mon->on_truth({meta_of(s.header(), m->log_time), s.delta()});
    } else if (topic == runtime::topic::kEstimate) {
      msg::DisturbanceEstimate s;
      if ((ok = decode(m->data, &s))) mon->on_estimate({meta_of(s.header(), m->log_time), s.delta_hat(), s.s()});
    } else if (topic == runtime::topic::kReference) {
      msg::ReferenceSegment s;
      if ((ok = decode(m->data, &s))) {
        monitor::ReferenceSample r{meta_of(s.header(), m->log_time), {}};
        std::string why;
        if (convert::from_msg(s, &r.segment, &why)) {
          mon->on_reference(r);
        } else {
          std::cerr << "recheck: reference segment " << s.header().seq() << " rejected: " << why << "\n";
        }
      }
    } else if (topic == runtime::topic::kCommand) {
      msg::ControlCommand s;
      if ((ok = decode(m->data, &s))) mon->on_command({meta_of(s.header(), m->log_time), s.controller_id().to_string()});
    } else if (topic == runtime::topic::kObserverStatus) {
      msg::ObserverStatus s;
      if ((ok = decode(m->data, &s))) {
        monitor::ObserverContract c;
        c.meta = meta_of(s.header(), m->log_time);
        c.tc1 = s.tc1();
        c.t0 = s.t0();
        c.sigma = s.sigma();
        mon->on_observer_contract(c);
      }
    } else if (topic == runtime::topic::kControllerStatus) {
      msg::ControllerStatus s;
      if ((ok = decode(m->data, &s))) {
        monitor::ControllerContract c;
        c.meta = meta_of(s.header(), m->log_time);
        c.controller_id = s.controller_id().to_string();
        c.law = s.law().to_string();
        c.active = s.active();
        c.tc2 = s.tc2();
        c.tc3 = s.tc3();
        c.t0 = s.t0();
        mon->on_controller_contract(c);
      }
    } else if (topic == runtime::topic::kPlantStatus) {
      msg::PlantStatus s;
      if ((ok = decode(m->data, &s))) {
        mon->on_plant_loop({meta_of(s.header(), m->log_time), s.loop_latency_p50(), s.loop_latency_p99(), s.loop_latency_max()});
      }
    } else if (topic == runtime::topic::kConfig) {
      msg::EffectiveConfig s;
      if ((ok = decode(m->data, &s))) {
        monitor::ConfigSample c;
        c.meta = meta_of(s.header(), m->log_time);
        c.fingerprint = s.fingerprint();
        try {
          if (s.entries().size() != 0) c.entries = runtime::from_msg(s);
          mon->on_config(c);
        } catch (const std::invalid_argument&) {
          ok = false;  // counted as undecodable
        }
      }
    } else if (topic == runtime::topic::kSimControl) {
      // The live monitor stops at the plant's SIM_SHUTDOWN: so does the re-check.
      msg::SimControl s;
      if ((ok = decode(m->data, &s)) && s.command() == msg::SIM_SHUTDOWN) shutdown = true;
    } else {
      continue;
    }
    if (!ok) {
      ++undecodable;
      continue;
    }
    ++fed;
    last_ns = std::max(last_ns, t);
    mon->tick(t);
    if (shutdown) break;
  }
  const mcap::FileSummary& summary = reader->summary();
  const bool partial = !shutdown && !summary.stopped.empty();
  if (!mon) throw std::invalid_argument(o.file + ": no messages" + (partial ? " (" + summary.stopped + ")" : ""));
  mon->tick(last_ns);
  const auto& promises = mon->finish(last_ns);
  std::cout << "rechecked " << fed << " samples of " << o.file
            << (undecodable ? " (" + std::to_string(undecodable) + " undecodable, skipped)" : std::string())
            << (shutdown ? ", up to the plant's SIM_SHUTDOWN" : "") << "\n";
  std::cout << "configuration: " << config_from << "\n";
  for (const auto& p : promises) {
    char line[640];
    std::snprintf(line, sizeof line,
                  "promise %-22s %-10s paper band %-11s (worst after deadline %s, band %g), operational %s (tolerance "
                  "%g), deadline %.3f s%s%s\n",
                  p.subject.c_str(), p.kind.c_str(), monitor::to_string(p.verdict),
                  p.worst_after_deadline ? std::to_string(*p.worst_after_deadline).c_str() : "-", p.band,
                  monitor::to_string(p.level), p.tolerance, p.deadline,
                  p.verdict == monitor::Verdict::kBroken ? (std::string(", cause ") + monitor::to_string(p.cause)).c_str() : "",
                  p.superseded ? " (superseded)" : "");
    std::cout << line;
  }
  for (const char* topic : {monitor::kStateTopic, monitor::kTruthTopic, monitor::kEstimateTopic, monitor::kCommandTopic}) {
    std::cout << "deadline misses " << topic << ": " << mon->deadline_misses(topic) << " (host_timing "
              << mon->deadline_misses(topic, monitor::Cause::kHostTiming) << ", network "
              << mon->deadline_misses(topic, monitor::Cause::kNetwork) << ")\n";
  }
  std::size_t shown = 0;
  for (const auto& a : mon->alarms()) {
    if (++shown > 20) {
      std::cout << "... " << mon->alarms().size() - 20 << " more alarms (--json has them all)\n";
      break;
    }
    std::cout << "alarm " << a.alarm_id << " " << monitor::to_string(a.kind) << " " << monitor::to_string(a.cause) << " "
              << a.subject << ": " << a.detail << "\n";
  }
  nlohmann::json report = mon->report(last_ns);
  if (partial) {
    char line[256];
    std::snprintf(line, sizeof line, "partial: stopped at byte %llu of %llu, verdicts cover t <= %.3f s",
                  static_cast<unsigned long long>(summary.bytes_read), static_cast<unsigned long long>(summary.file_size),
                  last_sim_time);
    std::cout << line << " (" << summary.stopped << ")\n";
    report["partial"] = {{"stopped_at_byte", summary.bytes_read},
                         {"file_size_bytes", summary.file_size},
                         {"verdicts_cover_t_le_s", last_sim_time},
                         {"reason", summary.stopped}};
  } else {
    report["partial"] = nullptr;
  }
  report["config_source"] = config_from;
  std::cout << "verdict: " << (mon->all_held() ? "all promises held" : "NOT all promises held")
            << " (paper band); " << (mon->none_lost() ? "none lost" : "a promise LOST") << " (operational tolerance)"
            << (partial ? "; PARTIAL recording" : "") << "; configuration "
            << (mon->configuration_consistent() ? "consistent" : "MISMATCHED (see the config_mismatch alarms)") << "\n";
  if (!o.json.empty()) {
    std::ofstream out(o.json);
    out << report.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write " + o.json);
  }
  if (partial && !o.allow_partial) {
    std::cout << "exit " << kRecheckPartial << ": the recording is partial (--allow-partial: exit on the verdicts)\n";
    return kRecheckPartial;
  }
  return mon->all_held() ? 0 : 1;
}

}  // namespace

void register_record_commands(CLI::App& app, int* exit_code) {
  {
    auto o = std::make_shared<RecheckOptions>();
    CLI::App* cmd = app.add_subcommand(
        "recheck", "Run the guarantee monitor's checks over a recording and report its verdicts");
    cmd->add_option("FILE", o->file, "MCAP recording")->required();
    cmd->add_option("--config", o->config,
                    "monitor configuration YAML (default: the live monitor's, from --live-report or "
                    "monitor_report.json beside FILE; else the built-in defaults = deploy/config/monitor.yaml)");
    cmd->add_option("--live-report", o->live_report, "the live monitor's report: its \"config\" is used");
    cmd->add_option("--json", o->json, "also write the monitor's JSON report here");
    cmd->add_flag("--allow-partial", o->allow_partial,
                  "a truncated or corrupt file exits on its verdicts (0/1) instead of 3");
    cmd->callback([o, exit_code] { *exit_code = recheck(*o); });
  }
  {
    auto o = std::make_shared<PlayOptions>();
    CLI::App* cmd = app.add_subcommand(
        "play", "Republish a recording's messages (the recorded CDR bytes) with the original timing");
    cmd->add_option("FILE", o->file, "MCAP recording")->required();
    cmd->add_option("--rate", o->rate, "playback speed factor (2: twice as fast)")->capture_default_str();
    cmd->add_flag("--loop", o->loop, "play again from the start until Ctrl-C");
    cmd->add_option("--topics", o->topics, "only these topics (comma-separated or repeated)");
    cmd->add_option("--start", o->start, "skip the first S s of the recording")->check(CLI::NonNegativeNumber);
    cmd->add_option("--duration", o->duration, "play D s of the recording (0: to the end)")->check(CLI::NonNegativeNumber);
    cmd->add_option("--wait", o->wait, "s to wait for readers of every played topic before starting")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_option("--mode", o->mode, "writer QoS profiles: realtime | lockstep (default: the recording's mode)");
    runtime::add_dds_options(*cmd, &o->dds, /*security=*/false);  // play refuses a secured domain
    cmd->callback([o, exit_code] {
      runtime::install_signal_handling();
      *exit_code = play(*o);
    });
  }
  {
    auto o = std::make_shared<ReplayOptions>();
    CLI::App* cmd = app.add_subcommand(
        "replay",
        "Controller replay: feed a recording's state, estimate and reference into a controller (open loop, "
        "in-process) and compare its commands with the recorded ones");
    cmd->add_option("FILE", o->file, "MCAP recording")->required();
    cmd->add_option("--law", o->law, "controller under test: ftsmc | aftsmc | pt-aftsmc")->required();
    cmd->add_option("--scenario", o->scenario, "scenario YAML (default: the recording's scenario.yaml attachment)");
    cmd->add_option("--controller", o->controller,
                    "compare with this controller's recorded status u (standby controllers too) instead of the command topic");
    cmd->add_flag("--require-identical", o->require_identical, "exit 1 unless every command is bit-identical");
    cmd->callback([o, exit_code] { *exit_code = replay(*o); });
  }
}

}  // namespace skyarm::tools
