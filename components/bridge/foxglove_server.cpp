#include "components/bridge/foxglove_server.h"

#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace skyarm::components::bridge {

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using json = nlohmann::json;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::uint8_t kOpMessageData = 0x01;
constexpr std::uint32_t kMaxChannels = 1024;  // channel ids 1..kMaxChannels-1

enum StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };

struct Client {
  std::string remote;
  std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
  std::uint64_t sent = 0;
  std::uint64_t dropped = 0;
  std::uint64_t dropped_in_episode = 0;
  bool dropping = false;
  std::uint64_t bad_messages = 0;
};

struct Item {
  std::uint32_t channel;
  std::uint64_t time_ns;
  std::shared_ptr<const std::string> payload;
};

void put_u32(std::string* s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*s)[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}
void put_u64(std::string* s, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) (*s)[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

json channel_json(std::uint32_t id, const ChannelSpec& c) {
  return {{"id", id},
          {"topic", c.topic},
          {"encoding", c.encoding},
          {"schemaName", c.schema_name},
          {"schema", c.schema},
          {"schemaEncoding", c.schema_encoding}};
}

}  // namespace

struct FoxgloveServer::Impl {
  ServerOptions opts;
  WsServer server;
  std::thread thread;
  int bound_port = 0;
  ServerCounters counters;
  std::atomic<bool> stopped{false};

  // asio thread only.
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  // Guarded by channels_mutex (written by add/remove_channel, read on the asio thread).
  std::mutex channels_mutex;
  std::map<std::uint32_t, ChannelSpec> channels;
  std::uint32_t next_channel = 1;
  std::unique_ptr<std::atomic<int>[]> subscribers{new std::atomic<int>[kMaxChannels]};

  std::mutex batch_mutex;
  std::vector<Item> batch;

  explicit Impl(const ServerOptions& o) : opts(o) {
    for (std::uint32_t i = 0; i < kMaxChannels; ++i) subscribers[i] = 0;
  }

  std::string remote_of(Hdl h) {
    std::error_code ec;
    auto con = server.get_con_from_hdl(h, ec);
    if (ec) return "(unknown client)";
    return con->get_remote_endpoint();
  }

  void send_text(Hdl h, const json& j) {
    std::error_code ec;
    server.send(h, j.dump(), websocketpp::frame::opcode::text, ec);
  }

  void send_status(Hdl h, int level, const std::string& message) {
    send_text(h, {{"op", "status"}, {"level", level}, {"message", message}});
  }

  /// A bad client message: status error to the client, a log line, counted.
  void reject(Hdl h, Client& c, const std::string& what) {
    ++c.bad_messages;
    ++counters.bad_client_messages;
    spdlog::warn("bridge: client {}: {} (answered with a status error)", c.remote, what);
    send_status(h, kError, what);
  }

  bool on_validate(Hdl h) {
    auto con = server.get_con_from_hdl(h);
    const auto& offered = con->get_requested_subprotocols();
    if (std::find(offered.begin(), offered.end(), kSubprotocol) == offered.end()) {
      std::string list;
      for (const auto& p : offered) list += (list.empty() ? "" : ", ") + p;
      spdlog::warn("bridge: client {}: refused: it does not offer the {} subprotocol (offered: {})",
                   con->get_remote_endpoint(), kSubprotocol, list.empty() ? "none" : list);
      con->set_body(std::string("SkyArm bridge: a Foxglove WebSocket server; offer the subprotocol ") +
                    kSubprotocol + "\n");
      return false;
    }
    con->select_subprotocol(kSubprotocol);
    return true;
  }

  void on_open(Hdl h) {
    Client c;
    c.remote = remote_of(h);
    clients[h] = c;
    ++counters.clients_connected;
    counters.clients_now = clients.size();
    spdlog::info("bridge: client {} connected ({} connected)", c.remote, clients.size());
    send_text(h, {{"op", "serverInfo"},
                  {"name", opts.name},
                  {"capabilities", json::array()},
                  {"supportedEncodings", json::array()},
                  {"metadata", {{"source", "SkyArm DDS topics and bridge-computed views (docs/bridge.md)"}}},
                  {"sessionId", std::to_string(std::chrono::system_clock::now().time_since_epoch().count())}});
    json list = json::array();
    {
      std::lock_guard<std::mutex> lock(channels_mutex);
      for (const auto& [id, spec] : channels) list.push_back(channel_json(id, spec));
    }
    if (!list.empty()) send_text(h, {{"op", "advertise"}, {"channels", list}});
  }

  void forget(Hdl h) {
    auto it = clients.find(h);
    if (it == clients.end()) return;
    for (const auto& [sub, ch] : it->second.subscriptions) {
      if (ch < kMaxChannels) --subscribers[ch];
    }
    clients.erase(it);
    counters.clients_now = clients.size();
  }

  void on_close(Hdl h) {
    auto con = server.get_con_from_hdl(h);
    auto it = clients.find(h);
    const std::string remote = it != clients.end() ? it->second.remote : con->get_remote_endpoint();
    const std::uint64_t sent = it != clients.end() ? it->second.sent : 0;
    const std::uint64_t dropped = it != clients.end() ? it->second.dropped : 0;
    const auto code = con->get_remote_close_code();
    const std::error_code ec = con->get_ec();
    if (code == websocketpp::close::status::normal || code == websocketpp::close::status::going_away) {
      spdlog::info("bridge: client {} disconnected (close code {}); sent {}, dropped {}", remote, code, sent,
                   dropped);
    } else {
      spdlog::warn("bridge: client {} disconnected abnormally: close code {} ({}), {}; sent {}, dropped {}",
                   remote, code, websocketpp::close::status::get_string(code),
                   ec ? "transport: " + ec.message() : std::string("no transport error"), sent, dropped);
    }
    forget(h);
  }

  void on_fail(Hdl h) {
    auto con = server.get_con_from_hdl(h);
    if (stopped.load()) return;  // the pending accept, cancelled by stop()
    ++counters.handshake_failures;
    spdlog::warn("bridge: client {}: connection failed before or during the WebSocket handshake: {}",
                 con->get_remote_endpoint(), con->get_ec().message());
    forget(h);
  }

  void on_message(Hdl h, WsServer::message_ptr msg) {
    auto it = clients.find(h);
    if (it == clients.end()) return;
    Client& c = it->second;
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      reject(h, c, "binary client messages are not supported (this server has no clientPublish capability)");
      return;
    }
    json j;
    try {
      j = json::parse(msg->get_payload());
    } catch (const json::exception& e) {
      reject(h, c, std::string("invalid JSON: ") + e.what());
      return;
    }
    if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      reject(h, c, "a client message must be a JSON object with a string \"op\"");
      return;
    }
    const std::string op = j["op"];
    try {
      if (op == "subscribe") {
        subscribe(h, c, j);
      } else if (op == "unsubscribe") {
        unsubscribe(h, c, j);
      } else {
        reject(h, c, "unsupported op \"" + op + "\" (this server has no capabilities: subscribe and unsubscribe only)");
      }
    } catch (const json::exception& e) {
      reject(h, c, "malformed \"" + op + "\": " + e.what());
    }
  }

  static bool is_u32(const json& v) {
    return v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0);
  }

  void subscribe(Hdl h, Client& c, const json& j) {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
      reject(h, c, "subscribe: \"subscriptions\" must be an array of {id, channelId}");
      return;
    }
    for (const auto& s : j["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !is_u32(s["id"]) ||
          !is_u32(s["channelId"])) {
        reject(h, c, "subscribe: each subscription needs unsigned integers \"id\" and \"channelId\"; got " + s.dump());
        continue;
      }
      const std::uint64_t id = s["id"].get<std::uint64_t>();
      const std::uint64_t ch = s["channelId"].get<std::uint64_t>();
      bool known;
      {
        std::lock_guard<std::mutex> lock(channels_mutex);
        known = channels.count(static_cast<std::uint32_t>(ch)) > 0 && ch < kMaxChannels;
      }
      if (id > 0xFFFFFFFFull || !known) {
        reject(h, c, "subscribe: unknown channel " + std::to_string(ch));
        continue;
      }
      if (c.subscriptions.count(static_cast<std::uint32_t>(id))) {
        reject(h, c, "subscribe: subscription id " + std::to_string(id) + " is already in use");
        continue;
      }
      c.subscriptions[static_cast<std::uint32_t>(id)] = static_cast<std::uint32_t>(ch);
      ++subscribers[ch];
      spdlog::debug("bridge: client {} subscribed to channel {} (subscription {})", c.remote, ch, id);
    }
  }

  void unsubscribe(Hdl h, Client& c, const json& j) {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
      reject(h, c, "unsubscribe: \"subscriptionIds\" must be an array of unsigned integers");
      return;
    }
    for (const auto& v : j["subscriptionIds"]) {
      if (!is_u32(v) || v.get<std::uint64_t>() > 0xFFFFFFFFull) {
        reject(h, c, "unsubscribe: not a subscription id: " + v.dump());
        continue;
      }
      auto it = c.subscriptions.find(v.get<std::uint32_t>());
      if (it == c.subscriptions.end()) {
        reject(h, c, "unsubscribe: no subscription " + v.dump());
        continue;
      }
      --subscribers[it->second];
      c.subscriptions.erase(it);
    }
  }

  /// asio thread: sends a batch to every subscriber, dropping for slow clients.
  void dispatch(const std::vector<Item>& items) {
    const std::size_t limit = opts.max_client_buffer;
    std::string frame;
    for (auto& [h, c] : clients) {
      if (c.subscriptions.empty()) continue;
      std::error_code ec;
      auto con = server.get_con_from_hdl(h, ec);
      if (ec || con->get_state() != websocketpp::session::state::open) continue;
      for (const Item& item : items) {
        for (const auto& [sub, ch] : c.subscriptions) {
          if (ch != item.channel) continue;
          const std::size_t size = 13 + item.payload->size();
          const std::size_t buffered = con->get_buffered_amount();
          if (c.dropping && buffered < limit / 2) {
            spdlog::info("bridge: client {} caught up (send buffer {} bytes): sending again after dropping {} "
                         "messages", c.remote, buffered, c.dropped_in_episode);
            c.dropping = false;
            c.dropped_in_episode = 0;
          }
          if (c.dropping || buffered + size > limit) {
            if (!c.dropping) {
              c.dropping = true;
              spdlog::warn("bridge: client {} is too slow: {} bytes wait in its send buffer (limit {}); "
                           "dropping new messages for it until it catches up", c.remote, buffered, limit);
              send_status(h, kWarning,
                          "SkyArm bridge: you are too slow; new messages are dropped until your send buffer drains");
            }
            ++c.dropped;
            ++c.dropped_in_episode;
            ++counters.messages_dropped;
            continue;
          }
          frame.resize(size);
          frame[0] = static_cast<char>(kOpMessageData);
          put_u32(&frame, 1, sub);
          put_u64(&frame, 5, item.time_ns);
          std::copy(item.payload->begin(), item.payload->end(), frame.begin() + 13);
          const std::error_code sec = con->send(frame, websocketpp::frame::opcode::binary);
          if (!sec) {
            ++c.sent;
            ++counters.messages_sent;
            counters.bytes_sent += size;
          }
        }
      }
    }
  }
};

FoxgloveServer::FoxgloveServer(const ServerOptions& options) : impl_(std::make_unique<Impl>(options)) {
  Impl& m = *impl_;
  std::error_code ec;
  const asio::ip::address address = asio::ip::make_address(options.address, ec);
  if (ec) throw std::invalid_argument("--address '" + options.address + "': not an IP address (" + ec.message() + ")");
  if (options.port < 0 || options.port > 65535) {
    throw std::invalid_argument("--port " + std::to_string(options.port) + ": must be in [0, 65535]");
  }
  m.server.clear_access_channels(websocketpp::log::alevel::all);
  m.server.clear_error_channels(websocketpp::log::elevel::all);
  m.server.init_asio();
  m.server.set_reuse_addr(true);
  m.server.set_max_message_size(options.max_client_message);
  m.server.set_socket_init_handler([](Hdl, asio::ip::tcp::socket& s) {
    std::error_code e;
    s.set_option(asio::ip::tcp::no_delay(true), e);
  });
  m.server.set_validate_handler([&m](Hdl h) { return m.on_validate(h); });
  m.server.set_open_handler([&m](Hdl h) { m.on_open(h); });
  m.server.set_close_handler([&m](Hdl h) { m.on_close(h); });
  m.server.set_fail_handler([&m](Hdl h) { m.on_fail(h); });
  m.server.set_message_handler([&m](Hdl h, WsServer::message_ptr msg) { m.on_message(h, msg); });
  m.server.listen(asio::ip::tcp::endpoint(address, static_cast<unsigned short>(options.port)), ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + options.address + ":" + std::to_string(options.port) + ": " +
                             ec.message());
  }
  m.server.start_accept(ec);
  if (ec) throw std::runtime_error("cannot accept on " + options.address + ": " + ec.message());
  const auto local = m.server.get_local_endpoint(ec);
  m.bound_port = ec ? options.port : local.port();
  m.thread = std::thread([&m] {
    try {
      m.server.run();
    } catch (const std::exception& e) {
      spdlog::error("bridge: WebSocket server thread failed: {}", e.what());
    }
  });
}

FoxgloveServer::~FoxgloveServer() { stop(); }

void FoxgloveServer::stop() {
  Impl& m = *impl_;
  if (m.stopped.exchange(true)) return;
  asio::post(m.server.get_io_service(), [&m] {
    std::error_code ec;
    m.server.stop_listening(ec);
    std::vector<Hdl> open;
    for (const auto& [h, c] : m.clients) open.push_back(h);
    for (const auto& h : open) m.server.close(h, websocketpp::close::status::going_away, "bridge stopping", ec);
  });
  // Closing handshakes get a moment; then the loop is stopped whatever the clients do.
  asio::steady_timer timer(m.server.get_io_service());
  asio::post(m.server.get_io_service(), [&m, &timer] {
    timer.expires_after(std::chrono::milliseconds(500));
    timer.async_wait([&m](const std::error_code&) { m.server.stop(); });
  });
  if (m.thread.joinable()) m.thread.join();
}

int FoxgloveServer::port() const { return impl_->bound_port; }
const ServerOptions& FoxgloveServer::options() const { return impl_->opts; }

std::uint32_t FoxgloveServer::add_channel(const ChannelSpec& spec) {
  Impl& m = *impl_;
  std::uint32_t id;
  {
    std::lock_guard<std::mutex> lock(m.channels_mutex);
    if (m.next_channel >= kMaxChannels) throw std::logic_error("bridge: too many channels");
    id = m.next_channel++;
    m.channels[id] = spec;
  }
  const json msg = {{"op", "advertise"}, {"channels", json::array({channel_json(id, spec)})}};
  asio::post(m.server.get_io_service(), [&m, msg] {
    for (const auto& [h, c] : m.clients) m.send_text(h, msg);
  });
  return id;
}

void FoxgloveServer::remove_channel(std::uint32_t channel_id) {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.channels_mutex);
    if (!m.channels.erase(channel_id)) return;
  }
  asio::post(m.server.get_io_service(), [&m, channel_id] {
    const json msg = {{"op", "unadvertise"}, {"channelIds", json::array({channel_id})}};
    for (auto& [h, c] : m.clients) {
      for (auto it = c.subscriptions.begin(); it != c.subscriptions.end();) {
        if (it->second == channel_id) {
          --m.subscribers[channel_id];
          it = c.subscriptions.erase(it);
        } else {
          ++it;
        }
      }
      m.send_text(h, msg);
    }
  });
}

bool FoxgloveServer::has_subscribers(std::uint32_t channel_id) const {
  return channel_id < kMaxChannels && impl_->subscribers[channel_id].load(std::memory_order_relaxed) > 0;
}

bool FoxgloveServer::has_clients() const { return impl_->counters.clients_now.load() > 0; }

void FoxgloveServer::publish(std::uint32_t channel_id, std::uint64_t receive_time_ns,
                             std::shared_ptr<const std::string> payload) {
  if (!has_subscribers(channel_id)) return;
  std::lock_guard<std::mutex> lock(impl_->batch_mutex);
  impl_->batch.push_back({channel_id, receive_time_ns, std::move(payload)});
}

void FoxgloveServer::flush() {
  Impl& m = *impl_;
  auto items = std::make_shared<std::vector<Item>>();
  {
    std::lock_guard<std::mutex> lock(m.batch_mutex);
    if (m.batch.empty()) return;
    items->swap(m.batch);
  }
  asio::post(m.server.get_io_service(), [&m, items] { m.dispatch(*items); });
}

const ServerCounters& FoxgloveServer::counters() const { return impl_->counters; }

std::string FoxgloveServer::summary() const {
  const ServerCounters& c = impl_->counters;
  return "clients " + std::to_string(c.clients_connected.load()) + " (refused or failed " +
         std::to_string(c.handshake_failures.load()) + "), messages sent " + std::to_string(c.messages_sent.load()) +
         ", dropped for slow clients " + std::to_string(c.messages_dropped.load()) + ", bad client messages " +
         std::to_string(c.bad_client_messages.load());
}

}  // namespace skyarm::components::bridge
