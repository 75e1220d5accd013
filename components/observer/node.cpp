#include "components/observer/node.h"

#include <mutex>

#include <spdlog/spdlog.h>

#include "common/config/yaml_reader.h"
#include "common/control/observer.h"
#include "common/convert/convert.h"
#include "common/runtime/clock.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"
#include "components/common/node_util.h"

namespace skyarm::components {

using runtime::ClockMode;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;
using runtime::Writer;

ObserverConfig ObserverConfig::load(const std::string& path) {
  ObserverConfig c;
  config::YamlReader r(path);
  auto o = r.section("observer");
  o.number("status_period", &c.status_period, config::YamlReader::positive());
  o.string("source_id", &c.source_id);
  o.finish();
  r.finish();
  return c;
}

struct ObserverNode::Impl {
  ObserverConfig cfg;
  sim::Scenario scenario;
  runtime::CommonOptions common;
  ClockMode mode;
  double h;
  dynamics::Model nominal;
  control::Observer observer;

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  // The event-driven hot path: the state reader's listener computes and publishes the
  // estimate (on_state_sample); the loop only does shutdown and status. step_mutex guards
  // everything below the readers; `live` is false until the node is constructed and after run().
  std::mutex step_mutex;
  bool live = false;
  runtime::Participant participant;
  runtime::ConfigAnnouncement config_announcement;  // first: see config_consensus.h
  Reader<msg::PlantState> state_reader;
  Reader<msg::SimControl> control_reader;
  Writer<msg::DisturbanceEstimate> estimate_writer;
  Writer<msg::ObserverStatus> status_writer;

  Received<msg::PlantState> state_rx;
  std::uint64_t state_seen = 0;
  Received<msg::SimControl> control_rx;
  std::uint64_t control_seen = 0;
  convert::PlantStateData state;
  msg::DisturbanceEstimate estimate_msg;
  msg::ObserverStatus status_msg;
  bool armed = false;
  std::uint32_t epoch = 0;
  std::uint64_t last_k = 0;
  std::uint64_t estimates = 0, rejected = 0, skipped = 0;
  std::int64_t last_status_ns = 0;
  RateLimitedLog reject_log{std::chrono::seconds(1)};

  Impl(const ObserverConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c), scenario(s), common(o), mode(o.clock_mode()), h(s.control_period), nominal(s.model),
        observer(nominal, s.observer), participant(o.participant(cfg.source_id)),
        config_announcement(participant, mode, cfg.source_id, config::EffectiveConfig::of(s, runtime::to_string(mode))),
        state_reader(participant, mode, &waker, ReaderMode::kLatest, {}, hook([this] { on_state_sample(); })),
        control_reader(participant, mode, &waker, ReaderMode::kLatest),
        estimate_writer(participant, mode, {}, -1, &waker),
        status_writer(participant, mode) {}

  /// Realtime: the hot path runs in the state reader's listener. Lockstep: the loop runs it,
  /// since a reliable write may block there until acknowledged, and acknowledgments may arrive
  /// on that very listener thread.
  Reader<msg::PlantState>::DataHook hook(Reader<msg::PlantState>::DataHook f) const {
    return mode == ClockMode::kRealtime ? std::move(f) : Reader<msg::PlantState>::DataHook{};
  }

  /// Listener thread: a state was latched.
  void on_state_sample() {
    std::lock_guard<std::mutex> lock(step_mutex);
    if (!live) return;
    if (state_reader.take_newer(&state_rx, &state_seen)) on_state();
  }

  void publish_status() {
    convert::HeaderFields hf;
    hf.seq = status_writer.written();
    hf.epoch = epoch;
    hf.sim_time = state.t;
    hf.source_id = cfg.source_id;
    hf.state_seq = armed ? last_k : msg::kNoInput;
    convert::fill_header(hf, &status_msg.header());
    status_msg.tc1(observer.params().Tc1);
    status_msg.t0(observer.t0());
    status_msg.sigma(observer.params().sigma);
    status_msg.mode(observer.params().mode == control::ObserverMode::kMeasuredAcceleration ? "measured"
                                                                                           : "difference");
    status_writer.write(status_msg);
    last_status_ns = runtime::monotonic_ns();
  }

  void reject(const std::string& why) {
    ++rejected;
    if (reject_log.allow()) spdlog::warn("rejected state {}: {}", state_rx.sample.header().seq(), why);
  }

  void on_state() {
    const auto& hdr = state_rx.sample.header();
    std::string error;
    if (!convert::from_msg(state_rx.sample, &state, &error)) return reject(error);
    const bool measured = observer.params().mode == control::ObserverMode::kMeasuredAcceleration;
    if (measured && !state.has_eta_ddot) {
      return reject("no measured acceleration in the state, and the observer is in measured mode "
                    "(set observer.mode: differentiation in the scenario, or plant.publish_acceleration)");
    }
    const std::uint64_t k = hdr.seq();
    const bool rearm = !armed || hdr.epoch() != epoch;
    if (!rearm && k <= last_k) {
      if (k < last_k) {
        reject("older than state " + std::to_string(last_k));
        return;
      }
      // k == last_k: a republished state (the plant is paused, or waiting for the command of
      // state 0). Nothing new to compute; resend the estimate from it, which a late-matched or
      // lossy (best-effort) reader may have missed.
      if (estimates > 0) estimate_writer.write(estimate_msg);
      return;
    }
    double step_h = h;
    if (rearm) {
      epoch = hdr.epoch();
      observer.reset(state.t, state.eta_dot, scenario.initial.delta_hat);
      armed = true;
      spdlog::info("armed at t0 = {:.3f} s (epoch {}): S = 0 promised from t = {:.3f} s", state.t, epoch,
                   observer.deadline());
    } else if (k - last_k > 1) {
      skipped += k - last_k - 1;
      step_h = static_cast<double>(k - last_k) * h;
    }
    last_k = k;
    const control::ObserverOutput out =
        observer.step(state.eta, state.eta_dot, state.eta_ddot, state.u_applied, step_h);
    convert::HeaderFields hf;
    hf.seq = estimates;
    hf.epoch = epoch;
    hf.sim_time = state.t;
    hf.source_id = cfg.source_id;
    hf.state_seq = k;
    hf.command_seq = state_rx.sample.applied_command_seq();
    convert::fill_header(hf, &estimate_msg.header());
    convert::to_msg(convert::EstimateData{out.delta_hat, out.S}, &estimate_msg);
    while (!estimate_writer.write(estimate_msg)) {
      if (mode == ClockMode::kRealtime || runtime::stop_requested()) break;
      spdlog::warn("estimate write blocked (a reliable reader is not acknowledging); retrying");
    }
    ++estimates;
    if (rearm) publish_status();
  }

  int run() {
    runtime::StartupWait wait(participant);
    wait.require_writer_for(state_reader, "the plant");
    wait.require_readers_of(estimate_writer, "a controller");
    if (!wait.wait(common.startup_timeout, waker)) return 0;
    {
      std::lock_guard<std::mutex> lock(step_mutex);
      live = true;
      publish_status();
      // A state that arrived during the startup wait was latched, not computed on.
      if (state_reader.take_newer(&state_rx, &state_seen)) on_state();
    }
    const auto status_period = runtime::from_seconds(cfg.status_period);
    while (!runtime::stop_requested()) {
      const auto g = waker.generation();
      if (control_reader.take_newer(&control_rx, &control_seen) &&
          control_rx.sample.command() == msg::SIM_SHUTDOWN) {
        spdlog::info("shutdown requested by '{}'", control_rx.sample.header().source_id().to_string());
        break;
      }
      {
        std::lock_guard<std::mutex> lock(step_mutex);
        if (state_reader.take_newer(&state_rx, &state_seen)) {  // lockstep (realtime: the listener took it)
          on_state();
          continue;
        }
        if (runtime::monotonic_ns() - last_status_ns > status_period.count()) publish_status();
      }
      waker.wait_for_change(g, std::chrono::milliseconds(100));
    }
    std::lock_guard<std::mutex> lock(step_mutex);
    live = false;  // no listener computes from here on (the writers go before the readers)
    return 0;
  }
};

ObserverNode::ObserverNode(const ObserverConfig& config, const sim::Scenario& scenario,
                           const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}
ObserverNode::~ObserverNode() = default;
int ObserverNode::run() { return impl_->run(); }

std::string ObserverNode::summary() const {
  const Impl& m = *impl_;
  return "estimates " + std::to_string(m.estimates) + ", states rejected " + std::to_string(m.rejected) +
         ", states skipped " + std::to_string(m.skipped) + "; deadline misses: state (reader) " +
         std::to_string(m.state_reader.deadline_missed()) + ", estimate (writer) " +
         std::to_string(m.estimate_writer.deadline_missed());
}

}  // namespace skyarm::components
