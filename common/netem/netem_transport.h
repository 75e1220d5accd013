#pragma once
/// @file
/// The netem transport decorator: a Fast DDS 2.9 `ChainingTransport` over UDPv4 that delays
/// (fixed + uniform/normal jitter), drops, and can restrict both to chosen destinations, the
/// outgoing datagrams of one participant. Receiving is untouched, so it works across hosts:
/// each process shapes what it sends.
///
/// Per destination locator of each send call, in the caller's thread:
///   1. not matched by `dst` filters       -> sent now, untouched;
///   2. loss draw u < loss                 -> dropped (counted, send reports success like a
///                                            lost UDP datagram would);
///   3. drawn delay d == 0                 -> sent now;
///   4. otherwise                          -> copied into the delay queue, due = now + d
///                                            (reorder=false: due = max(due, previous due to
///                                            that destination), so per-destination FIFO).
/// Each destination draws independently, like separate links: one RTPS message that Fast DDS
/// sends to several readers in one call loses/delays independently per reader.
///
/// Scope: every datagram the participant sends is a candidate, discovery included. Without
/// `dst`, SPDP (multicast) and SEDP are shaped too, so matching takes longer and a lossy spec
/// also loses discovery traffic (Fast DDS repeats it). To shape samples only, filter on the
/// peer's user-data unicast port, 7400 + 250 * domain + 11 + 2 * participant_id (RTPS default
/// port mapping), e.g. `dst=*:7413` for participant 1 of domain 0. Multicast destinations
/// (224.0.0.0/4) are shaped on every interface socket UDPv4 opens, each copy independently.
///
/// The delay queue is a binary heap ordered by (due, arrival order), served by one dedicated
/// thread that waits on absolute deadlines (condition_variable::wait_until on steady_clock) and
/// hands each due datagram to the UDPv4 sender resource; the caller's thread never waits for
/// the delay. The thread runs with 1 ns timer slack and learns its own wake-up latency (EWMA,
/// capped at 0.5 ms), waking that much early, so datagrams leave near their due time (mean
/// send-minus-due measured +20..+200 us on the 2-core dev VM under build load; the counters
/// report it). The queue is bounded by datagram count and payload bytes: a datagram that
/// would overflow either bound is dropped and counted (`dropped_overflow`), never memory
/// growth.
/// The per-destination "previous due" table has one entry per destination seen (bounded by
/// the discovered peers).
///
/// Lifetime: every sender resource handed to Fast DDS is a wrapper; when Fast DDS closes it,
/// its queued datagrams are discarded (counted `dropped_shutdown`) and the close waits for a
/// send in progress on it, so the queue thread never touches a closed socket. Destroying the
/// transport stops the thread and discards what is still queued (also counted).
///
/// Threading: Fast DDS calls send() from several threads; the RNG, queue and table share one
/// mutex, held only for the draws and the push (no syscall under it). The queue thread calls
/// the UDP sender resource concurrently with Fast DDS's own threads; that is a synchronous
/// sendto() on a datagram socket, which the kernel makes atomic per datagram.
///
/// Only what goes through the transport can be shaped: intraprocess delivery and data sharing
/// bypass it (latency_injection.h switches both off).

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

#include "common/netem/netem_config.h"

namespace skyarm::netem {

/// What the decorator did, per destination locator (atomics: updated on Fast DDS threads and
/// the queue thread). Shared by every transport made from one descriptor.
struct NetemCounters {
  /// handed to the UDP layer at once (not matched, or zero delay); UDPv4 itself skips the
  /// unicast destinations on its multicast-only sockets, so this can exceed datagrams on the wire
  std::atomic<std::uint64_t> passed{0};
  std::atomic<std::uint64_t> delayed{0};           ///< queued for a later send
  std::atomic<std::uint64_t> sent_delayed{0};      ///< queued and sent at their due time
  std::atomic<std::uint64_t> dropped_loss{0};      ///< dropped by the loss draw
  std::atomic<std::uint64_t> dropped_overflow{0};  ///< dropped because the queue was full
  std::atomic<std::uint64_t> dropped_shutdown{0};  ///< queued when their channel/transport closed
  std::atomic<std::uint64_t> send_failures{0};     ///< delayed sends the UDP layer refused
  std::atomic<std::uint64_t> late_ns_max{0};       ///< worst lateness of a delayed send vs its due time
  std::atomic<std::int64_t> timing_error_ns_sum{0};  ///< sum of (sent - due); mean = sum / (sent_delayed + send_failures)
};

/// Receives one human-readable line (start-up description, first overflow, shutdown summary).
/// Called from Fast DDS threads: must be thread-safe (spdlog loggers are).
using NetemLog = std::function<void(const std::string&)>;

class DelayLine;

/// Descriptor for the decorator; put it in `DomainParticipantQos::transport().user_transports`
/// (apply_latency_injection() does that). The low level is a UDPv4 descriptor (its interface
/// whitelist, buffer sizes, etc. apply unchanged).
struct NetemTransportDescriptor : public eprosima::fastdds::rtps::ChainingTransportDescriptor {
  NetemTransportDescriptor(std::shared_ptr<eprosima::fastdds::rtps::UDPv4TransportDescriptor> low_level,
                           NetemConfig netem_config, NetemLog netem_log = {});

  eprosima::fastdds::rtps::TransportInterface* create_transport() const override;

  NetemConfig config;
  NetemLog log;
  std::shared_ptr<NetemCounters> counters = std::make_shared<NetemCounters>();
};

class NetemTransport : public eprosima::fastdds::rtps::ChainingTransport {
 public:
  explicit NetemTransport(const NetemTransportDescriptor& descriptor);
  ~NetemTransport() override;

  bool init(const eprosima::fastrtps::rtps::PropertyPolicy* properties = nullptr) override;

  eprosima::fastdds::rtps::TransportDescriptorInterface* get_configuration() override { return &descriptor_; }

  void shutdown() override { low_level_transport_->shutdown(); }

  /// Wraps each new UDP sender resource so its queued datagrams die with it.
  bool OpenOutputChannel(eprosima::fastdds::rtps::SendResourceList& sender_resource_list,
                         const eprosima::fastrtps::rtps::Locator_t& locator) override;

  bool send(eprosima::fastrtps::rtps::SenderResource* low_sender_resource,
            const eprosima::fastrtps::rtps::octet* send_buffer, std::uint32_t send_buffer_size,
            eprosima::fastrtps::rtps::LocatorsIterator* destination_locators_begin,
            eprosima::fastrtps::rtps::LocatorsIterator* destination_locators_end,
            const std::chrono::steady_clock::time_point& timeout) override;

  void receive(eprosima::fastdds::rtps::TransportReceiverInterface* next_receiver,
               const eprosima::fastrtps::rtps::octet* receive_buffer, std::uint32_t receive_buffer_size,
               const eprosima::fastrtps::rtps::Locator_t& local_locator,
               const eprosima::fastrtps::rtps::Locator_t& remote_locator) override;

  /// send() for a datagram from channel `channel` (a wrapped sender resource); unicast
  /// destinations are shaped only if that channel really sends unicast.
  bool send_on_channel(std::uint64_t channel, bool shapes_unicast,
                       eprosima::fastrtps::rtps::SenderResource* low_sender_resource,
                       const eprosima::fastrtps::rtps::octet* send_buffer, std::uint32_t send_buffer_size,
                       eprosima::fastrtps::rtps::LocatorsIterator* destination_locators_begin,
                       eprosima::fastrtps::rtps::LocatorsIterator* destination_locators_end,
                       const std::chrono::steady_clock::time_point& timeout);

 private:
  NetemTransportDescriptor descriptor_;
  std::shared_ptr<DelayLine> line_;
  bool low_has_whitelist_ = false;
  bool first_resource_opened_ = false;
};

}  // namespace skyarm::netem
