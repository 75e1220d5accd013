#include "components/monitor/node.h"

#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <optional>
#include <string_view>

#include <spdlog/spdlog.h>

#include "common/config/duration.h"
#include "common/config/yaml_reader.h"
#include "common/convert/convert.h"
#include "common/runtime/clock.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/contract_filter.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"
#include "common/supervision/owner_follow.h"

namespace skyarm::components {

namespace dds = eprosima::fastdds::dds;
using runtime::ClockMode;
using runtime::Topic;

// common/monitor names the topics itself (it has no DDS): they must be the runtime's.
static_assert(std::string_view(monitor::kStateTopic) == Topic<msg::PlantState>::kName);
static_assert(std::string_view(monitor::kTruthTopic) == Topic<msg::PlantTruth>::kName);
static_assert(std::string_view(monitor::kEstimateTopic) == Topic<msg::DisturbanceEstimate>::kName);
static_assert(std::string_view(monitor::kReferenceTopic) == Topic<msg::ReferenceSegment>::kName);
static_assert(std::string_view(monitor::kCommandTopic) == Topic<msg::ControlCommand>::kName);
static_assert(monitor::kNoInput == msg::kNoInput);
static_assert(static_cast<int>(monitor::AlarmKind::kCleared) == msg::ALARM_CLEARED);
static_assert(static_cast<int>(monitor::AlarmKind::kConfigMismatch) == msg::ALARM_CONFIG_MISMATCH);
static_assert(static_cast<int>(monitor::Cause::kOther) == msg::CAUSE_OTHER);
static_assert(static_cast<int>(monitor::Cause::kNotStarted) == msg::CAUSE_NOT_STARTED);

MonitorNodeConfig MonitorNodeConfig::load(const std::string& path) {
  MonitorNodeConfig c;
  c.checks = monitor::MonitorConfig::load(path);  // section `monitor`, strictly
  config::YamlReader r(path);
  (void)r.section("monitor");  // read above
  auto n = r.section("node");
  n.string("source_id", &c.source_id);
  n.finish();
  r.finish();
  if (c.source_id.empty()) throw config::ConfigError(path, "node.source_id", "must not be empty");
  return c;
}

namespace {

/// The console prints at most one line per topic per interval (docs/monitor.md).
constexpr std::chrono::nanoseconds kConsoleLineInterval = std::chrono::seconds(1);

/// How a QueueReader's samples reach the loop.
enum class Delivery {
  /// The loop take()s what the reader's history holds, each sample stamped with the time Fast
  /// DDS received it (SampleInfo::reception_timestamp, CLOCK_REALTIME like wall_ns). Fast DDS's
  /// receive thread only stores it: the cheapest for the 1 kHz topics. The profile's history
  /// holds what arrives between two passes of the loop (KEEP_ALL bounded: what does not fit is
  /// rejected and counted, never silently replaced).
  kTakeInLoop,
  /// The listener copies every sample into a queue as it arrives: for a KEEP_LAST 1 history
  /// (the EXCLUSIVE command reader, upstream #5182), where the next sample would replace one
  /// the loop has not taken yet.
  kCopyOnArrival,
};

/// A reader that hands every sample, with its arrival time on this host's wall clock, and every
/// deadline-miss count to the loop.
template <class T>
class QueueReader {
 public:
  struct Item {
    T sample;
    std::int64_t receive_ns = 0;
  };
  static constexpr std::size_t kMaxQueue = 20000;  // kCopyOnArrival: ~20 s of 1 kHz if the loop stalled

  /// Called for every valid sample, before it is queued (on the thread that takes it): false
  /// drops it (counted as received, never queued).
  using Keep = std::function<bool(const T&)>;

  QueueReader(runtime::Participant& participant, const std::string& profile, runtime::Waker* waker,
              Delivery delivery = Delivery::kTakeInLoop, Keep keep = nullptr,
              const runtime::ReaderFilter& filter = {})
      : participant_(participant), profile_(profile), delivery_(delivery), keep_(std::move(keep)),
        listener_(this, waker) {
    reader_ = runtime::detail::create_reader(participant_, Topic<T>::kName,
                                             dds::TypeSupport(new typename Topic<T>::PubSubType()), profile_,
                                             &listener_, filter);
  }
  ~QueueReader() { runtime::detail::delete_reader(participant_, reader_); }
  QueueReader(const QueueReader&) = delete;
  QueueReader& operator=(const QueueReader&) = delete;

  /// Hands what arrived to the loop: the first `*count` items of `out` after the call (its
  /// other items are spare). Returns the misses since last time. Items are reused, assigned
  /// over, never freed: once warm, no sample costs an allocation.
  std::uint64_t drain(std::vector<Item>* out, std::size_t* count) {
    if (delivery_ == Delivery::kTakeInLoop) *count = take(out);
    std::lock_guard<std::mutex> lock(mutex_);
    if (delivery_ == Delivery::kCopyOnArrival) {
      out->swap(queue_);  // the two vectors trade places
      *count = queued_;
      queued_ = 0;
    }
    const std::uint64_t m = missed_;
    missed_ = 0;
    return m;
  }
  const char* topic_name() const { return Topic<T>::kName; }
  const runtime::ReaderCounters& counters() const { return counters_; }
  /// Samples that arrived but never reached the loop: a full queue or history.
  std::uint64_t dropped() const { return dropped_.load(); }

 private:
  std::size_t take(std::vector<Item>* out) {
    std::size_t n = 0;
    std::uint64_t taken = 0;
    dds::SampleInfo info;
    for (;;) {
      if (n == out->size()) out->emplace_back();
      Item& item = (*out)[n];
      if (reader_->take_next_sample(&item.sample, &info) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        break;
      }
      if (!info.valid_data) continue;
      ++taken;
      if (keep_ && !keep_(item.sample)) continue;
      const auto& rx = info.reception_timestamp;
      item.receive_ns = static_cast<std::int64_t>(rx.seconds()) * 1'000'000'000 + rx.nanosec();
      ++n;
    }
    counters_.received += taken;
    return n;
  }

  class Listener : public dds::DataReaderListener {
   public:
    Listener(QueueReader* owner, runtime::Waker* waker) : owner_(owner), waker_(waker) {}
    void on_data_available(dds::DataReader* r) override {
      if (owner_->delivery_ != Delivery::kCopyOnArrival) return;  // the loop takes it
      dds::SampleInfo info;
      std::uint64_t taken = 0;
      while (r->take_next_sample(&scratch_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ++taken;
        if (owner_->keep_ && !owner_->keep_(scratch_)) continue;
        // Stamped under the queue's lock: a sample the loop's drain did not find was stamped
        // after that drain began, so after the loop's `now` (its silence rule stays consistent
        // with the receive times, whatever this thread's scheduling).
        std::lock_guard<std::mutex> lock(owner_->mutex_);
        const std::int64_t now = runtime::wall_ns();
        auto& q = owner_->queue_;
        std::size_t& n = owner_->queued_;
        if (n >= kMaxQueue) {
          ++owner_->dropped_;
          continue;
        }
        if (n < q.size()) {
          q[n].sample = scratch_;
          q[n].receive_ns = now;
        } else {
          q.push_back(Item{scratch_, now});
        }
        ++n;
      }
      owner_->counters_.received += taken;
      // No wake-up per sample: the loop drains when its next time rule falls due, at least
      // once per deadline period (next_wait); 5 topics at 1 kHz would wake it 5000 times a
      // second for nothing those rules need.
    }
    void on_requested_deadline_missed(dds::DataReader*, const dds::RequestedDeadlineMissedStatus& s) override {
      {
        std::lock_guard<std::mutex> lock(owner_->mutex_);
        owner_->missed_ += static_cast<std::uint64_t>(s.total_count_change);
      }
      owner_->counters_.deadline_missed += static_cast<std::uint64_t>(s.total_count_change);
      if (waker_) waker_->notify();
    }
    void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
      runtime::detail::on_reader_matched(&owner_->counters_, s);
      if (waker_) waker_->notify();
    }
    void on_liveliness_changed(dds::DataReader*, const dds::LivelinessChangedStatus& s) override {
      runtime::detail::on_reader_liveliness(&owner_->counters_, s);
    }
    void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& s) override {
      owner_->counters_.samples_lost += static_cast<std::uint64_t>(s.total_count_change);
    }
    void on_sample_rejected(dds::DataReader*, const dds::SampleRejectedStatus& s) override {
      owner_->dropped_ += static_cast<std::uint64_t>(s.total_count_change);  // the history was full
    }
    void on_requested_incompatible_qos(dds::DataReader*, const dds::RequestedIncompatibleQosStatus& s) override {
      owner_->counters_.incompatible_qos += static_cast<std::uint64_t>(s.total_count_change);
      owner_->counters_.last_incompatible_policy = s.last_policy_id;
      if (waker_) waker_->notify();
    }

   private:
    QueueReader* owner_;
    runtime::Waker* waker_;
    T scratch_;  // listener thread only
  };

  runtime::Participant& participant_;
  std::string profile_;
  Delivery delivery_;
  Keep keep_;  // the thread that takes: the loop's, or the listener's
  runtime::ReaderCounters counters_;
  std::mutex mutex_;
  std::vector<Item> queue_;  // kCopyOnArrival: the first queued_ items are the queue, the rest spare
  std::size_t queued_ = 0;
  std::uint64_t missed_ = 0;
  std::atomic<std::uint64_t> dropped_{0};
  Listener listener_;
  dds::DataReader* reader_ = nullptr;
};

template <class H>
monitor::Meta meta_of(const H& h, std::int64_t receive_ns) {
  monitor::Meta m;
  m.seq = h.seq();
  m.epoch = h.epoch();
  m.sim_time = h.sim_time();
  m.publish_ns = h.publish_time_ns();
  m.receive_ns = receive_ns;
  m.source_id = h.source_id().to_string();
  m.state_seq = h.state_seq();
  return m;
}

/// The monitor's status reader asks each controller for contract changes only, and a refresh
/// every this many statuses (runtime::ReaderFilter::contract_changes): 20 a second of a 1 kHz
/// controller instead of 1000, and a lost change repaired 50 ms later (docs/monitor.md).
constexpr std::uint32_t kContractRefresh = 50;

msg::AlarmKind to_msg(monitor::AlarmKind k) { return static_cast<msg::AlarmKind>(static_cast<int>(k)); }
/// The alarm topic's cause enum has no host/network split: both travel as CAUSE_LATENCY, and
/// the alarm's detail names which (docs/monitor.md).
msg::AlarmCause to_msg(monitor::Cause c) {
  if (c == monitor::Cause::kHostTiming || c == monitor::Cause::kNetwork) return msg::CAUSE_LATENCY;
  return static_cast<msg::AlarmCause>(static_cast<int>(c));
}

}  // namespace

struct MonitorNode::Impl {
  MonitorNodeConfig cfg;
  runtime::CommonOptions common;
  ClockMode mode;
  bool lockstep;
  monitor::Monitor mon;

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  runtime::Participant participant;
  runtime::ConfigAnnouncement config_announcement;  // first: see config_consensus.h
  QueueReader<msg::EffectiveConfig> config_reader;
  QueueReader<msg::PlantState> state_reader;
  QueueReader<msg::PlantTruth> truth_reader;
  QueueReader<msg::DisturbanceEstimate> estimate_reader;
  QueueReader<msg::ReferenceSegment> reference_reader;
  /// EXCLUSIVE like the plant's, without its DEADLINE: re-created to follow the plant's owner
  /// (supervision::OwnerFollow, docs/monitor.md "The command reader").
  std::unique_ptr<QueueReader<msg::ControlCommand>> command_reader;
  supervision::OwnerFollow owner_follow;
  std::uint64_t command_dropped_before = 0;  // dropped by the readers re-created since
  QueueReader<msg::ObserverStatus> observer_status_reader;
  QueueReader<msg::ControllerStatus> controller_status_reader;
  /// Created once the startup wait holds (run()): the plant waits for its recorders' and its
  /// monitor's status readers before it closes the loop, so it cannot start before this
  /// monitor has matched a writer of every required topic (docs/monitor.md, "A recording from
  /// step 0"; a secured pair whose handshake stalled is re-created, docs/security.md).
  std::optional<QueueReader<msg::PlantStatus>> plant_status_reader;
  QueueReader<msg::SimControl> control_reader;
  runtime::Writer<msg::MonitorAlarm> alarm_writer;

  msg::MonitorAlarm alarm_msg;
  std::uint32_t epoch = 0;
  std::uint64_t published = 0, publish_failed = 0;
  bool shutdown_seen = false;

  static monitor::MonitorConfig checks_for(monitor::MonitorConfig c, bool lockstep) {
    if (lockstep) c.check_deadlines = false;  // a lockstep step has no wall-clock period
    return c;
  }

  static std::string periodic_profile(ClockMode m) {
    return m == ClockMode::kLockstep ? "lockstep_reader" : "monitor_periodic_reader";
  }

  Impl(const MonitorNodeConfig& c, const sim::Scenario& scenario, const runtime::CommonOptions& o)
      : cfg(c), common(o), mode(o.clock_mode()), lockstep(mode == ClockMode::kLockstep),
        mon(checks_for(c.checks, lockstep), runtime::wall_ns()), participant(o.participant(cfg.source_id)),
        config_announcement(participant, mode, cfg.source_id,
                            config::EffectiveConfig::of(scenario, runtime::to_string(mode))),
        config_reader(participant, Topic<msg::EffectiveConfig>::reader_profile(mode), &waker),
        state_reader(participant, periodic_profile(mode), &waker),
        truth_reader(participant, periodic_profile(mode), &waker),
        estimate_reader(participant, periodic_profile(mode), &waker),
        reference_reader(participant, Topic<msg::ReferenceSegment>::reader_profile(mode), &waker),
        command_reader(make_command_reader()),
        owner_follow(config::from_seconds(c.checks.deadline_period_s).count()),
        observer_status_reader(participant, Topic<msg::ObserverStatus>::reader_profile(mode), &waker),
        // Realtime: the controllers send it the contract's changes only (contract_filter.h); it
        // still drops the refreshes that repeat what it knows. Lockstep reads every status:
        // nothing is lost there to repair, and CPU is not what a lockstep run measures.
        controller_status_reader(participant, periodic_profile(mode), &waker, Delivery::kTakeInLoop,
                                 runtime::ContractChanges(),
                                 lockstep ? runtime::ReaderFilter{}
                                          : runtime::ReaderFilter::contract_changes(kContractRefresh)),
        control_reader(participant, Topic<msg::SimControl>::reader_profile(mode), &waker),
        alarm_writer(participant, mode) {}

  std::unique_ptr<QueueReader<msg::ControlCommand>> make_command_reader() {
    return std::make_unique<QueueReader<msg::ControlCommand>>(
        participant, lockstep ? "lockstep_recorder_command_reader" : "monitor_command_reader", &waker,
        Delivery::kCopyOnArrival);
  }

  /// Realtime: the plant applies another controller's commands while this reader's owner is
  /// silent (a killed owner keeps a reader without a DEADLINE until its lease ends). The new
  /// reader exists before the old one is deleted, and what the old one still holds is fed.
  void follow_the_plants_owner(std::int64_t now) {
    if (lockstep || !owner_follow.reopen_due(now)) return;
    owner_follow.reopened(now);
    std::unique_ptr<QueueReader<msg::ControlCommand>> fresh;
    try {
      fresh = make_command_reader();
    } catch (const std::exception& e) {
      spdlog::error("cannot re-create the command reader (the old one stays, retried later): {}", e.what());
      return;
    }
    spdlog::info("command reader re-created to follow the plant's owner '{}' (its owner '{}' silent for over {:.1f} ms)",
                 owner_follow.plant_owner(), owner_follow.owner(), cfg.checks.deadline_period_s * 1e3);
    drain_commands();
    command_dropped_before += command_reader->dropped();
    command_reader = std::move(fresh);
  }

  template <class T, class F>
  void drain(QueueReader<T>& reader, std::vector<typename QueueReader<T>::Item>& buf, F&& feed) {
    // Misses first: they happened during a silence that the queued samples (if any) ended.
    std::size_t count = 0;
    const std::uint64_t missed = reader.drain(&buf, &count);
    if (missed) mon.record_deadline_missed(reader.topic_name(), missed);  // a hint: misses come from gaps
    for (std::size_t i = 0; i < count; ++i) feed(buf[i].sample, buf[i].receive_ns);
  }

  // Per-topic scratch vectors (reused: no allocation once warm).
  std::vector<QueueReader<msg::EffectiveConfig>::Item> config_buf;
  std::vector<QueueReader<msg::PlantState>::Item> state_buf;
  std::vector<QueueReader<msg::PlantTruth>::Item> truth_buf;
  std::vector<QueueReader<msg::DisturbanceEstimate>::Item> estimate_buf;
  std::vector<QueueReader<msg::ReferenceSegment>::Item> reference_buf;
  std::vector<QueueReader<msg::ControlCommand>::Item> command_buf;
  std::vector<QueueReader<msg::ObserverStatus>::Item> observer_status_buf;
  std::vector<QueueReader<msg::ControllerStatus>::Item> controller_status_buf;
  std::vector<QueueReader<msg::PlantStatus>::Item> plant_status_buf;
  std::vector<QueueReader<msg::SimControl>::Item> control_buf;

  void drain_commands() {
    drain(*command_reader, command_buf, [&](const msg::ControlCommand& m, std::int64_t rx) {
      monitor::CommandSample s;
      s.meta = meta_of(m.header(), rx);
      s.controller_id = m.controller_id().to_string();
      owner_follow.on_command(s.controller_id, rx);
      mon.on_command(s);
    });
  }

  /// Feeds everything queued, contracts first, then in the loop's data-flow order.
  void pump() {
    drain(config_reader, config_buf, [&](const msg::EffectiveConfig& m, std::int64_t rx) {
      monitor::ConfigSample c;
      c.meta = meta_of(m.header(), rx);
      c.fingerprint = m.fingerprint();
      try {
        if (m.entries().size() != 0) c.entries = runtime::from_msg(m);
      } catch (const std::invalid_argument& e) {
        spdlog::error("configuration from '{}' rejected: {}", c.meta.source_id, e.what());
        return;
      }
      mon.on_config(c);
    });
    drain(controller_status_reader, controller_status_buf, [&](const msg::ControllerStatus& m, std::int64_t rx) {
      monitor::ControllerContract c;
      c.meta = meta_of(m.header(), rx);
      c.controller_id = m.controller_id().to_string();
      c.law = m.law().to_string();
      c.active = m.active();
      c.tc2 = m.tc2();
      c.tc3 = m.tc3();
      c.t0 = m.t0();
      mon.on_controller_contract(c);
    });
    drain(observer_status_reader, observer_status_buf, [&](const msg::ObserverStatus& m, std::int64_t rx) {
      monitor::ObserverContract c;
      c.meta = meta_of(m.header(), rx);
      c.tc1 = m.tc1();
      c.t0 = m.t0();
      c.sigma = m.sigma();
      mon.on_observer_contract(c);
    });
    if (plant_status_reader) drain(*plant_status_reader, plant_status_buf, [&](const msg::PlantStatus& m, std::int64_t rx) {
      monitor::PlantLoopReport r;
      r.meta = meta_of(m.header(), rx);
      r.p50 = m.loop_latency_p50();
      r.p99 = m.loop_latency_p99();
      r.max = m.loop_latency_max();
      mon.on_plant_loop(r);
    });
    drain(reference_reader, reference_buf, [&](const msg::ReferenceSegment& m, std::int64_t rx) {
      monitor::ReferenceSample s;
      s.meta = meta_of(m.header(), rx);
      std::string error;
      if (!convert::from_msg(m, &s.segment, &error)) {
        spdlog::error("reference segment from '{}' rejected: {}", s.meta.source_id, error);
        return;
      }
      mon.on_reference(s);
    });
    drain(truth_reader, truth_buf, [&](const msg::PlantTruth& m, std::int64_t rx) {
      monitor::TruthSample s;
      s.meta = meta_of(m.header(), rx);
      s.delta = m.delta();
      mon.on_truth(s);
    });
    drain(state_reader, state_buf, [&](const msg::PlantState& m, std::int64_t rx) {
      monitor::StateSample s;
      s.meta = meta_of(m.header(), rx);
      s.eta = m.eta();
      s.saturated = m.saturated();
      s.applied_command_seq = m.applied_command_seq();
      s.applied_command_age = m.applied_command_age();
      owner_follow.on_state(m.applied_controller().c_str(), m.applied_command_seq(), rx);
      epoch = std::max(epoch, s.meta.epoch);
      mon.on_state(s);
    });
    drain(estimate_reader, estimate_buf, [&](const msg::DisturbanceEstimate& m, std::int64_t rx) {
      monitor::EstimateSample s;
      s.meta = meta_of(m.header(), rx);
      s.delta_hat = m.delta_hat();
      s.s = m.s();
      mon.on_estimate(s);
    });
    drain_commands();
    drain(control_reader, control_buf, [&](const msg::SimControl& m, std::int64_t) {
      if (m.command() == msg::SIM_SHUTDOWN && !shutdown_seen) {
        shutdown_seen = true;
        spdlog::info("shutdown requested by '{}'", m.header().source_id().to_string());
      }
    });
  }

  /// Console aggregation of the topic alarms: at most one line per topic per second.
  struct ConsoleTopic {
    std::int64_t last_line_ns = 0;
    std::uint64_t alarms = 0, cleared = 0;
    std::uint64_t misses_at_last_line = 0, host_at_last_line = 0, network_at_last_line = 0;
    std::string latest;
  };
  std::map<std::string, ConsoleTopic> console;
  bool quiet = false;  ///< only promise verdicts on the console

  void console_line(const std::string& topic, ConsoleTopic& c, std::int64_t now) {
    const std::uint64_t misses = mon.deadline_misses(topic);
    const std::uint64_t host = mon.deadline_misses(topic, monitor::Cause::kHostTiming);
    const std::uint64_t network = mon.deadline_misses(topic, monitor::Cause::kNetwork);
    if (c.alarms + c.cleared > 0 && !quiet) {
      const double span = c.last_line_ns ? runtime::to_seconds(now - c.last_line_ns) : 0.0;
      spdlog::warn("ALARM {}: {} new, {} cleared; {} deadline miss(es) (host_timing {}, network {}){}; latest: {}", topic,
                   c.alarms, c.cleared, misses - c.misses_at_last_line, host - c.host_at_last_line,
                   network - c.network_at_last_line,
                   span > 0 ? fmt::format(" in the last {:.1f} s", span) : std::string(), c.latest);
    }
    c.alarms = c.cleared = 0;
    c.misses_at_last_line = misses;
    c.host_at_last_line = host;
    c.network_at_last_line = network;
    c.last_line_ns = now;
  }

  void flush_console(std::int64_t now, bool all) {
    for (auto& [topic, c] : console) {
      if (c.alarms + c.cleared == 0) continue;
      if (all || now - c.last_line_ns >= kConsoleLineInterval.count()) console_line(topic, c, now);
    }
  }

  void publish_alarms() {
    const std::int64_t now = runtime::wall_ns();
    for (const monitor::Alarm& a : mon.take_new_alarms()) {
      if (a.kind == monitor::AlarmKind::kConfigMismatch) {
        // The loop runs on contracts that do not agree: always on the console, at once.
        spdlog::error("CONFIGURATION MISMATCH #{}: {}", a.alarm_id, a.detail);
      } else if (a.kind == monitor::AlarmKind::kPromiseBroken) {
        // A verdict: always on the console, at once.
        spdlog::warn("PROMISE BROKEN {} #{} cause={} value={:.6g} bound={:.6g} t={:.3f} s: {}", a.subject, a.alarm_id,
                     monitor::to_string(a.cause), a.value, a.bound, a.t_check, a.detail);
      } else {
        ConsoleTopic& c = console[a.subject];
        (a.kind == monitor::AlarmKind::kCleared ? c.cleared : c.alarms) += 1;
        c.latest = std::string(monitor::to_string(a.kind)) + " #" + std::to_string(a.alarm_id) + ": " + a.detail;
        if (now - c.last_line_ns >= kConsoleLineInterval.count()) console_line(a.subject, c, now);
      }
      auto& h = alarm_msg.header();
      h.seq(published + publish_failed);
      h.epoch(epoch);
      h.sim_time(a.t_check);
      h.source_id(cfg.source_id.substr(0, 64));
      h.state_seq(msg::kNoInput);
      h.reference_seq(msg::kNoInput);
      h.estimate_seq(msg::kNoInput);
      h.command_seq(msg::kNoInput);
      alarm_msg.alarm_id(a.alarm_id);
      alarm_msg.kind(to_msg(a.kind));
      alarm_msg.cause(to_msg(a.cause));
      alarm_msg.subject(a.subject.substr(0, 64));
      alarm_msg.writer(a.writer.substr(0, 64));
      alarm_msg.value(a.value);
      alarm_msg.bound(a.bound);
      alarm_msg.t_check(a.t_check);
      alarm_msg.detail(a.detail.substr(0, 256));
      if (alarm_writer.write(alarm_msg)) {
        ++published;
      } else {
        ++publish_failed;
        spdlog::error("could not publish alarm #{} ({})", a.alarm_id, monitor::to_string(a.kind));
      }
    }
  }

  /// Waits, up to the start watchdog's start_timeout_s, for a writer of every required topic.
  /// Nothing of the loop flows meanwhile (the plant waits for this monitor's status reader).
  /// Unmet in time: a warning, and monitoring starts anyway (the watchdog raises
  /// ALARM_START_TIMEOUT for what never comes). A secured start that stalls throws
  /// StartupStalled (the participant is re-created). False: a stop was requested.
  bool wait_for_writers() {
    runtime::StartupWait wait(participant);
    const std::map<std::string, const runtime::ReaderCounters*> readers{
        {monitor::kStateTopic, &state_reader.counters()},     {monitor::kTruthTopic, &truth_reader.counters()},
        {monitor::kEstimateTopic, &estimate_reader.counters()}, {monitor::kReferenceTopic, &reference_reader.counters()},
        {monitor::kCommandTopic, &command_reader->counters()}};
    for (const auto& topic : cfg.checks.required_topics) {
      const runtime::ReaderCounters* c = readers.at(topic);  // MonitorConfig::validate: loop topics only
      wait.require("a writer of " + topic, [c] { return c->matched.load(); });
    }
    try {
      return wait.wait(cfg.checks.start_timeout_s, waker);
    } catch (const runtime::StartupStalled&) {
      throw;
    } catch (const runtime::StartupTimeout& e) {
      spdlog::warn("monitoring without every required writer: {}", e.what());
      return true;
    }
  }

  /// How long the loop may sleep: until the monitor's next time rule falls due (a silence
  /// reaching the next deadline, an alarm to clear, the watchdog), and at most one deadline
  /// period, so what arrived is fed (and a broken promise reported) within that. Not below
  /// 0.2 ms: a due time that did not fire cannot make the loop spin.
  std::chrono::nanoseconds next_wait(std::int64_t now) const {
    const std::int64_t batch = config::from_seconds(cfg.checks.deadline_period_s).count();
    const std::int64_t due = mon.next_due_ns();
    const std::int64_t wait = due > now ? std::min(due - now, batch) : 0;
    return std::chrono::nanoseconds(std::max<std::int64_t>(wait, 200'000));
  }

  int run() {
    quiet = cfg.quiet;
    if (quiet) spdlog::set_level(spdlog::level::warn);
    spdlog::info("monitoring: paper bands from the contracts (fallback observer {:.3g}, tracking {:.3g}); operational "
                 "tolerances observer {:.3g}, tracking {:.3g}; latency budget {:.2f} ms; start timeout {:.1f} s; {} "
                 "mode{}",
                 cfg.checks.observer_band, cfg.checks.tracking_band, cfg.checks.observer_operational_tolerance,
                 cfg.checks.tracking_operational_tolerance, cfg.checks.latency_budget_s * 1e3,
                 cfg.checks.start_timeout_s, runtime::to_string(mode), quiet ? "; console: promise verdicts only" : "");
    if (!wait_for_writers()) return 0;
    plant_status_reader.emplace(participant, Topic<msg::PlantStatus>::reader_profile(mode), &waker);
    while (!runtime::stop_requested() && !shutdown_seen) {
      const auto g = waker.generation();
      // The clock is read before the queues are drained: a sample that arrived before `now`
      // is fed before the silence rule looks at `now`.
      const std::int64_t now = runtime::wall_ns();
      pump();
      follow_the_plants_owner(now);
      mon.tick(now);
      publish_alarms();
      flush_console(runtime::wall_ns(), false);
      if (shutdown_seen) break;
      waker.wait_for_change(g, next_wait(runtime::wall_ns()));
    }
    const std::int64_t end = runtime::wall_ns();
    // Stopped by a signal: what is queued still counts. At SIM_SHUTDOWN the run is over, and
    // what comes after it is not fed (nor by `skyarm recheck`, which stops there too).
    if (!shutdown_seen) pump();
    mon.tick(end);
    mon.finish(end);
    publish_alarms();
    flush_console(end, true);
    for (const auto& p : mon.promises()) {
      spdlog::log(quiet ? spdlog::level::warn : spdlog::level::info,
                  "promise {} ({}): paper band {} (worst after deadline {} vs band {:.3g}), operational {} "
                  "(tolerance {:.3g}), cause {}: {}",
                  p.subject, p.kind, monitor::to_string(p.verdict),
                  p.worst_after_deadline ? fmt::format("{:.4g}", *p.worst_after_deadline) : "-", p.band,
                  monitor::to_string(p.level), p.tolerance, monitor::to_string(p.cause), p.detail);
    }
    spdlog::log(quiet ? spdlog::level::warn : spdlog::level::info,
                "all promises held (paper band): {}; none lost (operational tolerance): {}; configuration "
                "consistent: {}",
                mon.all_held() ? "yes" : "no", mon.none_lost() ? "yes" : "no",
                mon.configuration_consistent() ? "yes" : "no");
    if (!cfg.report_path.empty()) {
      try {
        const std::filesystem::path path(cfg.report_path);
        if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
        std::ofstream out(cfg.report_path);
        out << mon.report(end).dump(2) << "\n";
        if (!out) throw std::runtime_error("write failed");
        spdlog::info("report written to {}", cfg.report_path);
      } catch (const std::exception& e) {
        spdlog::error("cannot write the report {}: {}", cfg.report_path, e.what());
        return 1;
      }
    }
    return 0;
  }
};

MonitorNode::MonitorNode(const MonitorNodeConfig& config, const sim::Scenario& scenario,
                         const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}
MonitorNode::~MonitorNode() = default;
int MonitorNode::run() { return impl_->run(); }

std::string MonitorNode::summary() const {
  const Impl& m = *impl_;
  std::string s = "samples:";
  for (const char* t : {monitor::kStateTopic, monitor::kTruthTopic, monitor::kEstimateTopic, monitor::kReferenceTopic,
                        monitor::kCommandTopic}) {
    s += std::string(" ") + t + " " + std::to_string(m.mon.samples(t)) + " (misses " +
         std::to_string(m.mon.deadline_misses(t)) + ")";
  }
  const auto& lat = m.mon.latency();
  for (const char* link : {"state", "state_to_command"}) {
    const auto& st = lat.at(link);
    s += fmt::format("; {} latency n={} p50={:.3f} ms p99={:.3f} ms max={:.3f} ms", link, st.count(), st.p50() * 1e3,
                     st.p99() * 1e3, st.max() * 1e3);
  }
  s += "; alarms published " + std::to_string(m.published);
  if (m.owner_follow.reopens()) s += "; command reader re-created " + std::to_string(m.owner_follow.reopens());
  std::uint64_t dropped = 0;
  for (std::uint64_t d : {m.state_reader.dropped(), m.truth_reader.dropped(), m.estimate_reader.dropped(),
                          m.reference_reader.dropped(), m.command_dropped_before + m.command_reader->dropped(),
                          m.controller_status_reader.dropped()})
    dropped += d;
  if (dropped) s += "; dropped on arrival (queue or history full) " + std::to_string(dropped);
  return s;
}

}  // namespace skyarm::components
