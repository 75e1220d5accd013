#include "common/netem/netem_transport.h"

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#ifdef __linux__
#include <sys/prctl.h>
#endif

#include <fastdds/rtps/common/Locator.h>
#include <fastdds/rtps/network/SenderResource.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

namespace skyarm::netem {

namespace rtps = eprosima::fastdds::rtps;
namespace frtps = eprosima::fastrtps::rtps;
using Clock = std::chrono::steady_clock;

namespace {

/// LocatorsIterator over a contiguous array of locators (what UDP's send walks).
class LocatorSpanIterator : public frtps::LocatorsIterator {
 public:
  explicit LocatorSpanIterator(const frtps::Locator_t* at) : at_(at) {}
  LocatorsIterator& operator++() override {
    ++at_;
    return *this;
  }
  bool operator==(const LocatorsIterator& other) const override {
    return at_ == static_cast<const LocatorSpanIterator&>(other).at_;
  }
  bool operator!=(const LocatorsIterator& other) const override { return !(*this == other); }
  const frtps::Locator_t& operator*() const override { return *at_; }

 private:
  const frtps::Locator_t* at_;
};

std::array<std::uint8_t, 4> ipv4_of(const frtps::Locator_t& locator) {
  return {locator.address[12], locator.address[13], locator.address[14], locator.address[15]};
}

bool is_ipv4_multicast(const frtps::Locator_t& locator) {
  return locator.address[12] >= 224 && locator.address[12] <= 239;
}

bool is_power_of_two(std::uint64_t n) { return n != 0 && (n & (n - 1)) == 0; }

}  // namespace

/// The delay queue and its thread; shared by the transport and its sender-resource wrappers so
/// teardown order inside Fast DDS cannot leave a dangling pointer either way.
class DelayLine {
 public:
  DelayLine(const NetemConfig& config, std::shared_ptr<NetemCounters> counters, NetemLog log)
      : config_(config),
        counters_(std::move(counters)),
        log_(std::move(log)),
        rng_(config.seed),
        uniform_jitter_(-1.0, 1.0),
        normal_jitter_(0.0, 1.0),
        unit_(0.0, 1.0) {
    heap_.reserve(std::min<std::size_t>(config_.limit_datagrams, 4096));
  }

  ~DelayLine() { stop(); }

  void start() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (worker_.joinable() || stopping_) return;
    worker_ = std::thread([this] { run(); });
  }

  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      stopping_ = true;
      counters_->dropped_shutdown += heap_.size();
      heap_.clear();
      queued_bytes_ = 0;
    }
    wake_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

  std::uint64_t new_channel() { return next_channel_.fetch_add(1) + 1; }

  /// Discard what `channel` still has queued and wait until no send on it is in progress.
  void retire(std::uint64_t channel) {
    std::unique_lock<std::mutex> lock(mutex_);
    // partition (not remove_if) keeps the removed entries intact for the byte count.
    const auto removed_from = std::partition(heap_.begin(), heap_.end(),
                                             [channel](const Entry& e) { return e.channel != channel; });
    const auto removed = static_cast<std::uint64_t>(std::distance(removed_from, heap_.end()));
    for (auto it = removed_from; it != heap_.end(); ++it) queued_bytes_ -= it->payload->size();
    heap_.erase(removed_from, heap_.end());
    std::make_heap(heap_.begin(), heap_.end(), Later{});
    counters_->dropped_shutdown += removed;
    idle_.wait(lock, [&] { return in_flight_channel_ != channel; });
  }

  /// The per-destination verdict, drawn under the lock.
  enum class Verdict { kPass, kDrop, kQueued };

  /// Decide for one destination; on kQueued the datagram (payload shared between the
  /// destinations of one call) is in the queue. `payload` is created on first need.
  Verdict decide(std::uint64_t channel, frtps::SenderResource* low, const frtps::Locator_t& destination,
                 const frtps::octet* data, std::uint32_t size, std::shared_ptr<std::vector<frtps::octet>>& payload,
                 Clock::time_point now, Clock::duration timeout_budget) {
    if (!config_.applies_to(ipv4_of(destination), destination.port)) return Verdict::kPass;
    std::unique_lock<std::mutex> lock(mutex_);
    if (config_.loss > 0.0 && unit_(rng_) < config_.loss) {
      ++counters_->dropped_loss;
      return Verdict::kDrop;
    }
    const Clock::duration delay = draw_delay();
    Clock::time_point due = now + delay;
    auto previous_due = last_due_.end();
    if (!config_.reorder) {
      previous_due = last_due_.find(destination);
      if (previous_due != last_due_.end()) due = std::max(due, previous_due->second);
    }
    // The FIFO table is updated only for datagrams that leave (a dropped one must not hold
    // back the next).
    const auto remember_due = [&] {
      if (config_.reorder) return;
      if (previous_due != last_due_.end()) previous_due->second = due;
      else last_due_.emplace(destination, due);
    };
    if (due == now) {
      remember_due();
      return Verdict::kPass;
    }
    if (stopping_) {
      ++counters_->dropped_shutdown;
      return Verdict::kDrop;
    }
    if (heap_.size() + 1 > config_.limit_datagrams || queued_bytes_ + size > config_.limit_bytes) {
      const std::uint64_t n = ++counters_->dropped_overflow;
      lock.unlock();
      if (log_ && is_power_of_two(n)) {
        log_("netem: delay queue full (limit " + std::to_string(config_.limit_datagrams) + " datagrams / " +
             std::to_string(config_.limit_bytes) + " bytes): " + std::to_string(n) + " datagrams dropped so far");
      }
      return Verdict::kDrop;
    }
    if (!payload) payload = std::make_shared<std::vector<frtps::octet>>(data, data + size);
    const std::uint64_t sequence = next_sequence_++;
    heap_.push_back(Entry{due, sequence, channel, low, payload, destination, timeout_budget});
    std::push_heap(heap_.begin(), heap_.end(), Later{});
    queued_bytes_ += size;
    remember_due();
    ++counters_->delayed;
    // Wake the queue thread only if its next deadline moved earlier.
    const bool new_earliest = heap_.front().sequence == sequence;
    lock.unlock();
    if (new_earliest) wake_.notify_one();
    return Verdict::kQueued;
  }

 private:
  struct Entry {
    Clock::time_point due;
    std::uint64_t sequence;  ///< arrival order: equal due times keep FIFO
    std::uint64_t channel;
    frtps::SenderResource* low;
    std::shared_ptr<std::vector<frtps::octet>> payload;
    frtps::Locator_t destination;
    Clock::duration timeout_budget;
  };
  /// Heap comparator: the top is the earliest due (then the earliest arrival).
  struct Later {
    bool operator()(const Entry& a, const Entry& b) const {
      return a.due != b.due ? a.due > b.due : a.sequence > b.sequence;
    }
  };

  Clock::duration draw_delay() {
    double jitter_ns = 0.0;
    if (config_.jitter.count() > 0) {
      const double scale = static_cast<double>(config_.jitter.count());
      jitter_ns = config_.distribution == JitterDistribution::kUniform ? uniform_jitter_(rng_) * scale
                                                                        : normal_jitter_(rng_) * scale;
    }
    const double total_ns = std::max(0.0, static_cast<double>(config_.delay.count()) + jitter_ns);
    return std::chrono::duration_cast<Clock::duration>(
        std::chrono::nanoseconds(static_cast<std::int64_t>(total_ns + 0.5)));
  }

  void run() {
#ifdef __linux__
    // The default 50 us timer slack would be added to every due time; 1 ns asks for the
    // hrtimer's own precision (what is left is the scheduler's wake-up latency).
    ::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
#endif
    std::unique_lock<std::mutex> lock(mutex_);
    Clock::time_point requested_wake{};
    bool timed_wait = false;  // the last wait was a timed one that may have expired
    while (!stopping_) {
      if (heap_.empty()) {
        timed_wait = false;
        wake_.wait(lock);
        continue;
      }
      const Clock::time_point due = heap_.front().due;
      const Clock::time_point now = Clock::now();
      if (timed_wait && now >= requested_wake) learn_wake_latency(now - requested_wake);
      timed_wait = false;
      const Clock::time_point wake_at = due - wake_lead_;
      if (now < wake_at) {
        requested_wake = wake_at;
        timed_wait = true;
        wake_.wait_until(lock, wake_at);
        continue;
      }
      std::pop_heap(heap_.begin(), heap_.end(), Later{});
      Entry entry = std::move(heap_.back());
      heap_.pop_back();
      queued_bytes_ -= entry.payload->size();
      in_flight_channel_ = entry.channel;
      lock.unlock();

      const Clock::time_point sent_at = Clock::now();
      const auto error = std::chrono::duration_cast<std::chrono::nanoseconds>(sent_at - entry.due).count();
      counters_->timing_error_ns_sum += error;
      std::uint64_t previous = counters_->late_ns_max.load();
      while (error > 0 && static_cast<std::uint64_t>(error) > previous &&
             !counters_->late_ns_max.compare_exchange_weak(previous, static_cast<std::uint64_t>(error))) {
      }
      LocatorSpanIterator begin(&entry.destination);
      LocatorSpanIterator end(&entry.destination + 1);
      const bool ok = entry.low->send(entry.payload->data(), static_cast<std::uint32_t>(entry.payload->size()),
                                      &begin, &end, sent_at + entry.timeout_budget);
      if (ok) ++counters_->sent_delayed;
      else ++counters_->send_failures;
      entry.payload.reset();

      lock.lock();
      in_flight_channel_ = 0;
      idle_.notify_all();
    }
  }

  /// The thread wakes `wake_lead_` before a due time: an EWMA (gain 1/8) of how late its
  /// timed waits return, each sample capped at kMaxWakeLead so one preemption spike cannot
  /// make it send early by much. On average datagrams then leave at their due time.
  void learn_wake_latency(Clock::duration latency) {
    const Clock::duration sample = std::min<Clock::duration>(latency, kMaxWakeLead);
    wake_lead_ += (sample - wake_lead_) / 8;
  }
  static constexpr Clock::duration kMaxWakeLead = std::chrono::microseconds(500);

  const NetemConfig config_;
  const std::shared_ptr<NetemCounters> counters_;
  const NetemLog log_;

  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::vector<Entry> heap_;
  std::size_t queued_bytes_ = 0;
  std::uint64_t next_sequence_ = 0;
  std::uint64_t in_flight_channel_ = 0;
  Clock::duration wake_lead_{0};  ///< queue thread only
  bool stopping_ = false;
  std::map<frtps::Locator_t, Clock::time_point> last_due_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_jitter_;
  std::normal_distribution<double> normal_jitter_;
  std::uniform_real_distribution<double> unit_;
  std::atomic<std::uint64_t> next_channel_{0};
  std::thread worker_;
};

namespace {

/// Fast DDS's view of one UDP channel: forwards to the UDP sender resource through the
/// decorator, and on close drops what the delay queue still holds for it.
class NetemSenderResource : public frtps::SenderResource {
 public:
  NetemSenderResource(NetemTransport& transport, std::unique_ptr<frtps::SenderResource> low,
                      std::shared_ptr<DelayLine> line, bool shapes_unicast)
      : frtps::SenderResource(transport.kind()),
        low_(std::move(low)),
        line_(std::move(line)),
        channel_(line_->new_channel()),
        shapes_unicast_(shapes_unicast) {
    clean_up = [this]() {
      line_->retire(channel_);
      low_.reset();
    };
    send_lambda_ = [this, &transport](const frtps::octet* data, std::uint32_t size, frtps::LocatorsIterator* begin,
                                      frtps::LocatorsIterator* end, const Clock::time_point& timeout) -> bool {
      return low_ ? transport.send_on_channel(channel_, shapes_unicast_, low_.get(), data, size, begin, end, timeout)
                  : false;
    };
  }

  ~NetemSenderResource() override {
    if (clean_up) clean_up();
  }

  void add_locators_to_list(frtps::LocatorList_t& locators) const override {
    if (low_) low_->add_locators_to_list(locators);
  }

 private:
  std::unique_ptr<frtps::SenderResource> low_;
  std::shared_ptr<DelayLine> line_;
  std::uint64_t channel_;
  bool shapes_unicast_;
};

}  // namespace

NetemTransportDescriptor::NetemTransportDescriptor(std::shared_ptr<rtps::UDPv4TransportDescriptor> low_level,
                                                   NetemConfig netem_config, NetemLog netem_log)
    : rtps::ChainingTransportDescriptor(std::move(low_level)),
      config(std::move(netem_config)),
      log(std::move(netem_log)) {}

rtps::TransportInterface* NetemTransportDescriptor::create_transport() const { return new NetemTransport(*this); }

NetemTransport::NetemTransport(const NetemTransportDescriptor& descriptor)
    : rtps::ChainingTransport(descriptor),
      descriptor_(descriptor),
      line_(std::make_shared<DelayLine>(descriptor.config, descriptor.counters, descriptor.log)) {
  // The descriptor's constructor only takes UDPv4; a null here means a caller swapped the
  // low-level descriptor afterwards: then treat it as whitelisted (shape every socket).
  const auto* udp = dynamic_cast<const rtps::UDPv4TransportDescriptor*>(descriptor.low_level_descriptor.get());
  low_has_whitelist_ = udp == nullptr || !udp->interfaceWhiteList.empty();
}

NetemTransport::~NetemTransport() {
  line_->stop();
  if (descriptor_.log) {
    const NetemCounters& c = *descriptor_.counters;
    descriptor_.log("netem: closed; passed=" + std::to_string(c.passed.load()) +
                    " delayed=" + std::to_string(c.delayed.load()) +
                    " sent_delayed=" + std::to_string(c.sent_delayed.load()) +
                    " dropped_loss=" + std::to_string(c.dropped_loss.load()) +
                    " dropped_overflow=" + std::to_string(c.dropped_overflow.load()) +
                    " dropped_shutdown=" + std::to_string(c.dropped_shutdown.load()) +
                    " send_failures=" + std::to_string(c.send_failures.load()) +
                    " timing_error_mean_us=" +
                    std::to_string(c.sent_delayed.load() + c.send_failures.load() == 0
                                       ? 0
                                       : c.timing_error_ns_sum.load() / 1000 /
                                             static_cast<std::int64_t>(c.sent_delayed.load() + c.send_failures.load())) +
                    " late_max_us=" + std::to_string(c.late_ns_max.load() / 1000));
  }
}

bool NetemTransport::init(const eprosima::fastrtps::rtps::PropertyPolicy* properties) {
  if (!low_level_transport_->init(properties)) return false;
  if (descriptor_.config.shapes_traffic()) line_->start();
  if (descriptor_.log) descriptor_.log("netem: latency injection on UDPv4 sends: " + describe(descriptor_.config));
  return true;
}

bool NetemTransport::OpenOutputChannel(rtps::SendResourceList& sender_resource_list,
                                       const frtps::Locator_t& locator) {
  const std::size_t original_size = sender_resource_list.size();
  const bool opened = low_level_transport_->OpenOutputChannel(sender_resource_list, locator);
  if (opened) {
    for (std::size_t i = original_size; i < sender_resource_list.size(); ++i) {
      // Mirror of UDPv4's own rule (UDPTransportInterface::OpenOutputChannel/send in 2.9): with
      // no interface whitelist, the first socket it opens sends unicast and multicast, later
      // ones are per-interface multicast-only sockets that ignore unicast destinations; with a
      // whitelist every socket sends both. Shaping unicast only where UDP really sends it keeps
      // the loss draws and the queue free of phantom datagrams.
      const bool shapes_unicast = low_has_whitelist_ || !first_resource_opened_;
      first_resource_opened_ = true;
      std::unique_ptr<frtps::SenderResource> low = std::move(sender_resource_list[i]);
      sender_resource_list[i].reset(new NetemSenderResource(*this, std::move(low), line_, shapes_unicast));
    }
  }
  return opened;
}

bool NetemTransport::send(frtps::SenderResource* low_sender_resource, const frtps::octet* send_buffer,
                          std::uint32_t send_buffer_size, frtps::LocatorsIterator* destination_locators_begin,
                          frtps::LocatorsIterator* destination_locators_end, const Clock::time_point& timeout) {
  // Only reached if Fast DDS routes a send around our wrappers (it does not in 2.9): no
  // channel to retire, so never queue; pass through untouched.
  return low_sender_resource->send(send_buffer, send_buffer_size, destination_locators_begin,
                                   destination_locators_end, timeout);
}

bool NetemTransport::send_on_channel(std::uint64_t channel, bool shapes_unicast,
                                     frtps::SenderResource* low_sender_resource,
                                     const frtps::octet* send_buffer, std::uint32_t send_buffer_size,
                                     frtps::LocatorsIterator* destination_locators_begin,
                                     frtps::LocatorsIterator* destination_locators_end,
                                     const Clock::time_point& timeout) {
  NetemCounters& counters = *descriptor_.counters;
  // Collect the destinations that go out now (Fast DDS hands every sender resource its own
  // copy of the iterators, so walking them here is allowed). One send call has a handful of destinations;
  // the scratch vector keeps its capacity per thread (no allocation in steady state).
  thread_local std::vector<frtps::Locator_t> now_destinations;
  now_destinations.clear();
  const bool shaping = descriptor_.config.shapes_traffic();
  const Clock::time_point now = Clock::now();
  const Clock::duration budget = std::max(Clock::duration::zero(), timeout - now);
  std::shared_ptr<std::vector<frtps::octet>> payload;
  for (auto& it = *destination_locators_begin; it != *destination_locators_end; ++it) {
    const frtps::Locator_t& destination = *it;
    const bool shaped = shaping && (shapes_unicast || is_ipv4_multicast(destination));
    const auto verdict = shaped ? line_->decide(channel, low_sender_resource, destination, send_buffer,
                                                send_buffer_size, payload, now, budget)
                                : DelayLine::Verdict::kPass;
    switch (verdict) {
      case DelayLine::Verdict::kPass:
        now_destinations.push_back(destination);
        break;
      case DelayLine::Verdict::kDrop:
      case DelayLine::Verdict::kQueued:
        break;
    }
  }
  if (now_destinations.empty()) return true;
  counters.passed += now_destinations.size();
  LocatorSpanIterator begin(now_destinations.data());
  LocatorSpanIterator end(now_destinations.data() + now_destinations.size());
  return low_sender_resource->send(send_buffer, send_buffer_size, &begin, &end, timeout);
}

void NetemTransport::receive(rtps::TransportReceiverInterface* next_receiver, const frtps::octet* receive_buffer,
                             std::uint32_t receive_buffer_size, const frtps::Locator_t& local_locator,
                             const frtps::Locator_t& remote_locator) {
  next_receiver->OnDataReceived(receive_buffer, receive_buffer_size, local_locator, remote_locator);
}

}  // namespace skyarm::netem
