/// @file
/// `skyarm topic list | echo | hz` (behaviour and QoS rules in topic_commands.h).

#include "tools/skyarm/topic_commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <spdlog/spdlog.h>

#include "common/runtime/app.h"
#include "common/runtime/clock.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/topics.h"
#include "tools/skyarm/message_text.h"

namespace skyarm::tools {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;

std::string known_topics() {
  std::string out;
  for (const auto& t : runtime::kAllTopics) out += std::string(out.empty() ? "" : ", ") + t.name;
  return out;
}

std::string format_ms(double seconds) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f ms", seconds * 1e3);
  return buf;
}

std::string format_duration(double seconds) {
  if (seconds < 0) return "inf";
  if (seconds < 1.0) return format_ms(seconds);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", seconds);
  return buf;
}

const char* reliability_name(dds::ReliabilityQosPolicyKind k) {
  return k == dds::RELIABLE_RELIABILITY_QOS ? "reliable" : "best_effort";
}
const char* durability_name(dds::DurabilityQosPolicyKind k) {
  switch (k) {
    case dds::VOLATILE_DURABILITY_QOS: return "volatile";
    case dds::TRANSIENT_LOCAL_DURABILITY_QOS: return "transient_local";
    case dds::TRANSIENT_DURABILITY_QOS: return "transient";
    case dds::PERSISTENT_DURABILITY_QOS: return "persistent";
  }
  return "unknown";
}

/// The participant of a topic tool. These tools print data on stdout, so the participant's
/// own info lines (security active, transports) are not printed; warnings and errors are.
runtime::ParticipantOptions tool_participant(const runtime::DdsOptions& options, const std::string& name) {
  if (spdlog::get_level() < spdlog::level::warn) spdlog::set_level(spdlog::level::warn);
  return options.participant(name);
}

/// Waits until `participant` has discovered a writer of `topic` or the wait expires. Returns
/// the writers found (empty: none, or a stop was requested).
std::vector<runtime::RemoteEndpoint> wait_for_writers(runtime::Participant& participant, const std::string& topic,
                                           double wait_s) {
  runtime::ScopedWakerAttach attach(&participant.discovery_waker());
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(wait_s > 0 ? wait_s : 1e9));
  while (!runtime::stop_requested()) {
    const auto generation = participant.discovery_waker().generation();
    auto writers = participant.writers_of(topic);
    if (!writers.empty()) return writers;
    if (Clock::now() >= deadline) break;
    participant.discovery_waker().wait_for_change(generation, std::min(deadline, Clock::now() + std::chrono::milliseconds(200)));
  }
  return {};
}

std::string no_writer_message(runtime::Participant& participant, const std::string& topic, double wait_s) {
  std::string seen;
  for (const auto& name : participant.discovered_participants()) seen += (seen.empty() ? "" : ", ") + name;
  return "no writer of " + topic + " discovered on domain " +
         std::to_string(participant.domain_id()) + " within " + format_duration(wait_s) +
         " (participants seen: " + (seen.empty() ? "none" : seen) + ")";
}

/// The tools' reader QoS for topic T given the writers discovered (rules in topic_commands.h).
template <class T>
dds::DataReaderQos tool_reader_qos(const runtime::Participant& participant,
                                   const std::vector<runtime::RemoteEndpoint>& writers) {
  using Tp = runtime::Topic<T>;
  const bool status_like = std::string(Tp::kRealtimeWriter) == runtime::profile::kStatusWriter &&
                           std::string(Tp::kLockstepWriter) == runtime::profile::kStatusWriter;
  dds::DataReaderQos qos =
      participant.reader_qos(status_like ? runtime::profile::kStatusReader : runtime::profile::kRecorderReader);
  const runtime::RemoteEndpoint& w = writers.front();
  qos.ownership().kind = w.ownership;
  const bool all_reliable = std::all_of(writers.begin(), writers.end(), [](const runtime::RemoteEndpoint& e) {
    return e.reliability == dds::RELIABLE_RELIABILITY_QOS;
  });
  if (!status_like || !all_reliable) qos.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
  for (const auto& e : writers) {
    if (e.durability < qos.durability().kind) qos.durability().kind = e.durability;
  }
  qos.deadline().period = eprosima::fastrtps::c_TimeInfinite;
  qos.liveliness().kind = dds::AUTOMATIC_LIVELINESS_QOS;
  qos.liveliness().lease_duration = eprosima::fastrtps::c_TimeInfinite;
  return qos;
}

/// Only wakes the tool's loop; the loop takes the samples.
class WakeListener : public dds::DataReaderListener {
 public:
  explicit WakeListener(runtime::Waker* waker) : waker_(waker) {}
  void on_data_available(dds::DataReader*) override { waker_->notify(); }
  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
    matched_ = s.current_count;
    waker_->notify();
  }
  void on_requested_incompatible_qos(dds::DataReader*,
                                     const dds::RequestedIncompatibleQosStatus& s) override {
    incompatible_ = s.last_policy_id;
    waker_->notify();
  }
  int matched() const { return matched_.load(); }
  std::uint32_t incompatible_policy() const { return incompatible_.load(); }

 private:
  runtime::Waker* waker_;
  std::atomic<int> matched_{0};
  std::atomic<std::uint32_t> incompatible_{0};
};

/// A reader of topic T owned by the tool, torn down before the participant.
template <class T>
class ToolReader {
 public:
  ToolReader(runtime::Participant& participant, const std::vector<runtime::RemoteEndpoint>& writers)
      : participant_(participant), listener_(&waker_) {
    using Tp = runtime::Topic<T>;
    for (const auto& w : writers) {
      if (w.type != Tp::kTypeName) {
        throw std::runtime_error(std::string(Tp::kName) + ": writer in '" + w.participant +
                                 "' publishes type '" + w.type + "', expected '" + Tp::kTypeName + "'");
      }
    }
    dds::TypeSupport type(new typename Tp::PubSubType());
    if (type.register_type(participant_.native()) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error(std::string("cannot register type ") + Tp::kTypeName);
    }
    topic_ = participant_.native()->create_topic(Tp::kName, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (topic_ == nullptr) throw std::runtime_error(std::string("cannot create topic ") + Tp::kName);
    const dds::DataReaderQos qos = tool_reader_qos<T>(participant_, writers);
    reader_ = participant_.subscriber()->create_datareader(topic_, qos, &listener_,
                                                           dds::StatusMask::all());
    if (reader_ == nullptr) {
      participant_.native()->delete_topic(topic_);
      throw std::runtime_error(std::string("cannot create a reader of ") + Tp::kName);
    }
  }
  ~ToolReader() {
    participant_.subscriber()->delete_datareader(reader_);
    participant_.native()->delete_topic(topic_);
  }
  ToolReader(const ToolReader&) = delete;
  ToolReader& operator=(const ToolReader&) = delete;

  /// Takes one valid sample; false when none is queued.
  bool take(T* sample, dds::SampleInfo* info) {
    while (reader_->take_next_sample(sample, info) == ReturnCode_t::RETCODE_OK) {
      if (info->valid_data) return true;
    }
    return false;
  }

  runtime::Waker& waker() { return waker_; }
  const WakeListener& listener() const { return listener_; }

 private:
  runtime::Participant& participant_;
  runtime::Waker waker_;
  WakeListener listener_;
  dds::Topic* topic_ = nullptr;
  dds::DataReader* reader_ = nullptr;
};

struct EchoOptions {
  std::string topic;
  long long count = 0;  // 0 = until stopped
  double wait_s = 10.0;
};

struct HzOptions {
  std::string topic;
  double window_s = 5.0;
  double duration_s = 0.0;  // 0 = until stopped
  double wait_s = 10.0;
};

template <class T>
int echo(runtime::Participant& participant, const EchoOptions& options) {
  const auto writers = wait_for_writers(participant, options.topic, options.wait_s);
  if (writers.empty()) {
    if (runtime::stop_requested()) return 0;
    std::cerr << "skyarm topic echo: " << no_writer_message(participant, options.topic, options.wait_s) << "\n";
    return 1;
  }
  ToolReader<T> reader(participant, writers);
  runtime::ScopedWakerAttach attach(&reader.waker());
  T sample;
  dds::SampleInfo info;
  long long printed = 0;
  while (!runtime::stop_requested()) {
    const auto generation = reader.waker().generation();
    while (reader.take(&sample, &info)) {
      std::cout << "---\n" << to_text(sample) << std::flush;
      if (options.count > 0 && ++printed >= options.count) return 0;
    }
    reader.waker().wait_for_change(generation, std::chrono::milliseconds(200));
  }
  return 0;
}

/// Sample arrival statistics over a sliding window and over the whole run.
class RateStats {
 public:
  explicit RateStats(double window_s) : window_s_(window_s) {}

  void add(double t, const std::string& source, unsigned long long seq) {
    if (!arrivals_.empty()) {
      const double period = t - arrivals_.back();
      ++periods_;
      const double delta = period - period_mean_;
      period_mean_ += delta / static_cast<double>(periods_);
      period_m2_ += delta * (period - period_mean_);
      period_min_ = periods_ == 1 ? period : std::min(period_min_, period);
      period_max_ = periods_ == 1 ? period : std::max(period_max_, period);
    } else {
      first_ = t;
    }
    arrivals_.push_back(t);
    ++total_;
    auto it = last_seq_.find(source);
    if (it != last_seq_.end()) {
      if (seq > it->second + 1) gaps_ += seq - it->second - 1;
      if (seq <= it->second) ++restarts_;
    }
    last_seq_[source] = seq;
    while (!arrivals_.empty() && arrivals_.front() < t - window_s_) arrivals_.pop_front();
  }

  /// One line over the window.
  std::string window_line(const std::string& topic) const {
    char buf[512];
    if (arrivals_.size() < 2) {
      std::snprintf(buf, sizeof buf, "%s: no rate yet (%llu samples)", topic.c_str(),
                    static_cast<unsigned long long>(total_));
      return buf;
    }
    double mean = 0, m2 = 0, lo = 0, hi = 0;
    std::size_t n = 0;
    for (std::size_t i = 1; i < arrivals_.size(); ++i) {
      const double p = arrivals_[i] - arrivals_[i - 1];
      ++n;
      const double d = p - mean;
      mean += d / static_cast<double>(n);
      m2 += d * (p - mean);
      lo = n == 1 ? p : std::min(lo, p);
      hi = n == 1 ? p : std::max(hi, p);
    }
    const double std_dev = n > 1 ? std::sqrt(m2 / static_cast<double>(n - 1)) : 0.0;
    std::snprintf(buf, sizeof buf,
                  "%s: %.2f Hz | period mean %s, std %s, min %s, max %s | window %.1f s, %zu samples "
                  "| total %llu, seq gaps %llu",
                  topic.c_str(), mean > 0 ? 1.0 / mean : 0.0, format_ms(mean).c_str(),
                  format_ms(std_dev).c_str(), format_ms(lo).c_str(), format_ms(hi).c_str(),
                  arrivals_.back() - arrivals_.front(), arrivals_.size(),
                  static_cast<unsigned long long>(total_), static_cast<unsigned long long>(gaps_));
    return buf;
  }

  /// Whole-run summary.
  std::string summary_line(const std::string& topic) const {
    char buf[512];
    if (periods_ == 0) {
      std::snprintf(buf, sizeof buf, "%s: summary: %llu samples, no rate", topic.c_str(),
                    static_cast<unsigned long long>(total_));
      return buf;
    }
    const double std_dev = periods_ > 1 ? std::sqrt(period_m2_ / static_cast<double>(periods_ - 1)) : 0.0;
    std::snprintf(buf, sizeof buf,
                  "%s: summary: %llu samples over %.3f s, %.2f Hz | period mean %s, std %s, min %s, "
                  "max %s | seq gaps %llu, seq restarts %llu",
                  topic.c_str(), static_cast<unsigned long long>(total_), arrivals_.back() - first_,
                  1.0 / period_mean_, format_ms(period_mean_).c_str(), format_ms(std_dev).c_str(),
                  format_ms(period_min_).c_str(), format_ms(period_max_).c_str(),
                  static_cast<unsigned long long>(gaps_), static_cast<unsigned long long>(restarts_));
    return buf;
  }

 private:
  double window_s_;
  std::deque<double> arrivals_;
  double first_ = 0;
  std::uint64_t total_ = 0;
  std::uint64_t periods_ = 0;
  double period_mean_ = 0, period_m2_ = 0, period_min_ = 0, period_max_ = 0;
  std::map<std::string, unsigned long long> last_seq_;
  std::uint64_t gaps_ = 0;
  std::uint64_t restarts_ = 0;
};

template <class T>
int hz(runtime::Participant& participant, const HzOptions& options) {
  const auto writers = wait_for_writers(participant, options.topic, options.wait_s);
  if (writers.empty()) {
    if (runtime::stop_requested()) return 0;
    std::cerr << "skyarm topic hz: " << no_writer_message(participant, options.topic, options.wait_s) << "\n";
    return 1;
  }
  ToolReader<T> reader(participant, writers);
  runtime::ScopedWakerAttach attach(&reader.waker());
  RateStats stats(options.window_s);
  T sample;
  dds::SampleInfo info;
  const auto start = Clock::now();
  auto next_print = start + std::chrono::seconds(1);
  const auto end = options.duration_s > 0
                       ? start + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(options.duration_s))
                       : Clock::time_point::max();
  while (!runtime::stop_requested()) {
    const auto generation = reader.waker().generation();
    while (reader.take(&sample, &info)) {
      // Arrival time: when Fast DDS received the sample (wall clock), not when this loop got to
      // it, so the tool's own wake-up latency does not show up as jitter.
      const std::int64_t rx = info.reception_timestamp.to_ns();
      const double t = 1e-9 * static_cast<double>(rx > 0 ? rx : runtime::wall_ns());
      stats.add(t, sample.header().source_id().to_string(), sample.header().seq());
    }
    const auto now = Clock::now();
    if (now >= next_print) {
      std::cout << stats.window_line(options.topic) << std::endl;
      next_print += std::chrono::seconds(1);
      if (next_print < now) next_print = now + std::chrono::seconds(1);
    }
    if (now >= end) break;
    reader.waker().wait_for_change(generation, std::min({next_print, end, now + std::chrono::milliseconds(200)}));
  }
  std::cout << stats.summary_line(options.topic) << std::endl;
  return 0;
}

struct ListOptions {
  double wait_s = 2.0;
  bool verbose = false;
};

int list(runtime::Participant& participant, const ListOptions& options) {
  {
    runtime::ScopedWakerAttach attach(&participant.discovery_waker());
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(options.wait_s));
    while (!runtime::stop_requested() && Clock::now() < deadline) {
      participant.discovery_waker().wait_for_change(participant.discovery_waker().generation(),
                                          std::min(deadline, Clock::now() + std::chrono::milliseconds(200)));
    }
  }
  struct Row {
    std::set<std::string> types;
    std::vector<runtime::RemoteEndpoint> writers, readers;
  };
  std::map<std::string, Row> rows;
  for (auto& e : participant.endpoints()) {
    Row& row = rows[e.topic];
    row.types.insert(e.type);
    (e.is_writer ? row.writers : row.readers).push_back(e);
  }
  if (rows.empty()) {
    std::cerr << "skyarm topic list: no topics discovered on domain " << participant.domain_id()
              << " within " << format_duration(options.wait_s) << "\n";
    return 0;
  }
  auto names = [](const std::vector<runtime::RemoteEndpoint>& v) {
    std::vector<std::string> n;
    for (const auto& e : v) n.push_back(e.participant.empty() ? "?" : e.participant);
    std::sort(n.begin(), n.end());
    std::string out = std::to_string(v.size());
    if (!n.empty()) {
      out += " (";
      for (std::size_t i = 0; i < n.size(); ++i) out += (i ? ", " : "") + n[i];
      out += ")";
    }
    return out;
  };
  std::size_t topic_w = 5, type_w = 4;
  for (const auto& kv : rows) {
    topic_w = std::max(topic_w, kv.first.size());
    std::string types;
    for (const auto& t : kv.second.types) types += (types.empty() ? "" : "|") + t;
    type_w = std::max(type_w, types.size());
  }
  std::printf("%-*s  %-*s  %s  /  %s\n", static_cast<int>(topic_w), "TOPIC", static_cast<int>(type_w),
              "TYPE", "WRITERS", "READERS");
  for (const auto& kv : rows) {
    std::string types;
    for (const auto& t : kv.second.types) types += (types.empty() ? "" : "|") + t;
    std::printf("%-*s  %-*s  %s  /  %s\n", static_cast<int>(topic_w), kv.first.c_str(),
                static_cast<int>(type_w), types.c_str(), names(kv.second.writers).c_str(),
                names(kv.second.readers).c_str());
    if (kv.second.types.size() > 1) {
      std::printf("  warning: endpoints disagree on the type of %s\n", kv.first.c_str());
    }
    if (!options.verbose) continue;
    for (const auto* group : {&kv.second.writers, &kv.second.readers}) {
      for (const auto& e : *group) {
        std::printf("  %s %-24s %s %s %s%s deadline %s liveliness %s lease %s\n",
                    e.is_writer ? "writer" : "reader", e.participant.c_str(), reliability_name(e.reliability),
                    durability_name(e.durability),
                    e.ownership == dds::EXCLUSIVE_OWNERSHIP_QOS ? "exclusive" : "shared",
                    e.is_writer && e.ownership == dds::EXCLUSIVE_OWNERSHIP_QOS
                        ? (" strength " + std::to_string(e.strength)).c_str()
                        : "",
                    format_duration(e.deadline_s).c_str(), e.liveliness.c_str(),
                    format_duration(e.lease_s).c_str());
      }
    }
  }
  std::fflush(stdout);
  return 0;
}

/// Calls `f.template operator()<T>()` with the message type of `topic`.
template <class F>
int with_topic_type(const std::string& topic, F&& f) {
  using namespace skyarm::msg;
  const std::string n = topic;
  if (n == runtime::Topic<PlantState>::kName) return f(PlantState{});
  if (n == runtime::Topic<PlantTruth>::kName) return f(PlantTruth{});
  if (n == runtime::Topic<PlantStatus>::kName) return f(PlantStatus{});
  if (n == runtime::Topic<ReferenceSegment>::kName) return f(ReferenceSegment{});
  if (n == runtime::Topic<DisturbanceEstimate>::kName) return f(DisturbanceEstimate{});
  if (n == runtime::Topic<ObserverStatus>::kName) return f(ObserverStatus{});
  if (n == runtime::Topic<ControlCommand>::kName) return f(ControlCommand{});
  if (n == runtime::Topic<ControllerStatus>::kName) return f(ControllerStatus{});
  if (n == runtime::Topic<SimControl>::kName) return f(SimControl{});
  if (n == runtime::Topic<SwitchRequest>::kName) return f(SwitchRequest{});
  if (n == runtime::Topic<MonitorAlarm>::kName) return f(MonitorAlarm{});
  if (n == runtime::Topic<EffectiveConfig>::kName) return f(EffectiveConfig{});
  throw std::invalid_argument("unknown topic '" + topic + "' (SkyArm topics: " + known_topics() + ")");
}

/// Checks a topic name given on the command line. A leading '/' (as ROS 2 users type topic
/// names) is accepted and removed: DDS topic names here have none.
void check_topic(std::string& topic) {
  if (!topic.empty() && topic[0] == '/') topic.erase(0, 1);
  if (runtime::find_topic(topic) == nullptr) {
    throw std::invalid_argument("unknown topic '" + topic + "' (SkyArm topics: " + known_topics() + ")");
  }
}

}  // namespace

void register_topic_commands(CLI::App& app, int* exit_code) {
  CLI::App* topic = app.add_subcommand("topic", "Inspect the topics of a running system (DDS discovery)");
  topic->require_subcommand(1);

  auto dds_options = std::make_shared<runtime::DdsOptions>();
  auto list_options = std::make_shared<ListOptions>();
  CLI::App* list_cmd = topic->add_subcommand("list", "Discovered topics with their types, writers and readers");
  runtime::add_dds_options(*list_cmd, dds_options.get());
  list_cmd->add_option("--wait", list_options->wait_s, "s to listen to discovery before printing")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  list_cmd->add_flag("-v,--verbose", list_options->verbose, "also print each endpoint's QoS");
  list_cmd->callback([=] {
    runtime::install_signal_handling();
    runtime::Participant participant(tool_participant(*dds_options, "skyarm/topic-list"));
    *exit_code = list(participant, *list_options);
  });

  auto echo_options = std::make_shared<EchoOptions>();
  CLI::App* echo_cmd = topic->add_subcommand("echo", "Print the samples of a topic (YAML documents)");
  echo_cmd->add_option("TOPIC", echo_options->topic, "topic name, e.g. skyarm/plant/state")->required();
  echo_cmd->add_option("--count", echo_options->count, "exit after N samples (0: until Ctrl-C)")
      ->check(CLI::Validator(
          [](std::string& v) {
            const bool whole = !v.empty() && v.find_first_not_of("0123456789") == std::string::npos && v.size() <= 12;
            return whole ? std::string() : "--count must be a whole number of samples >= 0, got '" + v + "'";
          },
          "N >= 0"))
      ->capture_default_str();
  echo_cmd->add_option("--wait", echo_options->wait_s, "s to wait for a writer to appear (0: forever)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  runtime::add_dds_options(*echo_cmd, dds_options.get());
  echo_cmd->callback([=] {
    check_topic(echo_options->topic);
    runtime::install_signal_handling();
    runtime::Participant participant(tool_participant(*dds_options, "skyarm/topic-echo"));
    *exit_code = with_topic_type(echo_options->topic, [&](auto tag) {
      return echo<decltype(tag)>(participant, *echo_options);
    });
  });

  auto hz_options = std::make_shared<HzOptions>();
  CLI::App* hz_cmd = topic->add_subcommand("hz", "Rate and period jitter of a topic, every second");
  hz_cmd->add_option("TOPIC", hz_options->topic, "topic name, e.g. skyarm/plant/state")->required();
  hz_cmd->add_option("--window", hz_options->window_s, "s of samples the per-second line covers")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  hz_cmd->add_option("--duration", hz_options->duration_s, "exit after S s (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  hz_cmd->add_option("--wait", hz_options->wait_s, "s to wait for a writer to appear (0: forever)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  runtime::add_dds_options(*hz_cmd, dds_options.get());
  hz_cmd->callback([=] {
    check_topic(hz_options->topic);
    runtime::install_signal_handling();
    runtime::Participant participant(tool_participant(*dds_options, "skyarm/topic-hz"));
    *exit_code = with_topic_type(hz_options->topic, [&](auto tag) {
      return hz<decltype(tag)>(participant, *hz_options);
    });
  });
}

}  // namespace skyarm::tools
