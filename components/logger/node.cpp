#include "components/logger/node.h"

#include <sys/utsname.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/config/config_error.h"
#include "common/config/scenario_loader.h"
#include "common/config/yaml_reader.h"
#include "common/mcap/mcap.h"
#include "common/runtime/clock.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"
#include "common/stats/latency_histogram.h"
#include "common/supervision/owner_follow.h"
#include "common/recording/loop_records.h"
#include "common/recording/raw_topic.h"
#include "common/recording/recorder_schemas.h"

namespace skyarm::components {
// The recording library (common/recording): pass-through types, schemas, loop records.
using recording::RawSample;
using recording::make_raw_type;
using recording::recorder_profile;
using recording::RecorderSchema;
using recording::recorder_schema;
using recording::to_ns;
using recording::Fed;
using recording::feed;
using recording::LoopOutputOptions;
using recording::LoopOutputResult;
using recording::write_loop_outputs;
using recording::LogLevel;
using recording::decode;

namespace dds = eprosima::fastdds::dds;
using runtime::ClockMode;

LoggerConfig LoggerConfig::load(const std::string& path) {
  LoggerConfig c;
  config::YamlReader r(path);
  auto s = r.section("logger");
  s.string("out", &c.out_dir);
  s.boolean("plots", &c.plots);
  s.integer("csv_stride", &c.csv_stride, 1, 1000000);
  s.number("drain_quiet", &c.drain_quiet, config::YamlReader::positive());
  s.string("source_id", &c.source_id);
  s.string("mcap", &c.mcap);
  s.string("mcap_compression", &c.mcap_compression, {"none", "zstd"});
  s.number("flush_period", &c.flush_period, config::YamlReader::in_range(0.001, 1.0));
  s.number("poll_period", &c.poll_period, config::YamlReader::positive());
  s.finish();
  r.finish();
  return c;
}

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// One topic's raw DataReader: the samples' bytes as received, per-writer sequence accounting.
class RawChannel : public dds::DataReaderListener {
 public:
  struct WriterSeq {
    std::uint64_t first = 0, last = 0, received = 0;
    std::uint64_t out_of_order = 0;
  };

  RawChannel(runtime::Participant& participant, const runtime::TopicDescription& topic, std::string profile,
             std::uint16_t channel_id)
      : participant_(participant), topic_(topic), profile_(std::move(profile)), channel_id_(channel_id) {
    reader_ = runtime::detail::create_reader(participant_, topic_.name, make_raw_type(topic_), profile_, this);
  }
  ~RawChannel() override {
    runtime::detail::delete_reader(participant_, retired_);
    runtime::detail::delete_reader(participant_, reader_);
  }

  /// Creates a new DDS reader (same topic and profile; the accounting continues) and retires the
  /// current one, which the next take() empties and deletes: an EXCLUSIVE reader without a
  /// DEADLINE that follows the plant's owner. Throws DdsError (the current reader stays).
  void reopen() {
    dds::DataReader* fresh =
        runtime::detail::create_reader(participant_, topic_.name, make_raw_type(topic_), profile_, this);
    runtime::detail::delete_reader(participant_, retired_);  // emptied by the take() before
    retired_ = reader_;
    reader_ = fresh;
    ++reopens_;
  }
  std::uint64_t reopens() const { return reopens_; }

  /// Takes every queued valid sample (a retired reader's first), calling f(sample, info) for
  /// each. Returns how many.
  template <class F>
  std::size_t take(F&& f) {
    std::size_t n = 0;
    if (retired_) {
      n += take_from(retired_, f);
      runtime::detail::delete_reader(participant_, retired_);
      retired_ = nullptr;
    }
    n += take_from(reader_, f);
    received_ += n;
    return n;
  }

  const runtime::TopicDescription& topic() const { return topic_; }
  const std::string& profile() const { return profile_; }
  std::uint16_t channel_id() const { return channel_id_; }
  int matched() const { return counters_.matched.load(); }
  std::uint64_t received() const { return received_; }
  std::uint64_t dds_lost() const { return counters_.samples_lost.load(); }
  std::uint64_t dds_rejected() const { return counters_.samples_rejected.load(); }
  const std::map<eprosima::fastrtps::rtps::GUID_t, WriterSeq>& writers() const { return writers_; }
  /// Samples the writers published between the first and the last one received that never
  /// arrived (RTPS sequence numbers are consecutive per writer).
  std::uint64_t lost() const {
    std::uint64_t n = 0;
    for (const auto& [guid, w] : writers_) {
      const std::uint64_t span = w.last - w.first + 1;
      if (span > w.received) n += span - w.received;
    }
    return n;
  }
  /// Samples each writer published before the first one received (joined late, or a
  /// transient-local history shorter than what was written before the match).
  std::uint64_t before_first() const {
    std::uint64_t n = 0;
    for (const auto& [guid, w] : writers_) n += w.first > 0 ? w.first - 1 : 0;
    return n;
  }

  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
    runtime::detail::on_reader_matched(&counters_, s);
  }
  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& s) override {
    counters_.samples_lost += static_cast<std::uint64_t>(s.total_count_change);
  }
  void on_sample_rejected(dds::DataReader*, const dds::SampleRejectedStatus& s) override {
    counters_.samples_rejected += static_cast<std::uint64_t>(s.total_count_change);
  }

 private:
  void account(const dds::SampleInfo& info) {
    const std::uint64_t seq = info.sample_identity.sequence_number().to64long();
    WriterSeq& w = writers_[info.sample_identity.writer_guid()];
    if (w.received == 0) {
      w.first = w.last = seq;
    } else if (seq > w.last) {
      w.last = seq;
    } else {
      ++w.out_of_order;
      if (seq < w.first) w.first = seq;
    }
    ++w.received;
  }

  template <class F>
  std::size_t take_from(dds::DataReader* reader, F& f) {
    std::size_t n = 0;
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      account(info);
      f(sample_, info);
      ++n;
    }
    return n;
  }

  runtime::Participant& participant_;
  const runtime::TopicDescription& topic_;
  std::string profile_;
  std::uint16_t channel_id_;
  runtime::ReaderCounters counters_;
  dds::DataReader* reader_ = nullptr;
  dds::DataReader* retired_ = nullptr;  // replaced by reopen(), emptied and deleted by take()
  RawSample sample_;
  std::uint64_t received_ = 0;
  std::uint64_t reopens_ = 0;
  std::map<eprosima::fastrtps::rtps::GUID_t, WriterSeq> writers_;
};

}  // namespace

struct LoggerNode::Impl {
  LoggerConfig cfg;
  sim::Scenario scenario;
  runtime::CommonOptions common;
  ClockMode mode;

  // Opened before any DDS entity: an unwritable path fails before the run starts.
  std::unique_ptr<mcap::Writer> mcap;
  bool mcap_failed = false;
  std::string mcap_error;

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  runtime::Participant participant;
  std::vector<std::unique_ptr<RawChannel>> channels;  // kAllTopics order (plant/status last)
  /// The plant's status reader, created only once the startup wait holds (run()): the plant
  /// waits for its recorders' status readers (plant.min_truth_readers) and for them to
  /// acknowledge a status sample, so it cannot close the loop before this recorder has matched
  /// every writer of the loop (docs/monitor.md, "A recording from step 0").
  struct Deferred {
    const runtime::TopicDescription* topic;
    std::string profile;
    std::uint16_t channel_id;
  };
  std::optional<Deferred> status_channel;
  /// Realtime: the command reader (EXCLUSIVE, no DEADLINE) follows the plant's owner
  /// (supervision::OwnerFollow, docs/monitor.md "The command reader"); the receive time of the
  /// sample being used feeds it.
  RawChannel* command_channel = nullptr;
  std::optional<supervision::OwnerFollow> owner_follow;
  std::int64_t sample_rx_ns = 0;
  mcap::Message message;  // reused: its data keeps its capacity

  /// The records' slots, epoch rule and build(): shared with `skyarm export` (loop_records.h).
  sim::RecordAssembler assembler;
  std::uint64_t undecodable = 0;
  std::int64_t first_ns = 0, last_ns = 0;
  bool shutdown = false;
  std::map<std::string, std::map<std::string, std::string>> controllers;  // id -> law, strength
  config::EffectiveConfig own_config;
  std::string plant_source = "plant";  ///< the source_id whose configuration the logger compares with its own
  bool config_checked = false;

  static std::unique_ptr<mcap::Writer> open_mcap(const LoggerConfig& c) {
    if (c.mcap.empty()) return nullptr;
    mcap::WriterOptions o;
    o.library = "skyarm logger";
    o.compression = c.mcap_compression == "zstd" ? mcap::Compression::kZstd : mcap::Compression::kNone;
    o.flush_period = c.flush_period;
    std::error_code ec;
    const std::filesystem::path parent = std::filesystem::path(c.mcap).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    try {
      return std::make_unique<mcap::Writer>(c.mcap, o);
    } catch (const mcap::McapError& e) {
      throw config::ConfigError(c.mcap, "--mcap (logger.mcap)", std::string("cannot record here: ") + e.what());
    }
  }

  Impl(const LoggerConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c), scenario(s), common(o), mode(o.clock_mode()), mcap(open_mcap(c)),
        participant(o.participant(cfg.source_id)), assembler(scenario, mode == ClockMode::kLockstep),
        own_config(config::EffectiveConfig::of(s, runtime::to_string(mode))) {
    for (const auto& t : runtime::kAllTopics) {
      const std::string profile = recorder_profile(t, mode);
      std::uint16_t channel_id = 0;
      if (mcap) {
        const RecorderSchema schema = recorder_schema(t);
        const std::uint16_t schema_id = mcap->add_schema(schema.name, schema.encoding, schema.data);
        channel_id = mcap->add_channel(schema_id, t.name, "cdr",
                                       {{"dds_type", t.type_name}, {"qos_profile", profile}, {"mode", runtime::to_string(mode)}});
      }
      if (std::string(t.name) == runtime::topic::kPlantStatus) {
        status_channel = Deferred{&t, profile, channel_id};
      } else {
        channels.push_back(std::make_unique<RawChannel>(participant, t, profile, channel_id));
      }
    }
    if (mcap) write_run_configuration();
    for (const auto& ch : channels) {
      if (std::string(ch->topic().name) == runtime::topic::kCommand) command_channel = ch.get();
    }
    // 0 when the reader requests the DEADLINE itself (DDS hands its ownership over) or no
    // writer offers one (lockstep).
    const std::int64_t period = command_channel ? runtime::detail::arrival_deadline_ns(
        participant, participant.reader_qos(command_channel->profile()),
        runtime::Topic<msg::ControlCommand>::writer_profile(mode)) : 0;
    if (period > 0) owner_follow.emplace(period);
  }

  /// The plant applies another controller's commands while the command reader's owner is
  /// silent (a killed owner keeps a reader without a DEADLINE until its lease ends).
  void follow_the_plants_owner() {
    const std::int64_t now = runtime::wall_ns();
    if (!owner_follow || !owner_follow->reopen_due(now)) return;
    owner_follow->reopened(now);
    try {
      command_channel->reopen();
    } catch (const std::exception& e) {
      spdlog::error("cannot re-create the command reader (the old one stays, retried later): {}", e.what());
      return;
    }
    spdlog::info("command reader re-created to follow the plant's owner '{}' (its owner '{}' silent)",
                 owner_follow->plant_owner(), owner_follow->owner());
  }

  const RawChannel* channel(const char* topic) const {
    for (const auto& ch : channels) {
      if (std::string(ch->topic().name) == topic) return ch.get();
    }
    throw std::logic_error(std::string("the logger has no channel for ") + topic);
  }

  /// The run's configuration, so a recording can be re-run or re-checked alone: metadata "skyarm.run" and "skyarm.controller", and
  /// the scenario, QoS profiles and logger configuration files as attachments.
  void write_run_configuration() {
    const std::uint64_t now = static_cast<std::uint64_t>(runtime::wall_ns());
    const char* env_netem = std::getenv("SKYARM_NETEM");
    std::string netem = "none";
    if (!common.netem_spec.empty()) {
      netem = common.netem_spec + " (--netem)";
    } else if (env_netem && *env_netem) {
      netem = std::string(env_netem) + " (SKYARM_NETEM)";
    }
    utsname u{};
    const std::string host = uname(&u) == 0 ? u.nodename : "";
    mcap->add_metadata("skyarm.run", {{"mode", runtime::to_string(mode)},
                                      {"domain", std::to_string(common.domain)},
                                      {"participant_profile", common.participant_profile},
                                      {"profiles_file", common.profiles},
                                      {"scenario_file", common.scenario},
                                      {"scenario_name", scenario.name},
                                      {"logger_config", common.config},
                                      {"netem", netem},
                                      {"command_line", cfg.command_line},
                                      {"host", host},
                                      {"start_time_ns", std::to_string(now)},
                                      {"control_period", std::to_string(scenario.control_period)}});
    // The controller section as the scenario emitter writes it (its Serialize, control/params.h).
    std::map<std::string, std::string> controller;
    const std::string prefix = "controller.";
    for (const auto& [key, value] : own_config.entries()) {
      if (key.compare(0, prefix.size(), prefix) == 0) controller.emplace(key.substr(prefix.size()), value);
    }
    controller.emplace("source", "scenario controller section (scenario.yaml attachment)");
    mcap->add_metadata("skyarm.controller", controller);
    // The resolved scenario (what `skyarm replay` loads) and the files as given.
    mcap->add_attachment("scenario.yaml", "application/yaml", config::emit_scenario_yaml(scenario), now, now);
    const std::string scenario_src = read_file(common.scenario);
    if (!scenario_src.empty()) mcap->add_attachment("scenario.source.yaml", "application/yaml", scenario_src, now, now);
    const std::string profiles = read_file(common.profiles);
    if (!profiles.empty()) mcap->add_attachment("qos_profiles.xml", "application/xml", profiles, now, now);
    const std::string logger_cfg = read_file(common.config);
    if (!logger_cfg.empty()) mcap->add_attachment("logger.yaml", "application/yaml", logger_cfg, now, now);
  }

  /// Realtime: the recorder profile; lockstep: the topic's own (lossless) lockstep profile.
  std::string profile(const char* recorder) const { return mode == ClockMode::kLockstep ? std::string() : recorder; }

  void record(const RawChannel& ch, const RawSample& s, const dds::SampleInfo& info) {
    if (!mcap || mcap_failed) return;
    message.channel_id = ch.channel_id();
    message.sequence = static_cast<std::uint32_t>(info.sample_identity.sequence_number().to64long());
    std::uint64_t log_time = to_ns(info.reception_timestamp);
    if (log_time == 0) log_time = static_cast<std::uint64_t>(runtime::wall_ns());
    message.log_time = log_time;
    message.publish_time = to_ns(info.source_timestamp);
    message.data.assign(s.bytes);
    try {
      mcap->write(message);
    } catch (const mcap::McapError& e) {
      fail_mcap(e.what());
    }
  }

  void fail_mcap(const std::string& what) {
    mcap_failed = true;
    mcap_error = what;
    const std::uint64_t in_file = mcap_in_file();
    const std::uint64_t accepted = mcap->statistics().message_count;
    spdlog::error("recording to {} failed: {} ({} messages in the file stay readable; {} of the chunk that was "
                  "open are lost); stopping",
                  cfg.mcap, what, in_file, accepted - in_file);
  }

  /// Messages in complete chunks of the file: all written ones once it is closed.
  std::uint64_t mcap_in_file() const { return mcap ? mcap->messages_in_file() : 0; }

  template <class T>
  bool decode_or_count(const RawSample& s, T* out, const char* topic) {
    if (decode(s.bytes, out)) return true;
    ++undecodable;
    spdlog::warn("{}: a sample of {} bytes does not decode as {}; recorded, not used", topic, s.bytes.size(),
                 runtime::Topic<T>::kTypeName);
    return false;
  }

  /// Files a loop sample into the assembler (loop_records.h), logging what it did not use.
  template <class T>
  void file(const T& s) {
    std::string error;
    const std::uint32_t before = assembler.epoch();
    const Fed f = feed(assembler, s, &error);
    if (f == Fed::kRestarted) {
      spdlog::info("epoch {} -> {}: the plant was reset, recording restarts", before, assembler.epoch());
    } else if (f == Fed::kRejected) {
      spdlog::warn("{} {}: {}", runtime::Topic<T>::kName, s.header().seq(), error);
    }
  }
  void on_sample(const msg::PlantState& s) {
    if (owner_follow) owner_follow->on_state(s.applied_controller().c_str(), s.applied_command_seq(), sample_rx_ns);
    file(s);
  }
  void on_sample(const msg::PlantTruth& s) { file(s); }
  void on_sample(const msg::DisturbanceEstimate& s) { file(s); }
  void on_sample(const msg::ReferenceSegment& s) { file(s); }
  void on_sample(const msg::ControlCommand& s) {
    if (owner_follow) owner_follow->on_command(s.controller_id().c_str(), sample_rx_ns);
    file(s);
  }
  void on_sample(const msg::ControllerStatus& s) {
    auto& c = controllers[s.controller_id().to_string()];
    if (c.empty()) {
      c["law"] = s.law().to_string();
      c["strength"] = std::to_string(s.strength());
    }
    file(s);
  }
  /// The recorder reads only (it publishes nothing, not even its configuration: a typed writer
  /// would register the topic's type over the raw one it records with). It compares its own
  /// configuration with the plant's: its outputs (CSV, verdicts) are computed with its scenario.
  void on_sample(const msg::EffectiveConfig& s) {
    if (s.header().source_id() != plant_source || config_checked) return;
    config_checked = true;
    if (s.fingerprint() == own_config.fingerprint()) return;
    std::string keys = "its keys were not sent";
    try {
      if (s.entries().size() != 0) keys = config::describe(config::differences(own_config, runtime::from_msg(s)));
    } catch (const std::invalid_argument& e) {
      keys = e.what();
    }
    spdlog::error("configuration mismatch: the plant '{}' runs with another configuration than the logger's "
                  "(its outputs use the logger's scenario): {}", plant_source, keys);
  }
  void on_sample(const msg::SimControl& s) {
    if (s.command() == msg::SIM_SHUTDOWN && !shutdown) {
      spdlog::info("shutdown requested by '{}'", s.header().source_id().to_string());
      shutdown = true;
    }
  }

  template <class T>
  void use(const RawSample& s) {
    T m;
    if (decode_or_count(s, &m, runtime::Topic<T>::kName)) on_sample(m);
  }

  /// Takes every queued sample of every topic: records its bytes, then feeds the CSV rebuild.
  std::size_t drain() {
    std::size_t n = 0;
    for (auto& ch : channels) {
      const std::string name = ch->topic().name;
      n += ch->take([&](const RawSample& s, const dds::SampleInfo& info) {
        record(*ch, s, info);
        sample_rx_ns = static_cast<std::int64_t>(to_ns(info.reception_timestamp));
        if (sample_rx_ns == 0) sample_rx_ns = runtime::wall_ns();
        using namespace runtime;
        if (name == Topic<msg::PlantState>::kName) use<msg::PlantState>(s);
        else if (name == Topic<msg::PlantTruth>::kName) use<msg::PlantTruth>(s);
        else if (name == Topic<msg::DisturbanceEstimate>::kName) use<msg::DisturbanceEstimate>(s);
        else if (name == Topic<msg::ReferenceSegment>::kName) use<msg::ReferenceSegment>(s);
        else if (name == Topic<msg::ControllerStatus>::kName) use<msg::ControllerStatus>(s);
        else if (name == Topic<msg::ControlCommand>::kName) use<msg::ControlCommand>(s);
        else if (name == Topic<msg::SimControl>::kName) use<msg::SimControl>(s);
        else if (name == Topic<msg::EffectiveConfig>::kName) use<msg::EffectiveConfig>(s);
      });
    }
    follow_the_plants_owner();
    if (mcap && !mcap_failed) {
      try {
        mcap->flush_if_due();
      } catch (const mcap::McapError& e) {
        fail_mcap(e.what());
      }
    }
    if (n > 0) {
      last_ns = runtime::monotonic_ns();
      if (first_ns == 0) first_ns = last_ns;
    }
    return n;
  }

  /// Per-topic accounting for summary.json and the summary line.
  nlohmann::json recording_json() const {
    nlohmann::json topics = nlohmann::json::object();
    std::uint64_t lost = 0, received = 0;
    for (const auto& ch : channels) {
      nlohmann::json t;
      t["type"] = ch->topic().type_name;
      t["profile"] = ch->profile();
      t["received"] = ch->received();
      t["writers"] = ch->writers().size();
      t["lost"] = ch->lost();
      t["dds_lost"] = ch->dds_lost();
      t["dds_rejected"] = ch->dds_rejected();
      t["before_first"] = ch->before_first();
      topics[ch->topic().name] = t;
      lost += ch->lost();
      received += ch->received();
    }
    nlohmann::json j;
    j["mcap"] = cfg.mcap;
    j["messages_written"] = mcap_in_file();  // readable in the file (a failed recorder's open chunk is not)
    j["received"] = received;
    j["lost"] = lost;
    j["undecodable"] = undecodable;
    if (mcap_failed) j["error"] = mcap_error;
    j["topics"] = topics;
    return j;
  }

  int write_outputs() {
    LoopOutputOptions o;
    o.out_dir = cfg.out_dir;
    o.csv_stride = cfg.csv_stride;
    o.exact_csv = cfg.exact_csv;
    o.plots = cfg.plots;
    o.title = scenario.name + " (distributed, " + runtime::to_string(mode) + ")";
    o.wall_seconds = last_ns > first_ns ? runtime::to_seconds(last_ns - first_ns) : 0.0;
    o.no_state_hint = " (domain " + std::to_string(common.domain) + ")";
    o.distributed_extra["recording"] = recording_json();
    const LoopOutputResult r = write_loop_outputs(assembler, scenario, o, [](LogLevel level, const std::string& m) {
      if (level == LogLevel::kInfo) spdlog::info("{}", m);
      else if (level == LogLevel::kWarn) spdlog::warn("{}", m);
      else spdlog::error("{}", m);
    });
    if (!r.ok()) return 1;
    if (mode == ClockMode::kLockstep && r.gaps > 0) {
      spdlog::error("lockstep recording has {} gap(s): the run is not complete", r.gaps);
      return 1;
    }
    return 0;
  }

  /// Closes the MCAP file (summary, footer). False if that failed.
  bool close_mcap() {
    if (!mcap) return true;
    if (!mcap_failed) {
      try {
        if (!controllers.empty()) {
          std::map<std::string, std::string> m;
          for (const auto& [id, c] : controllers) m[id] = c.at("law") + ", strength " + c.at("strength");
          mcap->add_metadata("skyarm.controllers", m);
        }
        mcap->close();
        spdlog::info("recorded {} messages on {} topics to {}", mcap_in_file(), channels.size(), cfg.mcap);
        return true;
      } catch (const mcap::McapError& e) {
        fail_mcap(e.what());
      }
    }
    return false;
  }

  int run() {
    // Every writer of the loop, so that a recorder that never matched one of them (a secured
    // pair whose handshake stalled, docs/security.md) is caught at start, not at the end
    // as "no controller status recorded".
    runtime::StartupWait wait(participant);
    namespace tn = runtime::topic;
    for (const auto& [topic, who] : {std::pair{tn::kPlantState, "the plant"}, {tn::kEstimate, "the observer"},
                                     {tn::kReference, "the reference"}, {tn::kCommand, "a controller"},
                                     {tn::kControllerStatus, "a controller"}}) {
      const RawChannel* ch = channel(topic);
      wait.require(std::string("a writer of ") + topic + " (" + who + ")", [ch] { return ch->matched(); });
    }
    if (!wait.wait(common.startup_timeout, waker)) return finish();
    channels.push_back(std::make_unique<RawChannel>(participant, *status_channel->topic, status_channel->profile,
                                                    status_channel->channel_id));
    const auto poll = runtime::from_seconds(cfg.poll_period);
    // Polled, not woken per sample: a 1 kHz loop publishes ~6 samples per ms, and one wake-up
    // per poll period takes them all (the readers' histories are deep enough for many periods).
    while (!runtime::stop_requested() && !shutdown && !mcap_failed) {
      const auto g = waker.generation();
      if (drain() == 0 && !shutdown) waker.wait_for_change(g, poll);
    }
    // Samples in flight on other topics: take until quiet.
    std::int64_t quiet_since = runtime::monotonic_ns();
    while (!mcap_failed &&
           runtime::monotonic_ns() - quiet_since < runtime::from_seconds(cfg.drain_quiet).count()) {
      const auto g = waker.generation();
      if (drain() > 0) quiet_since = runtime::monotonic_ns();
      waker.wait_for_change(g, std::chrono::milliseconds(5));
    }
    return finish();
  }

  int finish() {
    const bool closed = close_mcap();
    int rc = 1;
    try {
      rc = write_outputs();
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      rc = 1;
    }
    if (!closed) {
      spdlog::error("the recording {} is incomplete: {}", cfg.mcap, mcap_error);
      return 1;
    }
    return rc;
  }
};

LoggerNode::LoggerNode(const LoggerConfig& config, const sim::Scenario& scenario, const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}
LoggerNode::~LoggerNode() = default;
int LoggerNode::run() { return impl_->run(); }

std::string LoggerNode::summary() const {
  const Impl& m = *impl_;
  const sim::SampleCounts& n = m.assembler.counts();
  std::string s = "samples: state " + std::to_string(n.state) + ", truth " + std::to_string(n.truth) +
                  ", estimate " + std::to_string(n.estimate) + ", reference " + std::to_string(n.reference) +
                  ", command " + std::to_string(n.command) + ", controller status " + std::to_string(n.controller_status) +
                  "; rejected " + std::to_string(m.assembler.rejected());
  std::uint64_t lost = 0, received = 0;
  std::string per_topic;
  for (const auto& ch : m.channels) {
    lost += ch->lost();
    received += ch->received();
    if (ch->lost() > 0 || ch->dds_lost() > 0) {
      per_topic += std::string(" ") + ch->topic().name + " lost " + std::to_string(ch->lost()) + " (dds " +
                   std::to_string(ch->dds_lost()) + ")";
    }
  }
  s += "; recorded " + std::to_string(received) + " samples on " + std::to_string(m.channels.size()) +
       " topics, lost " + std::to_string(lost) + (per_topic.empty() ? "" : ":" + per_topic);
  if (m.mcap) s += "; mcap " + m.cfg.mcap + " (" + std::to_string(m.mcap_in_file()) + " messages)";
  if (m.command_channel && m.command_channel->reopens()) {
    s += "; command reader re-created " + std::to_string(m.command_channel->reopens());
  }
  return s;
}

}  // namespace skyarm::components
