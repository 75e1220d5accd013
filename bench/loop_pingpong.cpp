/// @file
/// `bench_loop_pingpong`: the bare Fast DDS baseline for the loop-latency benchmark
/// (bench/loop_latency.sh), and `--role probe`, which records the real plant's own loop-latency
/// measurement.
///
/// The baseline has the SkyArm loop's shape with no control work in it: one process per role,
/// the same message types filled to the same sizes (N = 8), the same XML profiles
/// (periodic_writer/reader for state and estimate, command_writer/reader with EXCLUSIVE
/// ownership and the requested DEADLINE for the command) and the same participant profile:
///
///     --hops 2:  plant --state--> controller --command--> plant
///     --hops 3:  plant --state--> observer --estimate--> controller --command--> plant
///                (the controller also reads the state, as the real one does)
///
/// The `plant` role publishes PlantState on an absolute 1 kHz timer (runtime::PeriodicTimer,
/// like the real plant) and measures, on its own monotonic clock, state k written -> the
/// command carrying header.state_seq = k received (in the listener). Relays answer in their
/// listener: the bare minimum Fast DDS needs for a hop. With --handoff they instead latch the
/// sample in the listener and wake a loop thread that publishes, the latch-then-wake pattern
/// (docs/realtime.md says why the components compute in the listener instead): the
/// difference between the two is the cost of that pattern, with no control math in it. Latencies go into the runtime's
/// LatencyHistogram, the same one the plant uses, so both sides are binned identically.
///
/// `--role probe` reads skyarm/plant/status (the real plant's p50/p99/max) and writes the last
/// one received to --out when stopped.
///
/// Output (--out FILE): one JSON object {"count", "lost", "p50_s", "p99_s", "max_s", "mean_s"}.
/// Exit: 0 ok, 2 bad flags/profiles, 1 runtime failure (e.g. no sample before --duration).

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "common/config/config_error.h"
#include "common/runtime/app.h"
#include "common/runtime/clock.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/shutdown.h"
#include "common/stats/latency_histogram.h"
#include "common/runtime/topics.h"

namespace {

namespace dds = eprosima::fastdds::dds;
namespace rt = skyarm::runtime;
namespace msg = skyarm::msg;
using eprosima::fastrtps::types::ReturnCode_t;

constexpr int kN = 8;  // generalized coordinates of the paper's manipulator
constexpr const char* kStateTopic = "skyarm_bench/state";
constexpr const char* kEstimateTopic = "skyarm_bench/estimate";
constexpr const char* kCommandTopic = "skyarm_bench/command";

void fill_header(msg::SampleHeader& h, const char* source, std::uint64_t seq) {
  h.seq(seq);
  h.epoch(0);
  h.sim_time(1e-3 * static_cast<double>(seq));
  h.source_id(source);
  h.state_seq(msg::kNoInput);
  h.reference_seq(msg::kNoInput);
  h.estimate_seq(msg::kNoInput);
  h.command_seq(msg::kNoInput);
}

/// A DataWriter/DataReader pair factory over the participant, QoS from named profiles.
class Endpoints {
 public:
  explicit Endpoints(rt::Participant& p) : p_(p) {}
  ~Endpoints() {
    for (auto* r : readers_) p_.subscriber()->delete_datareader(r);
    for (auto* w : writers_) p_.publisher()->delete_datawriter(w);
    for (auto* t : topics_) p_.native()->delete_topic(t);
  }

  template <class T>
  dds::Topic* topic(const char* name) {
    dds::TypeSupport type(new typename rt::Topic<T>::PubSubType());
    type.register_type(p_.native());
    if (auto* existing = dynamic_cast<dds::Topic*>(p_.native()->lookup_topicdescription(name))) {
      return existing;
    }
    dds::Topic* t = p_.native()->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw std::runtime_error(std::string("cannot create topic ") + name);
    topics_.push_back(t);
    return t;
  }

  template <class T>
  dds::DataWriter* writer(const char* name, const char* profile, dds::DataWriterListener* l) {
    dds::DataWriter* w = p_.publisher()->create_datawriter(topic<T>(name), p_.writer_qos(profile), l,
                                                           dds::StatusMask::all());
    if (w == nullptr) throw std::runtime_error(std::string("cannot create writer on ") + name);
    writers_.push_back(w);
    return w;
  }

  template <class T>
  dds::DataReader* reader(const char* name, const char* profile, dds::DataReaderListener* l) {
    dds::DataReader* r = p_.subscriber()->create_datareader(topic<T>(name), p_.reader_qos(profile), l,
                                                            dds::StatusMask::all());
    if (r == nullptr) throw std::runtime_error(std::string("cannot create reader on ") + name);
    readers_.push_back(r);
    return r;
  }

 private:
  rt::Participant& p_;
  std::vector<dds::Topic*> topics_;
  std::vector<dds::DataWriter*> writers_;
  std::vector<dds::DataReader*> readers_;
};

/// Every writer gets its own listener (Fast DDS 2.9.1 bug #3423 with deadline writers).
class QuietWriterListener : public dds::DataWriterListener {};

struct Options {
  std::string role;
  int hops = 2;
  bool handoff = false;  // relays: listener latches + wakes a loop thread that publishes
  double duration_s = 60.0;
  double rate_hz = 1000.0;
  std::string out;
  skyarm::runtime::DdsOptions dds;
};

void write_json(const std::string& path, std::uint64_t count, std::uint64_t lost, double p50,
                double p99, double max, double mean) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "{\"count\": %llu, \"lost\": %llu, \"p50_s\": %.9g, \"p99_s\": %.9g, \"max_s\": %.9g, "
                "\"mean_s\": %.9g}\n",
                static_cast<unsigned long long>(count), static_cast<unsigned long long>(lost), p50,
                p99, max, mean);
  f << buf;
}

// ---------------------------------------------------------------------------------------------
// plant role: publishes state at 1 kHz, measures state k -> command(state_seq = k).

class PlantRole : public dds::DataReaderListener {
 public:
  static constexpr std::size_t kRing = 4096;

  void on_data_available(dds::DataReader* r) override {
    rt::raise_delivery_thread();  // as runtime::Reader does for the loop's readers
    dds::SampleInfo info;
    while (r->take_next_sample(&command_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const std::int64_t now = rt::monotonic_ns();
      const std::uint64_t k = command_.header().state_seq();
      std::lock_guard<std::mutex> lock(mutex_);
      if (k == msg::kNoInput || k >= next_seq_ || next_seq_ - k >= kRing) continue;
      Slot& slot = ring_[k % kRing];
      if (slot.seq != k || slot.answered) continue;
      slot.answered = true;
      histogram_.add(1e-9 * static_cast<double>(now - slot.sent_ns));
    }
  }

  int run(rt::Participant& p, const Options& o) {
    QuietWriterListener wl;  // listeners outlive the endpoints that call them
    Endpoints e(p);
    dds::DataWriter* state_writer = e.writer<msg::PlantState>(kStateTopic, rt::profile::kPeriodicWriter, &wl);
    e.reader<msg::ControlCommand>(kCommandTopic, rt::profile::kCommandReader, this);
    msg::PlantState state;
    state.eta().assign(kN, 0.1);
    state.eta_dot().assign(kN, 0.2);
    state.eta_ddot().assign(kN, 0.3);
    state.u_applied().assign(kN, 0.4);
    state.applied_controller("controller/pt-aftsmc");
    // Wait for the loop to be connected (a reply arrives) before measuring.
    const auto connect_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    rt::PeriodicTimer timer(static_cast<std::int64_t>(1e9 / o.rate_hz));
    timer.start();
    std::int64_t measure_until = -1;
    std::uint64_t sent_measured = 0;
    bool measuring = false;
    while (true) {
      const std::int64_t tick = timer.wait_next();
      if (tick < 0) break;
      if (!measuring) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (histogram_.count() > 0) {
          measuring = true;
          histogram_.reset();
          for (auto& s : ring_) s.answered = true;  // replies to warm-up states are not counted
          measure_until = rt::monotonic_ns() + static_cast<std::int64_t>(o.duration_s * 1e9);
        } else if (std::chrono::steady_clock::now() > connect_deadline) {
          std::cerr << "bench plant: no reply within 30 s (is the loop running?)\n";
          return 1;
        }
      } else if (rt::monotonic_ns() >= measure_until) {
        break;
      }
      std::uint64_t seq;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        seq = next_seq_;
      }
      fill_header(state.header(), "plant", seq);
      state.applied_command_seq(seq > 0 ? seq - 1 : msg::kNoInput);
      state.header().publish_time_ns(rt::wall_ns());
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ring_[seq % kRing] = Slot{seq, rt::monotonic_ns(), false};
        ++next_seq_;
      }
      state_writer->write(&state);
      if (measuring) ++sent_measured;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // last replies
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t lost = sent_measured > histogram_.count() ? sent_measured - histogram_.count() : 0;
    std::cout << "bench plant: " << histogram_.summary_ms() << ", sent " << sent_measured << ", lost "
              << lost << ", timer late p99 " << timer.lateness().p99() * 1e3 << " ms" << std::endl;
    if (!o.out.empty()) {
      write_json(o.out, histogram_.count(), lost, histogram_.p50(), histogram_.p99(), histogram_.max(),
                 histogram_.mean());
    }
    return histogram_.count() > 0 ? 0 : 1;
  }

 private:
  struct Slot {
    std::uint64_t seq = msg::kNoInput;
    std::int64_t sent_ns = 0;
    bool answered = true;
  };
  std::mutex mutex_;
  std::array<Slot, kRing> ring_{};
  std::uint64_t next_seq_ = 0;
  skyarm::stats::LatencyHistogram histogram_;
  msg::ControlCommand command_;
};

// ---------------------------------------------------------------------------------------------
// observer role (3 hops): state k -> estimate(state_seq = k), in the listener.

class ObserverRole : public dds::DataReaderListener {
 public:
  void on_data_available(dds::DataReader* r) override {
    rt::raise_delivery_thread();
    dds::SampleInfo info;
    while (r->take_next_sample(&state_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (handoff_) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          pending_ = {state_.header().seq(), state_.applied_command_seq()};
          has_pending_ = true;
        }
        waker_.notify();
      } else {
        publish(state_.header().seq(), state_.applied_command_seq());
      }
    }
  }

  int run(rt::Participant& p, const Options& o) {
    handoff_ = o.handoff;
    QuietWriterListener wl;
    Endpoints e(p);
    estimate_.delta_hat().assign(kN, 0.5);
    estimate_.s().assign(kN, 0.0);
    writer_ = e.writer<msg::DisturbanceEstimate>(kEstimateTopic, rt::profile::kPeriodicWriter, &wl);
    rt::ScopedWakerAttach attach(&waker_);
    e.reader<msg::PlantState>(kStateTopic, rt::profile::kPeriodicReader, this);
    while (!rt::stop_requested()) {
      const auto generation = waker_.generation();
      std::pair<std::uint64_t, std::uint64_t> job{};
      bool have = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (has_pending_) {
          job = pending_;
          has_pending_ = false;
          have = true;
        }
      }
      if (have) {
        publish(job.first, job.second);
        continue;
      }
      waker_.wait_for_change(generation, std::chrono::milliseconds(50));
    }
    return 0;
  }

 private:
  void publish(std::uint64_t state_seq, std::uint64_t command_seq) {
    fill_header(estimate_.header(), "observer", seq_++);
    estimate_.header().state_seq(state_seq);
    estimate_.header().command_seq(command_seq);
    estimate_.header().publish_time_ns(rt::wall_ns());
    writer_->write(&estimate_);
  }

  bool handoff_ = false;
  rt::Waker waker_;
  std::mutex mutex_;
  std::pair<std::uint64_t, std::uint64_t> pending_{};
  bool has_pending_ = false;
  dds::DataWriter* writer_ = nullptr;
  msg::PlantState state_;
  msg::DisturbanceEstimate estimate_;
  std::uint64_t seq_ = 0;
};

// ---------------------------------------------------------------------------------------------
// controller role: 2 hops: state k -> command(state_seq = k); 3 hops: estimate(state_seq = k)
// -> command(state_seq = k), also reading the state like the real controller.

class ControllerRole {
 public:
  class StateListener : public dds::DataReaderListener {
   public:
    explicit StateListener(ControllerRole* owner) : owner_(owner) {}
    void on_data_available(dds::DataReader* r) override {
      rt::raise_delivery_thread();
      dds::SampleInfo info;
      std::lock_guard<std::mutex> lock(owner_->mutex_);
      while (r->take_next_sample(&owner_->state_, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        if (owner_->hops_ == 2) owner_->publish_locked(owner_->state_.header().seq());
      }
    }

   private:
    ControllerRole* owner_;
  };
  class EstimateListener : public dds::DataReaderListener {
   public:
    explicit EstimateListener(ControllerRole* owner) : owner_(owner) {}
    void on_data_available(dds::DataReader* r) override {
      rt::raise_delivery_thread();
      dds::SampleInfo info;
      std::lock_guard<std::mutex> lock(owner_->mutex_);
      while (r->take_next_sample(&owner_->estimate_, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        owner_->publish_locked(owner_->estimate_.header().state_seq());
      }
    }

   private:
    ControllerRole* owner_;
  };

  int run(rt::Participant& p, const Options& o) {
    hops_ = o.hops;
    QuietWriterListener wl;
    StateListener sl(this);
    EstimateListener el(this);
    Endpoints e(p);
    command_.u().assign(kN, 1.0);
    command_.controller_id("controller/pt-aftsmc");
    command_.law("pt-aftsmc");
    handoff_ = o.handoff;
    writer_ = e.writer<msg::ControlCommand>(kCommandTopic, rt::profile::kCommandWriter, &wl);
    rt::ScopedWakerAttach attach(&waker_);
    e.reader<msg::PlantState>(kStateTopic, rt::profile::kPeriodicReader, &sl);
    if (hops_ == 3) e.reader<msg::DisturbanceEstimate>(kEstimateTopic, rt::profile::kPeriodicReader, &el);
    while (!rt::stop_requested()) {
      const auto generation = waker_.generation();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (has_pending_) {
          has_pending_ = false;
          write_locked(pending_);
          continue;
        }
      }
      waker_.wait_for_change(generation, std::chrono::milliseconds(50));
    }
    std::lock_guard<std::mutex> lock(mutex_);
    writer_ = nullptr;
    return 0;
  }

 private:
  /// Listener side: answer now (bare) or hand the job to the loop thread (--handoff).
  void publish_locked(std::uint64_t state_seq) {
    if (handoff_) {
      pending_ = state_seq;
      has_pending_ = true;
      waker_.notify();
      return;
    }
    write_locked(state_seq);
  }

  void write_locked(std::uint64_t state_seq) {
    if (writer_ == nullptr) return;
    fill_header(command_.header(), "controller/pt-aftsmc", seq_++);
    command_.header().state_seq(state_seq);
    command_.header().estimate_seq(estimate_.header().seq());
    command_.header().publish_time_ns(rt::wall_ns());
    writer_->write(&command_);
  }

  int hops_ = 2;
  bool handoff_ = false;
  rt::Waker waker_;
  std::uint64_t pending_ = 0;
  bool has_pending_ = false;
  std::mutex mutex_;
  dds::DataWriter* writer_ = nullptr;
  msg::PlantState state_;
  msg::DisturbanceEstimate estimate_;
  msg::ControlCommand command_;
  std::uint64_t seq_ = 0;
};

// ---------------------------------------------------------------------------------------------
// probe role: the real plant's own numbers, from skyarm/plant/status.

class ProbeRole : public dds::DataReaderListener {
 public:
  void on_data_available(dds::DataReader* r) override {
    dds::SampleInfo info;
    msg::PlantStatus s;
    while (r->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(mutex_);
      last_ = s;
      ++received_;
    }
  }

  int run(rt::Participant& p, const Options& o) {
    Endpoints e(p);
    e.reader<msg::PlantStatus>(rt::topic::kPlantStatus, rt::profile::kStatusReader, this);
    while (!rt::stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::lock_guard<std::mutex> lock(mutex_);
    if (received_ == 0) {
      std::cerr << "bench probe: no skyarm/plant/status received\n";
      return 1;
    }
    std::cout << "bench probe: plant reports p50 " << last_.loop_latency_p50() * 1e3 << " ms, p99 "
              << last_.loop_latency_p99() * 1e3 << " ms, max " << last_.loop_latency_max() * 1e3
              << " ms over " << last_.commands_applied() << " commands applied, "
              << last_.command_deadline_misses() << " command deadline misses" << std::endl;
    if (!o.out.empty()) {
      write_json(o.out, last_.commands_applied(), last_.command_deadline_misses(), last_.loop_latency_p50(),
                 last_.loop_latency_p99(), last_.loop_latency_max(), 0.0);
    }
    return 0;
  }

 private:
  std::mutex mutex_;
  msg::PlantStatus last_;
  std::uint64_t received_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  rt::install_signal_handling();
  CLI::App app{"SkyArm loop-latency baseline: bare Fast DDS ping-pong with the loop's hops, types and QoS"};
  Options o;
  app.add_option("--role", o.role, "plant | observer | controller | probe")
      ->required()
      ->check(CLI::IsMember({"plant", "observer", "controller", "probe"}));
  app.add_option("--hops", o.hops, "2: state->controller->command; 3: via the observer's estimate")
      ->check(CLI::IsMember({2, 3}))
      ->capture_default_str();
  app.add_flag("--handoff", o.handoff,
               "relays: the listener latches and wakes a loop thread that publishes (the components' "
               "pattern) instead of answering in the listener");
  app.add_option("--duration", o.duration_s, "plant: s measured after the first reply")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--rate", o.rate_hz, "plant: state rate, Hz")->check(CLI::Range(1.0, 10000.0))->capture_default_str();
  app.add_option("--out", o.out, "plant/probe: JSON result file");
  // The same realtime execution as the components (runtime/scheduling.h), so that a baseline
  // with it on compares with a loop with it on.
  std::string sched_policy = "other", cpus;
  int sched_priority = 0, sched_dds_priority = 0;
  bool lock_memory = false;
  app.add_option("--sched-policy", sched_policy, "other | fifo | rr")
      ->check(CLI::IsMember({"other", "fifo", "rr"}))
      ->capture_default_str();
  app.add_option("--sched-priority", sched_priority, "1..99 for fifo/rr")->check(CLI::Range(0, 99));
  app.add_option("--sched-dds-priority", sched_dds_priority, "Fast DDS's own threads, 0 = --sched-priority")
      ->check(CLI::Range(0, 99));
  app.add_flag("--lock-memory", lock_memory, "mlockall");
  app.add_option("--cpus", cpus, "CPU affinity, e.g. 0,1");
  skyarm::runtime::add_dds_options(app, &o.dds);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    rt::SchedulingOptions sched;
    sched.policy = sched_policy == "fifo" ? rt::SchedPolicy::kFifo
                   : sched_policy == "rr" ? rt::SchedPolicy::kRoundRobin
                                          : rt::SchedPolicy::kOther;
    sched.priority = sched_priority;
    sched.dds_priority = sched_dds_priority;
    sched.lock_memory = lock_memory;
    sched.cpus = rt::SchedulingOptions::parse_cpus(cpus, "--cpus");
    rt::apply_scheduling(sched);  // before the participant: its threads inherit it
    rt::Participant participant(o.dds.participant("bench/" + o.role));
    if (o.role == "plant") {
      PlantRole role;
      return role.run(participant, o);
    }
    if (o.role == "observer") {
      ObserverRole role;
      return role.run(participant, o);
    }
    if (o.role == "controller") {
      ControllerRole role;
      return role.run(participant, o);
    }
    ProbeRole role;
    return role.run(participant, o);
  } catch (const skyarm::config::ConfigError& e) {
    std::cerr << "bench_loop_pingpong: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "bench_loop_pingpong: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "bench_loop_pingpong: " << e.what() << "\n";
    return 1;
  }
}
