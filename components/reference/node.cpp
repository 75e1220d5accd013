#include "components/reference/node.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include <spdlog/spdlog.h>

#include "common/config/yaml_reader.h"
#include "common/convert/convert.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/clock.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"

namespace skyarm::components {

using runtime::ClockMode;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;
using runtime::Writer;

ReferenceConfig ReferenceConfig::load(const std::string& path) {
  ReferenceConfig c;
  config::YamlReader r(path);
  auto s = r.section("reference");
  s.string("source_id", &c.source_id);
  s.finish();
  r.finish();
  return c;
}

struct ReferenceNode::Impl {
  ReferenceConfig cfg;
  sim::Scenario scenario;
  runtime::CommonOptions common;
  ClockMode mode;
  double h;

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  // Realtime: the state reader's listener publishes (on_state_sample). step_mutex guards what
  // follows the readers; `live` is false before run_realtime() and after it.
  std::mutex step_mutex;
  bool live = false;
  runtime::Participant participant;
  runtime::ConfigAnnouncement config_announcement;  // first: see config_consensus.h
  Reader<msg::PlantState> state_reader;
  Reader<msg::SimControl> control_reader;
  Writer<msg::Reference> writer;

  Received<msg::PlantState> state_rx;
  Received<msg::SimControl> control_rx;
  std::uint64_t state_seen = 0, control_seen = 0;
  msg::Reference ref_msg;
  std::uint64_t published = 0;
  std::uint64_t resent = 0;  ///< lockstep: references sent again for a republished state
  std::uint64_t rejected = 0;  ///< states with a non-finite time
  std::uint32_t epoch = 0;
  std::uint64_t newest_state = msg::kNoInput;
  std::int64_t offset_ns = std::numeric_limits<std::int64_t>::max();
  bool offset_running = false;  // offset_ns comes from states k >= 1 (the plant's timer runs)

  Impl(const ReferenceConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c), scenario(s), common(o), mode(o.clock_mode()), h(s.control_period),
        participant(o.participant(cfg.source_id)),
        config_announcement(participant, mode, cfg.source_id, config::EffectiveConfig::of(s, runtime::to_string(mode))),
        state_reader(participant, mode, &waker, ReaderMode::kLatest, {},
                     mode == ClockMode::kRealtime ? Reader<msg::PlantState>::DataHook([this] { on_state_sample(); })
                                                  : Reader<msg::PlantState>::DataHook{}),
        control_reader(participant, mode, &waker, ReaderMode::kLatest),
        writer(participant, mode, {}, -1, &waker) {}

  void publish(double t, std::uint64_t seq, std::uint64_t state_seq) {
    convert::ReferenceData d{scenario.reference.value(t), scenario.reference.first_derivative(t),
                             scenario.reference.second_derivative(t)};
    convert::HeaderFields hf;
    hf.seq = seq;
    hf.epoch = epoch;
    hf.sim_time = t;
    hf.source_id = cfg.source_id;
    hf.state_seq = state_seq;
    convert::fill_header(hf, &ref_msg.header());
    convert::to_msg(d, &ref_msg);
    while (!writer.write(ref_msg)) {
      if (mode == ClockMode::kRealtime || runtime::stop_requested()) break;
      spdlog::warn("reference write blocked (a reliable reader is not acknowledging); retrying");
    }
    ++published;
  }

  bool shutdown_requested() {
    if (control_reader.take_newer(&control_rx, &control_seen) &&
        control_rx.sample.command() == msg::SIM_SHUTDOWN) {
      spdlog::info("shutdown requested by '{}'", control_rx.sample.header().source_id().to_string());
      return true;
    }
    return false;
  }

  /// Realtime: the plant's time base (wall time minus sim time) from a state.
  void note_state(const msg::SampleHeader& hdr) {
    if (hdr.epoch() != epoch) {  // reset: new time base
      offset_ns = std::numeric_limits<std::int64_t>::max();
      offset_running = false;
    }
    epoch = hdr.epoch();
    newest_state = hdr.seq();
    const std::int64_t off = hdr.publish_time_ns() - runtime::from_seconds(hdr.sim_time()).count();
    if (hdr.seq() == 0) {
      // State 0 is republished until the loop closes: its newest copy is the best estimate,
      // and no copy of it says when the plant's timer really started.
      if (!offset_running) offset_ns = off;
    } else {
      if (!offset_running) offset_ns = off;  // the timer is running: forget the waiting phase
      offset_running = true;
      offset_ns = std::min(offset_ns, off);
    }
  }

  /// Realtime, listener thread: a state was latched. The reference is published at once, at
  /// this process's current time on the plant's time base (docs/decisions.md: a controller not
  /// told about latency compares its state with eta_d at its own current time): one sample per
  /// state, in step with the plant, with no timer of its own to wake up.
  void on_state_sample() {
    std::lock_guard<std::mutex> lock(step_mutex);
    if (!live || !state_reader.take_newer(&state_rx, &state_seen)) return;
    const auto& hdr = state_rx.sample.header();
    if (!std::isfinite(hdr.sim_time())) {
      ++rejected;
      return;
    }
    note_state(hdr);
    const double t = runtime::to_seconds(runtime::wall_ns() - offset_ns);
    publish(std::max(0.0, t), published, newest_state);
  }

  int run_lockstep() {
    std::uint64_t last = msg::kNoInput;
    std::uint32_t last_epoch = 0;
    while (!runtime::stop_requested()) {
      const auto g = waker.generation();
      if (shutdown_requested()) break;
      if (state_reader.take_newer(&state_rx, &state_seen)) {
        const auto& hdr = state_rx.sample.header();
        if (hdr.seq() != last || hdr.epoch() != last_epoch) {
          epoch = hdr.epoch();
          // t_k exactly as the plant computed it (k * h): the state's own sim_time.
          publish(hdr.sim_time(), hdr.seq(), hdr.seq());
          last = hdr.seq();
          last_epoch = hdr.epoch();
        } else {
          // The plant republished state k: a reader may have missed reference k. Resend it
          // (same sample: same seq, same values).
          ++resent;
          while (!writer.write(ref_msg) && !runtime::stop_requested()) {
            spdlog::warn("reference write blocked (a reliable reader is not acknowledging); retrying");
          }
        }
        continue;
      }
      waker.wait_for_change(g, std::chrono::milliseconds(100));
    }
    return 0;
  }

  int run_realtime() {
    {
      std::lock_guard<std::mutex> lock(step_mutex);
      live = true;
    }
    on_state_sample();  // a state latched during the startup wait
    while (!runtime::stop_requested()) {
      const auto g = waker.generation();
      if (shutdown_requested()) break;
      waker.wait_for_change(g, std::chrono::milliseconds(100));
    }
    std::lock_guard<std::mutex> lock(step_mutex);
    live = false;  // no listener publishes from here on (the writer goes before the readers)
    return 0;
  }

  int run() {
    runtime::StartupWait wait(participant);
    wait.require_writer_for(state_reader, "the plant");
    wait.require_readers_of(writer, "a controller");
    if (!wait.wait(common.startup_timeout, waker)) return 0;
    return mode == ClockMode::kLockstep ? run_lockstep() : run_realtime();
  }
};

ReferenceNode::ReferenceNode(const ReferenceConfig& config, const sim::Scenario& scenario,
                             const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}
ReferenceNode::~ReferenceNode() = default;
int ReferenceNode::run() { return impl_->run(); }
std::string ReferenceNode::summary() const {
  return "references published " + std::to_string(impl_->published) + " (resent " + std::to_string(impl_->resent) +
         "), states rejected " + std::to_string(impl_->rejected) + ", state deadline misses (reader) " +
         std::to_string(impl_->state_reader.deadline_missed());
}

}  // namespace skyarm::components
