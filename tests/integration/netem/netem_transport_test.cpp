// The netem decorator measured through real Fast DDS 2.9 participants in one process (UDPv4 on
// loopback, intraprocess delivery and data sharing off, so every sample crosses the transport).
//
// A "sender" participant publishes probes on `netem_ping`; one or two "echo" participants take
// them and answer on `netem_pong`. Every participant reads the same steady_clock, so the one-way
// latency of each leg is an exact difference. The decorator is only on the sender: its sends
// (sender -> echo) are shaped, the echoes (echo -> sender) are the untouched control.
//
// Bounds: the added one-way latency (median over N probes, minus the median of the
// same measurement with a zero config) matches the configured delay within max(10 %, 0.5 ms);
// zero config adds < 0.5 ms; loss is within 5 binomial sigma; a dst filter slows only its link.
// Each measurement runs on a domain no other running test holds (tests/common/test_domain.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tests/common/test_domain.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "common/netem/latency_injection.h"
#include "netem_probePubSubTypes.h"

namespace skyarm::netem {
namespace {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using Probe = skyarm_netem_test::NetemProbe;
using namespace std::chrono_literals;


constexpr auto kMatchTimeout = 15s;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

/// User-traffic unicast port of participant `participant_id` on `domain` (RTPS default ports:
/// 7400 + 250 d + 11 + 2 p).
std::uint16_t user_unicast_port(int domain, int participant_id) {
  return static_cast<std::uint16_t>(7400 + 250 * domain + 11 + 2 * participant_id);
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// One participant with one writer and one reader (best effort, volatile, no data sharing),
/// optionally on the netem transport.
class Node {
 public:
  Node(int domain, int participant_id, const std::optional<NetemConfig>& netem, const std::string& write_topic,
       const std::string& read_topic) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    dds::DomainParticipantQos pqos = factory->get_default_participant_qos();
    pqos.wire_protocol().participant_id = participant_id;
    if (netem) {
      descriptor_ = apply_latency_injection(pqos, *netem);
    } else {
      // The control: the same UDPv4, undecorated, also without shared memory.
      pqos.transport().use_builtin_transports = false;
      pqos.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
    }
    participant_ = factory->create_participant(domain, pqos);
    if (participant_ == nullptr) throw std::runtime_error("create_participant failed");
    type_.register_type(participant_);
    publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    write_topic_ = participant_->create_topic(write_topic, type_.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    read_topic_ = participant_->create_topic(read_topic, type_.get_type_name(), dds::TOPIC_QOS_DEFAULT);

    dds::DataWriterQos wqos = publisher_->get_default_datawriter_qos();
    wqos.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    wqos.durability().kind = dds::VOLATILE_DURABILITY_QOS;
    wqos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    wqos.history().depth = 16;
    apply_latency_injection(wqos);  // data sharing off (it would bypass the transport)
    writer_ = publisher_->create_datawriter(write_topic_, wqos);

    dds::DataReaderQos rqos = subscriber_->get_default_datareader_qos();
    rqos.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    rqos.durability().kind = dds::VOLATILE_DURABILITY_QOS;
    rqos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    rqos.history().depth = 4000;
    apply_latency_injection(rqos);
    reader_ = subscriber_->create_datareader(read_topic_, rqos);
    if (!writer_ || !reader_) throw std::runtime_error("create endpoints failed");
  }

  ~Node() {
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  bool wait_matched(int writers_peers, int readers_peers) {
    const auto deadline = Clock::now() + kMatchTimeout;
    while (Clock::now() < deadline) {
      dds::PublicationMatchedStatus pub;
      dds::SubscriptionMatchedStatus sub;
      writer_->get_publication_matched_status(pub);
      reader_->get_subscription_matched_status(sub);
      if (pub.current_count >= writers_peers && sub.current_count >= readers_peers) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }

  dds::DataWriter* writer() { return writer_; }
  dds::DataReader* reader() { return reader_; }
  const std::shared_ptr<NetemTransportDescriptor>& descriptor() const { return descriptor_; }

 private:
  dds::TypeSupport type_{new skyarm_netem_test::NetemProbePubSubType()};
  dds::DomainParticipant* participant_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  dds::Topic* write_topic_ = nullptr;
  dds::Topic* read_topic_ = nullptr;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  std::shared_ptr<NetemTransportDescriptor> descriptor_;
};

/// An echo participant: takes pings, stamps arrival, answers with a pong (own thread, not in a
/// listener). Records the sequence numbers it received, in arrival order.
class Echo {
 public:
  Echo(int domain, int participant_id, std::uint32_t id, const std::optional<NetemConfig>& netem = std::nullopt)
      : id_(id), node_(domain, participant_id, netem, "netem_pong", "netem_ping") {
    thread_ = std::thread([this] { run(); });
  }
  ~Echo() {
    stop_ = true;
    thread_.join();
  }
  Node& node() { return node_; }
  std::vector<std::uint32_t> received() {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }

 private:
  void run() {
    Probe probe;
    dds::SampleInfo info;
    while (!stop_) {
      if (!node_.reader()->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 20000000))) continue;
      while (node_.reader()->take_next_sample(&probe, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        probe.ping_received_ns(now_ns());
        probe.responder(id_);
        {
          std::lock_guard<std::mutex> lock(mutex_);
          received_.push_back(probe.probe_id());
        }
        probe.pong_sent_ns(now_ns());
        node_.writer()->write(&probe);
      }
    }
  }

  std::uint32_t id_;
  Node node_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::uint32_t> received_;
  std::thread thread_;
};

/// One-way latencies (ms) per echo id, from completed ping-pongs.
struct Legs {
  std::map<std::uint32_t, std::vector<double>> out;   ///< sender -> echo (shaped)
  std::map<std::uint32_t, std::vector<double>> back;  ///< echo -> sender (never shaped)
};

/// Ping-pong on a fixed schedule: probe k leaves at k x `period` and waits for a pong from every
/// echo until the next slot. The schedule is the same for a shaped run and its zero-config
/// control, so both see the same idle gaps (waking an idle thread costs ~0.1 ms on these VMs)
/// and the difference is the decorator alone. The first `warmup` exchanges are discarded.
Legs ping_pong(Node& sender, std::size_t echoes, int count, Clock::duration period, int warmup = 10) {
  Legs legs;
  Probe ping;
  Probe pong;
  dds::SampleInfo info;
  std::set<std::pair<std::uint32_t, std::uint32_t>> recorded;  // (probe, echo)
  const auto start = Clock::now();
  for (int k = 0; k < count + warmup; ++k) {
    std::this_thread::sleep_until(start + k * period);
    ping.probe_id(static_cast<std::uint32_t>(k));
    ping.responder(0);
    ping.ping_sent_ns(now_ns());
    sender.writer()->write(&ping);
    std::size_t answered = 0;
    const auto deadline = start + (k + 1) * period;
    while (answered < echoes && Clock::now() < deadline) {
      if (!sender.reader()->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 1000000))) continue;
      while (sender.reader()->take_next_sample(&pong, &info) == ReturnCode_t::RETCODE_OK) {
        const std::int64_t arrived = now_ns();
        if (!info.valid_data) continue;
        // A pong of an earlier slot that came late (a loaded machine) still carries exact
        // stamps: keep it. Only its own slot's pongs end the wait.
        if (pong.probe_id() == static_cast<std::uint32_t>(k)) ++answered;
        if (pong.probe_id() < static_cast<std::uint32_t>(warmup) ||
            !recorded.insert({pong.probe_id(), pong.responder()}).second) {
          continue;
        }
        legs.out[pong.responder()].push_back(1e-6 * double(pong.ping_received_ns() - pong.ping_sent_ns()));
        legs.back[pong.responder()].push_back(1e-6 * double(arrived - pong.pong_sent_ns()));
      }
    }
  }
  return legs;
}

/// Median one-way latency sender -> echo 1 and back, for one sender config, on `domain`.
struct Medians {
  double out_ms;
  double back_ms;
  std::size_t samples;
  double late_mean_us;  ///< the decorator's mean send time minus due time
};
Medians measure(int domain, const std::optional<NetemConfig>& sender_netem, int count, Clock::duration period) {
  Node sender(domain, 0, sender_netem, "netem_ping", "netem_pong");
  Echo echo(domain, 1, 1);
  EXPECT_TRUE(sender.wait_matched(1, 1));
  EXPECT_TRUE(echo.node().wait_matched(1, 1));
  const Legs legs = ping_pong(sender, 1, count, period);
  const auto out = legs.out.count(1) ? legs.out.at(1) : std::vector<double>{};
  const auto back = legs.back.count(1) ? legs.back.at(1) : std::vector<double>{};
  double late_mean_us = 0.0;
  if (sender.descriptor()) {
    const NetemCounters& c = *sender.descriptor()->counters;
    const auto sent = c.sent_delayed.load() + c.send_failures.load();
    if (sent > 0) late_mean_us = 1e-3 * double(c.timing_error_ns_sum.load()) / double(sent);
  }
  return {median(out), median(back), out.size(), late_mean_us};
}

double tolerance_ms(double delay_ms) { return std::max(0.1 * delay_ms, 0.5); }

class NetemTransportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // The control runs must not use intraprocess delivery either (apply_latency_injection
    // switches it off for the netem runs; do the same up front for all).
    eprosima::fastrtps::LibrarySettingsAttributes library;
    library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  }
};

TEST_F(NetemTransportTest, ZeroConfigAddsNoMeasurableDelay) {
  const Medians plain = measure(skyarm::testing::acquire_test_domain(), std::nullopt, 200, 5ms);
  const Medians zero = measure(skyarm::testing::acquire_test_domain(), parse_netem_spec(""), 200, 5ms);
  ASSERT_GE(plain.samples, 150u);
  ASSERT_GE(zero.samples, 150u);
  RecordProperty("plain_out_ms", std::to_string(plain.out_ms));
  RecordProperty("zero_out_ms", std::to_string(zero.out_ms));
  EXPECT_LT(std::abs(zero.out_ms - plain.out_ms), 0.5) << "plain " << plain.out_ms << " ms, zero " << zero.out_ms;
}

/// GIVEN a fixed delay (and optional jitter) on the sender WHEN probes ping-pong THEN the median
/// one-way latency sender->echo grows by the delay and echo->sender does not change.
/// The control and the shaped run each take their own test domain.
void expect_added_delay(const std::string& spec, double expected_ms, int count, Clock::duration period) {
  const Medians zero = measure(skyarm::testing::acquire_test_domain(), parse_netem_spec(""), count, period);
  const Medians shaped = measure(skyarm::testing::acquire_test_domain(), parse_netem_spec(spec), count, period);
  ASSERT_GE(zero.samples, static_cast<std::size_t>(count * 0.75)) << spec;
  ASSERT_GE(shaped.samples, static_cast<std::size_t>(count * 0.75)) << spec;
  const double added = shaped.out_ms - zero.out_ms;
  std::printf("[netem] %s: zero %.3f ms, shaped %.3f ms, added %.3f ms (expected %.3f +- %.3f); back %.3f vs %.3f;"
              " queue thread off its due times by %+.1f us on average\n",
              spec.c_str(), zero.out_ms, shaped.out_ms, added, expected_ms, tolerance_ms(expected_ms),
              shaped.back_ms, zero.back_ms, shaped.late_mean_us);
  EXPECT_NEAR(added, expected_ms, tolerance_ms(expected_ms)) << spec;
  EXPECT_LT(std::abs(shaped.back_ms - zero.back_ms), 0.5) << spec << ": the receiving direction must be unchanged";
}

TEST_F(NetemTransportTest, FixedDelayAddsTheConfiguredOneWayLatency) {
  expect_added_delay("delay=5ms", 5.0, 150, 10ms);
}

TEST_F(NetemTransportTest, UniformJitterKeepsTheMedianAtTheDelay) {
  expect_added_delay("delay=15ms,jitter=3ms,dist=uniform,seed=3", 15.0, 100, 20ms);
}

TEST_F(NetemTransportTest, NormalJitterKeepsTheMedianAtTheDelay) {
  expect_added_delay("delay=10ms,jitter=2ms,dist=normal,seed=4", 10.0, 120, 20ms);
}

/// Median one-way latency sender -> echo 1 and sender -> echo 2, sender on `spec`.
std::pair<double, double> two_links(int domain, const std::string& spec) {
  Node sender(domain, 0, parse_netem_spec(spec), "netem_ping", "netem_pong");
  Echo first(domain, 1, 1);
  Echo second(domain, 2, 2);
  EXPECT_TRUE(sender.wait_matched(2, 2));
  EXPECT_TRUE(first.node().wait_matched(1, 1));
  EXPECT_TRUE(second.node().wait_matched(1, 1));
  Legs legs = ping_pong(sender, 2, 100, 15ms);
  EXPECT_GE(legs.out[1].size(), 75u) << spec;
  EXPECT_GE(legs.out[2].size(), 75u) << spec;
  return {median(legs.out[1]), median(legs.out[2])};
}

TEST_F(NetemTransportTest, DestinationFilterSlowsOnlyThatLink) {
  // Echo 1 (participant id 1) is slowed, echo 2 (participant id 2) is not; the control is the
  // same topology with a zero config on its own domain.
  const int domain = skyarm::testing::acquire_test_domain();
  const auto control = two_links(domain, "");
  const int shaped_domain = skyarm::testing::acquire_test_domain();
  const std::string spec = "delay=10ms,dst=*:" + std::to_string(user_unicast_port(shaped_domain, 1));
  const auto shaped = two_links(shaped_domain, spec);
  std::printf("[netem] %s: slowed link %.3f ms (control %.3f), other link %.3f ms (control %.3f)\n", spec.c_str(),
              shaped.first, control.first, shaped.second, control.second);
  EXPECT_NEAR(shaped.first - control.first, 10.0, tolerance_ms(10.0));
  EXPECT_LT(std::abs(shaped.second - control.second), 0.5) << "the unfiltered link must not be slowed";
}

/// Streams `count` probes at `spacing` without waiting; returns the wall time of the writes.
Clock::duration stream(Node& sender, int count, Clock::duration spacing) {
  Probe ping;
  const auto start = Clock::now();
  for (int k = 0; k < count; ++k) {
    std::this_thread::sleep_until(start + k * spacing);
    ping.probe_id(static_cast<std::uint32_t>(k));
    ping.ping_sent_ns(now_ns());
    sender.writer()->write(&ping);
  }
  return Clock::now() - start;
}

TEST_F(NetemTransportTest, LossFractionIsObservedWithinBinomialTolerance) {
  const int domain = skyarm::testing::acquire_test_domain();
  const double p = 0.2;
  const int n = 2000;
  // Only the probe link is lossy (dst filter), so discovery is not slowed by the loss.
  const std::string spec = "loss=0.2,seed=11,dst=*:" + std::to_string(user_unicast_port(domain, 1));
  Node sender(domain, 0, parse_netem_spec(spec), "netem_ping", "netem_pong");
  Echo echo(domain, 1, 1);
  ASSERT_TRUE(sender.wait_matched(1, 1));
  ASSERT_TRUE(echo.node().wait_matched(1, 1));
  stream(sender, n, 500us);
  std::this_thread::sleep_for(300ms);
  const auto received = echo.received();
  const double lost = n - static_cast<double>(received.size());
  const double sigma = std::sqrt(n * p * (1 - p));
  const NetemCounters& c = *sender.descriptor()->counters;
  std::printf("[netem] %s: %d sent, %.0f lost (expected %.0f +- 5 x %.1f); counters dropped_loss=%llu\n", spec.c_str(),
              n, lost, n * p, sigma, static_cast<unsigned long long>(c.dropped_loss.load()));
  EXPECT_NEAR(lost, n * p, 5 * sigma);
  EXPECT_EQ(static_cast<double>(c.dropped_loss.load()), lost) << "every loss is the decorator's, counted";
}

TEST_F(NetemTransportTest, NoReorderKeepsPerDestinationOrderAndNeverBlocksTheWriter) {
  const int domain = skyarm::testing::acquire_test_domain();
  const int n = 400;
  // 5 ms +- 5 ms jitter on probes 0.5 ms apart: free jitter would reorder most of them, and a
  // best-effort reader drops a sample older than one it has (so reordering shows as loss).
  const std::string spec = "delay=5ms,jitter=5ms,dist=uniform,reorder=false,seed=5";
  Node sender(domain, 0, parse_netem_spec(spec), "netem_ping", "netem_pong");
  Echo echo(domain, 1, 1);
  ASSERT_TRUE(sender.wait_matched(1, 1));
  ASSERT_TRUE(echo.node().wait_matched(1, 1));
  const auto writing = stream(sender, n, 500us);
  std::this_thread::sleep_for(300ms);
  const auto received = echo.received();
  // If write() waited for the delay the stream would take n x 5 ms = 2 s; queued, it takes n x 0.5 ms.
  EXPECT_LT(writing, 1s) << "write() must not block for the injected delay";
  EXPECT_EQ(received.size(), static_cast<std::size_t>(n));
  EXPECT_TRUE(std::is_sorted(received.begin(), received.end()));
  EXPECT_EQ(sender.descriptor()->counters->dropped_overflow.load(), 0u);
}

TEST_F(NetemTransportTest, FreeJitterReordersDatagrams) {
  const int domain = skyarm::testing::acquire_test_domain();
  const int n = 400;
  const std::string spec = "delay=5ms,jitter=5ms,dist=uniform,seed=5";  // reorder=true (default)
  Node sender(domain, 0, parse_netem_spec(spec), "netem_ping", "netem_pong");
  Echo echo(domain, 1, 1);
  ASSERT_TRUE(sender.wait_matched(1, 1));
  ASSERT_TRUE(echo.node().wait_matched(1, 1));
  stream(sender, n, 500us);
  std::this_thread::sleep_for(300ms);
  const auto received = echo.received();
  std::printf("[netem] %s: %zu of %d kept in order by the best-effort reader\n", spec.c_str(), received.size(), n);
  // The reader keeps only samples newer than the newest it has: reordered ones are discarded.
  EXPECT_LT(received.size(), static_cast<std::size_t>(n * 0.9));
  EXPECT_EQ(sender.descriptor()->counters->dropped_loss.load(), 0u);
}

TEST_F(NetemTransportTest, FullQueueDropsAndCountsInsteadOfGrowing) {
  const int domain = skyarm::testing::acquire_test_domain();
  const int n = 200;
  // 100 ms delay, probes 0.5 ms apart: about 200 would wait at once; the limit holds 20 (the
  // discovery traffic to this destination shares it).
  const std::string spec = "delay=100ms,limit=20,dst=*:" + std::to_string(user_unicast_port(domain, 1));
  Node sender(domain, 0, parse_netem_spec(spec), "netem_ping", "netem_pong");
  Echo echo(domain, 1, 1);
  ASSERT_TRUE(sender.wait_matched(1, 1));
  ASSERT_TRUE(echo.node().wait_matched(1, 1));
  stream(sender, n, 500us);
  std::this_thread::sleep_for(400ms);
  const auto received = echo.received();
  const NetemCounters& c = *sender.descriptor()->counters;
  std::printf("[netem] %s: %zu received, dropped_overflow=%llu\n", spec.c_str(), received.size(),
              static_cast<unsigned long long>(c.dropped_overflow.load()));
  EXPECT_GT(c.dropped_overflow.load(), 0u);
  EXPECT_EQ(received.size() + c.dropped_overflow.load(), static_cast<std::size_t>(n));
  EXPECT_LE(received.size(), 40u);
}

TEST_F(NetemTransportTest, ApplyLeavesOnlyTheDecoratedUdpTransportAndKeepsTheProfilesUdpSettings) {
  eprosima::fastrtps::LibrarySettingsAttributes full;
  full.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_FULL;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(full);
  dds::DomainParticipantQos qos;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  udp->sendBufferSize = 123456;
  qos.transport().use_builtin_transports = true;
  qos.transport().user_transports.push_back(udp);
  const auto descriptor = apply_latency_injection(qos, parse_netem_spec("delay=1ms"));
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  EXPECT_EQ(qos.transport().user_transports[0], descriptor);
  const auto low =
      std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(descriptor->low_level_descriptor);
  ASSERT_TRUE(low);
  EXPECT_NE(low, udp) << "a copy: the profile's own descriptor is not modified";
  EXPECT_EQ(low->interfaceWhiteList, std::vector<std::string>{"127.0.0.1"});
  EXPECT_EQ(low->sendBufferSize, 123456u);
  EXPECT_EQ(eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings().intraprocess_delivery,
            eprosima::fastrtps::INTRAPROCESS_OFF);

  dds::DataWriterQos wqos;
  apply_latency_injection(wqos);
  EXPECT_EQ(wqos.data_sharing().kind(), dds::OFF);
}

TEST_F(NetemTransportTest, LogsWhatItAppliesAtStartAndASummaryAtClose) {
  std::mutex mutex;
  std::vector<std::string> lines;
  {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    dds::DomainParticipantQos qos = factory->get_default_participant_qos();
    apply_latency_injection(qos, parse_netem_spec("delay=2ms,jitter=1ms,loss=1%,dst=127.0.0.1:7411"),
                            [&](const std::string& line) {
                              std::lock_guard<std::mutex> lock(mutex);
                              lines.push_back(line);
                            });
    dds::DomainParticipant* participant = factory->create_participant(skyarm::testing::acquire_test_domain(), qos);
    ASSERT_NE(participant, nullptr);
    factory->delete_participant(participant);
  }
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines.front(),
            "netem: latency injection on UDPv4 sends: delay=2ms jitter=1ms dist=uniform loss=0.01 "
            "dst=[127.0.0.1:7411] reorder=true seed=1 limit=10000 datagrams/33554432 bytes");
  EXPECT_EQ(lines.back().rfind("netem: closed; passed=", 0), 0u) << lines.back();
}

}  // namespace
}  // namespace skyarm::netem
