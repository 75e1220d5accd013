#include "components/bridge/node.h"

#include <arpa/inet.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <spdlog/spdlog.h>

#include "common/config/config_error.h"
#include "common/config/yaml_reader.h"
#include "common/runtime/clock.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/waker.h"
#include "components/bridge/foxglove_server.h"
#include "components/bridge/views.h"
#include "components/common/node_util.h"
#include "common/recording/raw_topic.h"
#include "common/recording/recorder_schemas.h"

namespace skyarm::components {

namespace dds = eprosima::fastdds::dds;
using bridge::ChannelSpec;
using bridge::FoxgloveServer;

namespace {

/// One DDS reader of a relayed topic, alive while some client needs the topic.
class RelayReader : public dds::DataReaderListener {
 public:
  /// `every` > 1: every `every`-th sample of each writer (runtime::kDecimateFilter).
  RelayReader(runtime::Participant& participant, const runtime::TopicDescription& topic, std::uint32_t every)
      : participant_(participant), profile_(recording::recorder_profile(topic, runtime::ClockMode::kRealtime)),
        decimated_(every > 1) {
    reader_ = runtime::detail::create_reader(participant_, topic.name, recording::make_raw_type(topic), profile_, this,
                                             runtime::ReaderFilter::every(every));
  }
  ~RelayReader() override { runtime::detail::delete_reader(participant_, reader_); }
  RelayReader(const RelayReader&) = delete;
  RelayReader& operator=(const RelayReader&) = delete;

  template <class F>
  std::size_t take(F&& f) {
    std::size_t n = 0;
    dds::SampleInfo info;
    while (reader_->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::uint64_t t = recording::to_ns(info.reception_timestamp);
      if (t == 0) t = static_cast<std::uint64_t>(runtime::wall_ns());
      f(sample_, t);
      ++n;
    }
    return n;
  }

  /// Samples DDS reports lost; a decimated reader's are the samples filtered out, not losses.
  std::uint64_t dds_lost() const { return decimated_ ? 0 : counters_.samples_lost.load(); }

  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
    runtime::detail::on_reader_matched(&counters_, s);
  }
  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& s) override {
    counters_.samples_lost += static_cast<std::uint64_t>(s.total_count_change);
  }

 private:
  runtime::Participant& participant_;
  std::string profile_;
  bool decimated_;
  runtime::ReaderCounters counters_;
  dds::DataReader* reader_ = nullptr;
  recording::RawSample sample_;
};

/// A SkyArm topic as the bridge sees it: its channel (advertised while the topic has a
/// writer, known from discovery) and its reader (only while a client needs the topic).
struct Relay {
  Relay(const runtime::TopicDescription& t, std::uint32_t e) : topic(t), every(e) {}
  const runtime::TopicDescription& topic;
  std::uint32_t every;        ///< read every n-th sample of each writer (1: all)
  std::uint32_t channel = 0;  ///< 0: not advertised
  std::unique_ptr<RelayReader> reader;
  std::uint64_t taken = 0;          ///< over every reader this topic had
  std::uint64_t lost = 0;           ///< DDS-reported losses of the readers deleted so far
  std::uint64_t readers_created = 0;
};

bridge::ServerOptions server_options(const BridgeConfig& c) {
  bridge::ServerOptions o;
  o.address = c.address;
  o.port = c.port;
  o.max_client_buffer = static_cast<std::size_t>(c.max_client_buffer);
  o.name = "SkyArm bridge (" + c.source_id + ")";
  return o;
}

std::unique_ptr<FoxgloveServer> open_server(const BridgeConfig& c) {
  try {
    return std::make_unique<FoxgloveServer>(server_options(c));
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError("(command line)", "--address", e.what());
  }
}

}  // namespace

BridgeConfig BridgeConfig::load(const std::string& path) {
  BridgeConfig c;
  config::YamlReader r(path);
  auto s = r.section("bridge");
  s.string("address", &c.address);
  s.integer("port", &c.port, 0, 65535);
  s.number("scene_rate", &c.scene_rate, config::YamlReader::in_range(0.1, 1000.0));
  s.number("series_rate", &c.series_rate, config::YamlReader::in_range(0.1, 1000.0));
  s.number("relay_rate", &c.relay_rate, config::YamlReader::in_range(0.0, 100000.0));
  s.integer("max_client_buffer", &c.max_client_buffer, 4096, 1ll << 32);
  s.number("poll_period", &c.poll_period, config::YamlReader::in_range(0.0001, 0.1));
  s.string("source_id", &c.source_id);
  s.finish();
  r.finish();
  return c;
}

void BridgeConfig::validate(const std::string& source) const {
  auto bad = [&](const char* key, const std::string& problem) { throw config::ConfigError(source, key, problem); };
  if (port < 0 || port > 65535) bad("--port", std::to_string(port) + ": must be in [0, 65535]");
  in6_addr a6{};
  in_addr a4{};
  if (::inet_pton(AF_INET, address.c_str(), &a4) != 1 && ::inet_pton(AF_INET6, address.c_str(), &a6) != 1) {
    bad("--address", "'" + address + "' is not an IPv4 or IPv6 address");
  }
  if (!(scene_rate >= 0.1 && scene_rate <= 1000.0)) bad("--scene-rate", "must be in [0.1, 1000] Hz");
  if (!(series_rate >= 0.1 && series_rate <= 1000.0)) bad("--series-rate", "must be in [0.1, 1000] Hz");
  if (!(relay_rate >= 0.0 && relay_rate <= 100000.0)) bad("--relay-rate", "must be in [0, 100000] Hz (0: every sample)");
  if (max_client_buffer < 4096) bad("--max-client-buffer", "must be >= 4096 bytes");
}

struct BridgeNode::Impl {
  BridgeConfig cfg;
  std::unique_ptr<FoxgloveServer> server;  // first: a port in use fails before DDS starts
  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  runtime::Participant participant;
  std::vector<std::unique_ptr<Relay>> relays;
  bridge::Views views;
  std::uint32_t tf_channel = 0, scene_channel = 0, tracking_channel = 0, alarm_channel = 0;
  std::int64_t last_scene_ns = 0, last_series_ns = 0;
  std::uint64_t undecodable = 0;
  std::uint64_t states_drawn = 0;
  RateLimitedLog bad_sample_log{std::chrono::seconds(2)};

  Impl(const BridgeConfig& c, const sim::Scenario& scenario, const runtime::CommonOptions& common)
      : cfg(c), server(open_server(c)), participant(common.participant(c.source_id)),
        views(scenario.true_model_params(), scenario.metrics) {
    const std::uint32_t every = relay_every(cfg.relay_rate, scenario.control_period);
    for (const auto& t : runtime::kAllTopics) relays.push_back(std::make_unique<Relay>(t, per_step(t) ? every : 1));
    tf_channel = server->add_channel({"skyarm/bridge/tf", "json", "foxglove.FrameTransforms",
                                      bridge::frame_transforms_schema(), "jsonschema"});
    scene_channel = server->add_channel({"skyarm/bridge/scene", "json", "foxglove.SceneUpdate",
                                         bridge::scene_update_schema(), "jsonschema"});
    tracking_channel = server->add_channel({"skyarm/bridge/tracking", "json", "skyarm.bridge.Tracking",
                                            bridge::tracking_schema(), "jsonschema"});
    alarm_channel = server->add_channel({"skyarm/bridge/alarms", "json", "foxglove.Log", bridge::log_schema(),
                                         "jsonschema"});
    spdlog::info("bridge: serving foxglove.websocket.v1 on ws://{}:{} (3D at most {} Hz, tracking at most {} Hz, "
                 "per-step topics {})",
                 cfg.address, server->port(), cfg.scene_rate, cfg.series_rate,
                 every > 1 ? fmt::format("every {}th sample ({:.4g} Hz at h = {} s)", every,
                                         1.0 / (every * scenario.control_period), scenario.control_period)
                           : std::string("every sample"));
  }

  /// A topic written once per control step (the loop's own rate).
  static bool per_step(const runtime::TopicDescription& t) {
    namespace p = runtime::profile;
    const std::string w = t.realtime_writer;
    return w == p::kPeriodicWriter || w == p::kCommandWriter || w == p::kTelemetryWriter;
  }
  /// Every how many steps a per-step topic is relayed for `rate` Hz (0: every step).
  static std::uint32_t relay_every(double rate, double h) {
    if (rate <= 0.0) return 1;
    return static_cast<std::uint32_t>(std::clamp<long long>(std::llround(1.0 / (h * rate)), 1, 1'000'000));
  }

  /// The DDS topics the computed channels are made from.
  static bool feeds_3d(const std::string& name) {
    return name == runtime::topic::kPlantState || name == runtime::topic::kReference;
  }
  static bool feeds_tracking(const std::string& name) {
    namespace tn = runtime::topic;
    return name == tn::kPlantState || name == tn::kReference || name == tn::kPlantTruth || name == tn::kEstimate ||
           name == tn::kControllerStatus;
  }

  /// Readers on demand: a topic is read while a client subscribes to its channel or to a
  /// computed channel made from it, and its reader is deleted when the last such client
  /// leaves, so that a bridge nobody watches adds no reader to any writer of the loop.
  void update_readers() {
    const bool want_3d = server->has_subscribers(tf_channel) || server->has_subscribers(scene_channel);
    const bool want_series = server->has_subscribers(tracking_channel);
    const bool want_alarms = server->has_subscribers(alarm_channel);
    for (auto& r : relays) {
      const std::string name = r->topic.name;
      const bool relayed = r->channel != 0 && server->has_subscribers(r->channel);
      const bool needed = relayed || (want_3d && feeds_3d(name)) || (want_series && feeds_tracking(name)) ||
                          (want_alarms && name == runtime::topic::kMonitorAlarm);
      if (needed && !r->reader) {
        r->reader = std::make_unique<RelayReader>(participant, r->topic, r->every);
        ++r->readers_created;
        spdlog::info("bridge: reading {} on DDS (a client wants it{})", name,
                     relayed ? "" : ": a computed channel is made from it");
      } else if (!needed && r->reader) {
        r->lost += r->reader->dds_lost();
        r->reader.reset();
        spdlog::info("bridge: no client wants {}: its DDS reader is deleted", name);
      }
    }
  }

  /// Relayed channels follow their topic's writers, as discovery reports them (no reader is
  /// needed to know a topic is live).
  void update_advertisements() {
    for (auto& r : relays) {
      const bool live = participant.remote_writers(r->topic.name) > 0;
      if (live && r->channel == 0) {
        const recording::RecorderSchema s = recording::recorder_schema(r->topic);
        r->channel = server->add_channel({r->topic.name, "cdr", s.name, s.data, s.encoding});
        spdlog::info("bridge: advertising {} (channel {})", r->topic.name, r->channel);
      } else if (!live && r->channel != 0) {
        spdlog::info("bridge: {} has no writer any more: unadvertised (channel {})", r->topic.name, r->channel);
        server->remove_channel(r->channel);
        r->channel = 0;
      }
    }
  }

  template <class T>
  bool decode_or_count(const recording::RawSample& s, T* out, const char* topic) {
    if (recording::decode(s.bytes, out)) return true;
    ++undecodable;
    if (bad_sample_log.allow()) spdlog::warn("bridge: undecodable sample on {} ({} bytes): not drawn", topic, s.bytes.size());
    return false;
  }

  void publish_json(std::uint32_t channel, std::uint64_t t, std::string text) {
    if (text.empty()) return;
    server->publish(channel, t, std::make_shared<const std::string>(std::move(text)));
  }

  /// Takes every queued sample, relays it, feeds the views. Returns how many were taken.
  std::size_t drain() {
    namespace tn = runtime::topic;
    const bool want_3d = server->has_subscribers(tf_channel) || server->has_subscribers(scene_channel);
    const bool want_series = server->has_subscribers(tracking_channel);
    const bool want_alarms = server->has_subscribers(alarm_channel);
    const msg::PlantState* newest_state = nullptr;
    msg::PlantState state;
    std::uint64_t state_time = 0;
    std::size_t n = 0;
    for (auto& r : relays) {
      if (!r->reader) continue;
      const std::string name = r->topic.name;
      const std::uint32_t ch = r->channel;
      const std::size_t taken = r->reader->take([&](const recording::RawSample& s, std::uint64_t t) {
        if (ch != 0 && server->has_subscribers(ch)) server->publish(ch, t, std::make_shared<const std::string>(s.bytes));
        if (want_series) {
          if (name == tn::kReference) {
            msg::ReferenceSegment m;
            if (decode_or_count(s, &m, tn::kReference)) views.on_reference(m);
          } else if (name == tn::kPlantTruth) {
            msg::PlantTruth m;
            if (decode_or_count(s, &m, tn::kPlantTruth)) views.on_truth(m);
          } else if (name == tn::kEstimate) {
            msg::DisturbanceEstimate m;
            if (decode_or_count(s, &m, tn::kEstimate)) views.on_estimate(m);
          } else if (name == tn::kControllerStatus) {
            msg::ControllerStatus m;
            if (decode_or_count(s, &m, tn::kControllerStatus)) views.on_controller_status(m);
          }
        } else if (want_3d && name == tn::kReference) {
          msg::ReferenceSegment m;
          if (decode_or_count(s, &m, tn::kReference)) views.on_reference(m);
        }
        if (want_alarms && name == tn::kMonitorAlarm) {
          msg::MonitorAlarm m;
          if (decode_or_count(s, &m, tn::kMonitorAlarm)) publish_json(alarm_channel, t, bridge::Views::alarm_log(m, t));
        }
        if ((want_3d || want_series) && name == tn::kPlantState) {
          // Only the newest state of a take is drawn (the views are throttled anyway).
          if (decode_or_count(s, &state, tn::kPlantState)) {
            newest_state = &state;
            state_time = t;
          }
        }
      });
      r->taken += taken;
      n += taken;
    }
    // While a reference writer exists and its segment has not arrived yet (start-up, or the
    // bridge joined late and the transient-local segment is on its way), nothing is drawn (a
    // scene or a tracking error without eta_d), and the next state is drawn instead.
    if (newest_state != nullptr && !views.has_reference() &&
        participant.remote_writers(runtime::topic::kReference) > 0) {
      newest_state = nullptr;
    }
    if (newest_state != nullptr) {
      const std::int64_t now = runtime::monotonic_ns();
      const bool scene_due = want_3d && now - last_scene_ns >= runtime::from_seconds(1.0 / cfg.scene_rate).count();
      const bool series_due = want_series && now - last_series_ns >= runtime::from_seconds(1.0 / cfg.series_rate).count();
      if (scene_due || series_due) {
        bridge::Views::StateViews v;
        if (views.on_state(*newest_state, state_time, scene_due, series_due, &v)) {
          if (scene_due) {
            last_scene_ns = now;
            ++states_drawn;
            publish_json(tf_channel, state_time, std::move(v.transforms));
            publish_json(scene_channel, state_time, std::move(v.scene));
          }
          if (series_due) {
            last_series_ns = now;
            publish_json(tracking_channel, state_time, std::move(v.tracking));
          }
        } else if (bad_sample_log.allow()) {
          spdlog::warn("bridge: a state of the wrong size or with non-finite values: not drawn");
        }
      }
    }
    server->flush();
    return n;
  }

  int run() {
    const auto poll = runtime::from_seconds(cfg.poll_period);
    std::int64_t last_adverts = 0;
    while (!runtime::stop_requested()) {
      const std::int64_t now = runtime::monotonic_ns();
      if (now - last_adverts > 50'000'000) {
        update_advertisements();
        last_adverts = now;
      }
      update_readers();
      const auto g = waker.generation();
      if (drain() == 0) waker.wait_for_change(g, poll);
      else std::this_thread::sleep_for(poll);
    }
    server->stop();
    return 0;
  }
};

BridgeNode::BridgeNode(const BridgeConfig& config, const sim::Scenario& scenario, const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}
BridgeNode::~BridgeNode() = default;
int BridgeNode::run() { return impl_->run(); }
int BridgeNode::port() const { return impl_->server->port(); }

std::string BridgeNode::summary() const {
  const Impl& m = *impl_;
  std::string s = "taken:";
  std::uint64_t lost = 0, created = 0;
  for (const auto& r : m.relays) {
    if (r->taken > 0) s += std::string(" ") + r->topic.name + " " + std::to_string(r->taken);
    lost += r->lost + (r->reader ? r->reader->dds_lost() : 0);
    created += r->readers_created;
  }
  s += "; DDS readers created " + std::to_string(created) + "; lost by DDS " + std::to_string(lost) + "; undecodable " + std::to_string(m.undecodable) +
       "; states drawn " + std::to_string(m.states_drawn) + "; " + m.server->summary();
  return s;
}

}  // namespace skyarm::components
