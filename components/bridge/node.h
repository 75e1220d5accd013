#pragma once
/// @file
/// The bridge process: a Foxglove WebSocket server (foxglove_server.h) that relays every SkyArm
/// topic live, plus the views it computes (views.h). docs/bridge.md is the user's guide.
///
/// I/O contract
///   reads   on demand: a topic of runtime::kAllTopics is read only while a client subscribes
///           to its channel or to a bridge channel computed from it (tf and scene: state and
///           reference; tracking: state, reference, truth, estimate, controller status;
///           alarms: the monitor's alarms), and its DataReader is deleted when the last such
///           client leaves. A bridge nobody watches has no reader, so it adds nothing to the
///           loop's writers. Pass-through readers (raw_topic.h: the CDR bytes as received,
///           never decoded to relay) with profiles that never slow a writer: periodic,
///           reference, telemetry and every lockstep topic through recorder_reader
///           (best-effort, deep history; a best-effort reader matches a reliable writer and
///           sends no acknowledgements, so a lockstep loop never waits for the bridge), the
///           command topic through recorder_command_reader (EXCLUSIVE: the owner's commands),
///           status, sim control, switch requests and alarms through their own reliable readers.
///   writes  nothing on DDS (its DDS Security role, "bridge", may subscribe to every topic and
///           publish none).
///   serves  ws://ADDRESS:PORT (default 127.0.0.1:8765), subprotocol foxglove.websocket.v1:
///           one channel per SkyArm topic, named as the topic, encoding "cdr", schema the ROS 2
///           msg definition the recorder writes to MCAP (schemaEncoding "ros2msg"), advertised
///           while discovery reports a writer of the topic (Participant::remote_writers: no
///           reader needed) and unadvertised when it reports none; and the bridge channels of
///           views.h (encoding "json", schemaEncoding "jsonschema"), always advertised. Each
///           message carries the bridge's receive time.
///
/// Rates: the per-step topics (one sample per control step: state, truth, estimate, reference,
/// commands, controller status) at about relay_rate (default 100 Hz; every n-th sample of each
/// writer, the writer filtering it out for the bridge, docs/bridge.md "Cost"; 0: every sample);
/// the other topics at their own rate (every sample taken is sent to each subscriber);
/// skyarm/bridge/tf and skyarm/bridge/scene at most scene_rate (default 50 Hz), and
/// skyarm/bridge/tracking at most series_rate (default 100 Hz), from the newest state (a state
/// that is not drawn is skipped, never queued). Nothing is computed for a channel nobody
/// subscribes to.
///
/// Slow clients: foxglove_server.h (bounded per-client buffer, drops counted and logged).
/// Runs until SIGINT/SIGTERM (a SIM_SHUTDOWN is relayed, it does not stop the bridge), then
/// prints a summary: samples taken per topic, DDS readers created, messages sent and dropped,
/// clients.
///
/// Parameters: --address, --port, --scene-rate, --series-rate, --relay-rate, --max-client-buffer;
/// deploy/config/bridge.yaml (address, port, scene_rate, series_rate, relay_rate, max_client_buffer,
/// poll_period, source_id).

#include <cstdint>
#include <memory>
#include <string>

#include "common/runtime/app.h"
#include "common/sim/scenario.h"

namespace skyarm::components {

struct BridgeConfig {
  std::string address = "127.0.0.1";
  int port = 8765;
  double scene_rate = 50.0;            ///< Hz, at most, for skyarm/bridge/tf and scene
  double series_rate = 100.0;          ///< Hz, at most, for skyarm/bridge/tracking
  /// Hz, about, at which the per-step topics (state, truth, estimate, reference, commands,
  /// controller status) are read and relayed: every round(1 / (h relay_rate))-th sample of each
  /// writer, filtered by the writer (runtime::kDecimateFilter). 0: every sample.
  double relay_rate = 100.0;
  long long max_client_buffer = 2 << 20;  ///< bytes waiting per client before dropping
  double poll_period = 0.002;          ///< s between takes from the readers
  std::string source_id = "bridge";    ///< participant name (DDS Security identity)
  static BridgeConfig load(const std::string& path);
  /// Throws config::ConfigError naming the flag or key for an out-of-range value.
  void validate(const std::string& source) const;
};

class BridgeNode {
 public:
  /// Opens the WebSocket server (exit 1 if it cannot listen) and the DDS readers.
  BridgeNode(const BridgeConfig& config, const sim::Scenario& scenario, const runtime::CommonOptions& common);
  ~BridgeNode();
  int run();
  std::string summary() const;
  /// The port the server listens on.
  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::components
