#include "components/reference/node.h"

#include <limits>

#include <spdlog/spdlog.h>

#include "common/convert/convert.h"
#include "common/runtime/clock.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"
#include "common/runtime/yaml_config.h"

namespace skyarm::components {

using runtime::ClockMode;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;
using runtime::Writer;

ReferenceConfig ReferenceConfig::load(const std::string& path) {
  ReferenceConfig c;
  runtime::YamlReader r(path);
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
  runtime::Participant participant;
  Reader<msg::PlantState> state_reader;
  Reader<msg::SimControl> control_reader;
  Writer<msg::Reference> writer;

  Received<msg::PlantState> state_rx;
  Received<msg::SimControl> control_rx;
  std::uint64_t state_seen = 0, control_seen = 0;
  msg::Reference ref_msg;
  std::uint64_t published = 0;
  std::uint64_t resent = 0;  ///< lockstep: references sent again for a republished state
  bool have_state = false;
  std::uint64_t newest_state = msg::kNoInput;
  std::uint32_t epoch = 0;
  std::int64_t offset_ns = std::numeric_limits<std::int64_t>::max();
  bool offset_running = false;  // offset_ns comes from states k >= 1 (the plant's timer runs)

  Impl(const ReferenceConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c), scenario(s), common(o), mode(o.clock_mode()), h(s.control_period),
        participant(o.participant(cfg.source_id)),
        state_reader(participant, mode, &waker, ReaderMode::kLatest),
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

  void take_state() {
    while (state_reader.take_newer(&state_rx, &state_seen)) {
      const auto& hdr = state_rx.sample.header();
      if (!std::isfinite(hdr.sim_time())) continue;
      if (hdr.epoch() != epoch) {  // reset: new time base
        offset_ns = std::numeric_limits<std::int64_t>::max();
        offset_running = false;
      }
      epoch = hdr.epoch();
      have_state = true;
      newest_state = hdr.seq();
      const std::int64_t off = hdr.publish_time_ns() - static_cast<std::int64_t>(std::llround(hdr.sim_time() * 1e9));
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
    // Wait for the plant's first state: it sets the time base.
    while (!have_state) {
      const auto g = waker.generation();
      if (runtime::stop_requested() || shutdown_requested()) return 0;
      take_state();
      if (!have_state) waker.wait_for_change(g, std::chrono::milliseconds(100));
    }
    runtime::PeriodicTimer timer(static_cast<std::int64_t>(std::llround(h * 1e9)));
    timer.start();
    while (!runtime::stop_requested()) {
      if (timer.wait_next() < 0) break;
      if (shutdown_requested()) break;
      take_state();
      const double t = static_cast<double>(runtime::wall_ns() - offset_ns) * 1e-9;
      publish(std::max(0.0, t), published, newest_state);
    }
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
         "), state deadline misses (reader) " +
         std::to_string(impl_->state_reader.deadline_missed());
}

}  // namespace skyarm::components
