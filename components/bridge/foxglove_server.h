#pragma once
/// @file
/// A server of the Foxglove WebSocket protocol (subprotocol `foxglove.websocket.v1`), on
/// websocketpp (Debian's libwebsocketpp-dev, standalone asio, no TLS). docs/bridge.md
/// describes the protocol subset and the drop rule; this header is the interface the bridge
/// node uses. No DDS here.
///
/// Served: serverInfo (no capabilities), advertise / unadvertise of channels, the client's
/// subscribe / unsubscribe, binary messageData (opcode 0x01: subscription id u32 LE, receive
/// timestamp u64 LE ns, payload), and status messages (level error) answering a bad client
/// message. Anything else a client sends (other ops, binary frames, invalid JSON, oversized
/// messages) gets a status error or a close, a log line naming the client, and changes
/// nothing for the other clients.
///
/// Threads: one asio thread runs every connection. publish() may be called from any thread:
/// it queues into a batch that flush() hands to the asio thread.
///
/// Slow clients: messages for a client whose outgoing buffer (bytes accepted by websocketpp
/// and not yet written to its socket) holds more than max_client_buffer are dropped (the
/// newest ones: what is already queued is delivered in order), counted per client and in
/// total, logged when a client starts and stops dropping, and told to the client once per
/// episode by a status warning. Memory per client is therefore bounded by about
/// max_client_buffer plus one message.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace skyarm::components::bridge {

struct ChannelSpec {
  std::string topic;
  std::string encoding;         ///< "cdr" | "json"
  std::string schema_name;      ///< e.g. "skyarm/msg/PlantState", "foxglove.SceneUpdate"
  std::string schema;           ///< ros2msg text or JSON Schema text
  std::string schema_encoding;  ///< "ros2msg" | "jsonschema"
};

struct ServerOptions {
  std::string address = "127.0.0.1";
  int port = 8765;                                 ///< 0: any free port (port() tells which)
  std::size_t max_client_buffer = 2u << 20;        ///< bytes queued per client before dropping
  std::size_t max_client_message = 64u << 10;      ///< a client message larger than this closes it
  std::string name = "skyarm bridge";
};

/// Totals, readable from any thread.
struct ServerCounters {
  std::atomic<std::uint64_t> clients_connected{0};  ///< connections opened (handshake done)
  std::atomic<std::uint64_t> clients_now{0};
  std::atomic<std::uint64_t> handshake_failures{0};
  std::atomic<std::uint64_t> bad_client_messages{0};  ///< answered with a status error
  std::atomic<std::uint64_t> messages_sent{0};
  std::atomic<std::uint64_t> messages_dropped{0};     ///< slow-client drops
  std::atomic<std::uint64_t> bytes_sent{0};
};

class FoxgloveServer {
 public:
  /// Binds address:port and starts the asio thread. Throws std::invalid_argument for an
  /// address that is not an IP address, std::runtime_error (naming address, port and the OS
  /// error) if it cannot listen.
  explicit FoxgloveServer(const ServerOptions& options);
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  /// The port it listens on.
  int port() const;
  const ServerOptions& options() const;

  /// Adds a channel and advertises it to the connected clients. Returns its id.
  std::uint32_t add_channel(const ChannelSpec& spec);
  /// Unadvertises a channel; the clients' subscriptions to it end.
  void remove_channel(std::uint32_t channel_id);

  /// True if at least one client subscribes to the channel (lock-free; may lag a subscribe by
  /// one batch). Producers use it to skip work nobody sees.
  bool has_subscribers(std::uint32_t channel_id) const;
  /// True if at least one client is connected.
  bool has_clients() const;

  /// Queues one message for every subscriber of the channel; sent at the next flush().
  void publish(std::uint32_t channel_id, std::uint64_t receive_time_ns, std::shared_ptr<const std::string> payload);
  /// Hands the queued messages to the asio thread.
  void flush();

  const ServerCounters& counters() const;
  /// One line: clients, messages sent and dropped, bad client messages.
  std::string summary() const;

  /// Stops listening, closes every connection (going away) and joins the asio thread.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::components::bridge
