/// @file
/// The bridge reads DDS on demand (docs/bridge.md "Reading DDS on demand"): a writer of
/// skyarm/plant/state in this process, the bridge as its own process, a Foxglove WebSocket
/// client (websocketpp) here. Checked through the writer's own matched-reader count, so the
/// test sees what the loop would feel:
///   - the bridge advertises the topic (it learnt the writer from discovery) and, with no
///     client and then with a client that subscribes to nothing, matches no reader to it;
///   - subscribing to the relayed channel creates exactly one reader, and the samples written
///     reach the client byte for byte;
///   - unsubscribing deletes it; subscribing to a computed channel made from the state
///     (skyarm/bridge/tracking) creates it again, and the client's disconnect deletes it;
///   - deleting the writer unadvertises the channel (discovery again, no reader involved).

#include <fstream>
#include <map>
#include <mutex>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include "common/runtime/participant.h"
#include "common/recording/raw_topic.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/process_group.h"

namespace skyarm {
namespace {

using json = nlohmann::json;
using WsClient = websocketpp::client<websocketpp::config::asio_client>;
using Clock = std::chrono::steady_clock;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class Pred>
bool wait_until(Pred pred, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (!pred()) {
    if (Clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

/// A minimal Foxglove WebSocket client: records the advertised channels and the messages.
class FoxgloveTestClient {
 public:
  explicit FoxgloveTestClient(const std::string& url) {
    ws_.clear_access_channels(websocketpp::log::alevel::all);
    ws_.clear_error_channels(websocketpp::log::elevel::all);
    ws_.init_asio();
    ws_.set_open_handler([this](websocketpp::connection_hdl h) {
      std::lock_guard<std::mutex> lock(mutex_);
      hdl_ = h;
      open_ = true;
    });
    ws_.set_close_handler([this](websocketpp::connection_hdl) {
      std::lock_guard<std::mutex> lock(mutex_);
      open_ = false;
    });
    ws_.set_message_handler([this](websocketpp::connection_hdl, WsClient::message_ptr m) { on_message(m); });
    std::error_code ec;
    auto con = ws_.get_connection(url, ec);
    if (ec) throw std::runtime_error("websocket client: " + url + ": " + ec.message());
    con->add_subprotocol("foxglove.websocket.v1");
    ws_.connect(con);
    thread_ = std::thread([this] { ws_.run(); });
  }
  ~FoxgloveTestClient() {
    ws_.stop();
    if (thread_.joinable()) thread_.join();
  }

  bool is_open() {
    std::lock_guard<std::mutex> lock(mutex_);
    return open_;
  }
  /// The channel id of `topic`, 0 if not advertised (now).
  std::uint32_t channel(const std::string& topic) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = channels_.find(topic);
    return it == channels_.end() ? 0 : it->second;
  }
  std::vector<std::string> payloads(std::uint32_t subscription) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> out;
    for (const auto& [sub, p] : messages_) {
      if (sub == subscription) out.push_back(p);
    }
    return out;
  }
  std::vector<std::string> statuses() {
    std::lock_guard<std::mutex> lock(mutex_);
    return statuses_;
  }

  void send(const json& j) {
    const std::string text = j.dump();
    asio::post(ws_.get_io_service(), [this, text] {
      std::error_code ec;
      ws_.send(hdl_, text, websocketpp::frame::opcode::text, ec);
    });
  }
  void subscribe(std::uint32_t id, std::uint32_t channel) {
    send({{"op", "subscribe"}, {"subscriptions", json::array({{{"id", id}, {"channelId", channel}}})}});
  }
  void unsubscribe(std::uint32_t id) { send({{"op", "unsubscribe"}, {"subscriptionIds", json::array({id})}}); }
  void close() {
    asio::post(ws_.get_io_service(), [this] {
      std::error_code ec;
      ws_.close(hdl_, websocketpp::close::status::normal, "done", ec);
    });
  }

 private:
  void on_message(WsClient::message_ptr m) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string& p = m->get_payload();
    if (m->get_opcode() == websocketpp::frame::opcode::binary) {
      if (p.size() < 13 || p[0] != 0x01) return;
      std::uint32_t sub = 0;
      for (int i = 0; i < 4; ++i) sub |= static_cast<std::uint32_t>(static_cast<unsigned char>(p[1 + i])) << (8 * i);
      messages_.emplace_back(sub, p.substr(13));
      return;
    }
    const json j = json::parse(p, nullptr, false);
    if (!j.is_object()) return;
    const std::string op = j.value("op", "");
    if (op == "advertise") {
      for (const auto& c : j["channels"]) channels_[c["topic"].get<std::string>()] = c["id"].get<std::uint32_t>();
    } else if (op == "unadvertise") {
      for (const auto& id : j["channelIds"]) {
        for (auto it = channels_.begin(); it != channels_.end();) {
          if (it->second == id.get<std::uint32_t>()) it = channels_.erase(it);
          else ++it;
        }
      }
    } else if (op == "status") {
      statuses_.push_back(j.dump());
    }
  }

  WsClient ws_;
  std::thread thread_;
  std::mutex mutex_;
  websocketpp::connection_hdl hdl_;
  bool open_ = false;
  std::map<std::string, std::uint32_t> channels_;
  std::vector<std::pair<std::uint32_t, std::string>> messages_;
  std::vector<std::string> statuses_;
};

TEST(BridgeOnDemand, NoClientNoReaderASubscriptionCreatesOneAndDataFlows) {
  using namespace std::chrono_literals;
  testing::TempDir tmp;
  const int domain = testing::acquire_test_domain();
  runtime::ParticipantOptions o;
  o.profiles_file = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";
  o.domain_id = domain;
  o.name = "plant";
  runtime::Participant participant(o);
  auto writer = std::make_unique<runtime::Writer<msg::PlantState>>(participant, runtime::ClockMode::kRealtime);

  const std::string log = tmp.path() + "/bridge.log";
  testing::ProcessGroup g;
  g.start("bridge",
          {std::string(SKYARM_BINARY_DIR) + "/bin/bridge", "--domain", std::to_string(domain), "--port", "0",
           "--participant-profile", "skyarm_participant_udp", "--profiles", o.profiles_file, "--log-level", "info"},
          log);
  std::string port;
  ASSERT_TRUE(wait_until(
      [&] {
        std::smatch m;
        const std::string text = slurp(log);
        if (std::regex_search(text, m, std::regex("serving foxglove.websocket.v1 on ws://127.0.0.1:([0-9]+)"))) {
          port = m[1];
        }
        return !port.empty();
      },
      20s))
      << slurp(log);
  ASSERT_TRUE(wait_until([&] { return slurp(log).find("advertising skyarm/plant/state") != std::string::npos; },
                         30s))
      << "the bridge never learnt of the state writer:\n" << slurp(log);
  // No client: the topic is advertised, yet nobody reads it.
  std::this_thread::sleep_for(1500ms);
  EXPECT_EQ(writer->matched(), 0) << "a bridge with no client matched a reader to the state writer";

  FoxgloveTestClient client("ws://127.0.0.1:" + port);
  ASSERT_TRUE(wait_until([&] { return client.channel("skyarm/plant/state") != 0; }, 10s)) << slurp(log);
  const std::uint32_t state_channel = client.channel("skyarm/plant/state");
  const std::uint32_t tracking_channel = client.channel("skyarm/bridge/tracking");
  ASSERT_NE(tracking_channel, 0u);
  std::this_thread::sleep_for(1000ms);
  EXPECT_EQ(writer->matched(), 0) << "a client that subscribes to nothing made the bridge read the state";

  // Subscribing creates the reader; what is written reaches the client byte for byte, every
  // tenth write (bridge.relay_rate 100 Hz at h = 1 ms; the writer filters for the bridge).
  client.subscribe(1, state_channel);
  ASSERT_TRUE(wait_until([&] { return writer->matched() == 1; }, 15s))
      << "matched " << writer->matched() << "\n" << slurp(log);
  std::map<std::uint64_t, std::string> written;  // seq -> CDR bytes as a DataWriter writes them
  for (std::uint64_t seq = 1000; seq < 1300; ++seq) {  // RTPS sequence numbers 1..300
    msg::PlantState s;
    s.header().seq(seq);
    s.header().source_id("plant");
    s.eta(std::vector<double>(8, 0.001 * static_cast<double>(seq)));
    writer->write(s);  // stamps publish_time_ns, so the bytes are taken after the write
    written[seq] = recording::encode(s);
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(wait_until([&] { return client.payloads(1).size() >= 20; }, 10s))
      << client.payloads(1).size() << " of 30 states relayed\n" << slurp(log);
  std::this_thread::sleep_for(200ms);
  EXPECT_LE(client.payloads(1).size(), 30u) << "more than every tenth state relayed";
  for (const std::string& p : client.payloads(1)) {
    msg::PlantState s;
    ASSERT_TRUE(recording::decode(p, &s)) << p.size() << " bytes";
    ASSERT_TRUE(written.count(s.header().seq())) << "seq " << s.header().seq() << " was never written";
    EXPECT_EQ((s.header().seq() - 999) % 10, 0u) << "seq " << s.header().seq() << " is not a tenth write";
    // The DataWriter pads its payload to a multiple of 4 bytes; encode() does not.
    const std::string& w = written[s.header().seq()];
    EXPECT_EQ(p.substr(0, w.size()), w) << "seq " << s.header().seq() << ": bytes differ";
    EXPECT_LT(p.size() - w.size(), 4u) << "seq " << s.header().seq();
    EXPECT_EQ(p.find_first_not_of('\0', w.size()), std::string::npos) << "seq " << s.header().seq();
  }

  // The last subscriber leaves: the reader goes.
  client.unsubscribe(1);
  EXPECT_TRUE(wait_until([&] { return writer->matched() == 0; }, 15s)) << slurp(log);
  // A computed channel needs the state: the reader comes back, and goes with the client.
  client.subscribe(2, tracking_channel);
  EXPECT_TRUE(wait_until([&] { return writer->matched() == 1; }, 15s)) << slurp(log);
  client.close();
  EXPECT_TRUE(wait_until([&] { return !client.is_open(); }, 5s));
  EXPECT_TRUE(wait_until([&] { return writer->matched() == 0; }, 15s)) << slurp(log);
  EXPECT_TRUE(client.statuses().empty()) << client.statuses().front();

  // The writer leaves: discovery alone unadvertises its channel.
  writer.reset();
  EXPECT_TRUE(wait_until(
      [&] { return slurp(log).find("skyarm/plant/state has no writer any more") != std::string::npos; },
      15s))
      << slurp(log);

  g.kill_all();
  EXPECT_EQ(g.processes().front().status, 0) << slurp(log);
  const std::string text = slurp(log);
  EXPECT_NE(text.find("reading skyarm/plant/state on DDS (a client wants it)"), std::string::npos) << text;
  EXPECT_NE(text.find("reading skyarm/plant/state on DDS (a client wants it: a computed channel"), std::string::npos)
      << text;
  EXPECT_NE(text.find("no client wants skyarm/plant/state: its DDS reader is deleted"), std::string::npos) << text;
}

}  // namespace
}  // namespace skyarm
