#include "components/controller/node.h"

#include <map>

#include <spdlog/spdlog.h>

#include "common/convert/convert.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"
#include "common/runtime/yaml_config.h"
#include "components/common/node_util.h"

namespace skyarm::components {

using runtime::ClockMode;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;
using runtime::Writer;

ControllerConfig ControllerConfig::load(const std::string& path) {
  ControllerConfig c;
  runtime::YamlReader r(path);
  auto ctl = r.section("controller");
  std::string law = control::to_string(c.law);
  ctl.string("law", &law, {"ftsmc", "aftsmc", "pt-aftsmc"});
  c.law = *control::parse_law(law);
  ctl.string("id", &c.id);
  ctl.integer("strength", &c.strength, 0, 1 << 30);
  ctl.finish();
  auto rt = r.section("realtime");
  rt.number("estimate_wait", &c.estimate_wait, runtime::YamlReader::non_negative());
  rt.number("max_input_age", &c.max_input_age, runtime::YamlReader::positive());
  rt.number("peer_timeout", &c.peer_timeout, runtime::YamlReader::positive());
  rt.finish();
  r.finish();
  return c;
}

struct ControllerNode::Impl {
  ControllerConfig cfg;
  sim::Scenario scenario;
  runtime::CommonOptions common;
  ClockMode mode;
  double h;
  dynamics::Model nominal;
  std::unique_ptr<control::Controller> controller;

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  runtime::Participant participant;
  Reader<msg::PlantState> state_reader;
  Reader<msg::DisturbanceEstimate> estimate_reader;
  Reader<msg::Reference> reference_reader;
  Reader<msg::ControllerStatus> peer_reader;
  Reader<msg::SimControl> control_reader;
  Writer<msg::ControlCommand> command_writer;
  Writer<msg::ControllerStatus> status_writer;

  Received<msg::PlantState> state_rx;
  Received<msg::DisturbanceEstimate> estimate_rx;
  Received<msg::Reference> reference_rx;
  Received<msg::ControllerStatus> peer_rx;
  Received<msg::SimControl> control_rx;
  std::uint64_t state_seen = 0, estimate_seen = 0, reference_seen = 0, peer_seen = 0, control_seen = 0;
  bool have_state = false, have_estimate = false, have_reference = false;

  convert::PlantStateData state;
  convert::EstimateData estimate;
  convert::ReferenceData reference;
  msg::ControlCommand command_msg;
  msg::ControllerStatus status_msg;
  bool armed = false;
  std::uint32_t epoch = 0;
  std::uint64_t last_k = 0;
  bool acted_on_newest = true;
  std::map<std::string, std::pair<int, std::int64_t>> peers;  // id -> (strength, last seen ns)

  std::uint64_t commands = 0, rejected = 0, stale_skips = 0, estimate_late = 0, write_failures = 0;
  RateLimitedLog reject_log{std::chrono::seconds(1)};

  Impl(const ControllerConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c), scenario(s), common(o), mode(o.clock_mode()), h(s.control_period), nominal(s.model),
        controller(control::make_controller(c.law, nominal, s.controller)),
        participant(o.participant(cfg.id)),
        state_reader(participant, mode, &waker, ReaderMode::kLatest),
        estimate_reader(participant, mode, &waker, ReaderMode::kLatest),
        reference_reader(participant, mode, &waker, ReaderMode::kLatest),
        peer_reader(participant, mode, &waker, ReaderMode::kLatest),
        control_reader(participant, mode, &waker, ReaderMode::kLatest),
        command_writer(participant, mode, {}, c.strength, &waker),
        status_writer(participant, mode) {
    command_msg.controller_id(cfg.id);
    command_msg.law(control::to_string(cfg.law));
    status_msg.controller_id(cfg.id);
    status_msg.law(control::to_string(cfg.law));
  }

  void reject(const char* what, const std::string& why) {
    ++rejected;
    if (reject_log.allow()) spdlog::warn("rejected {}: {}", what, why);
  }

  void poll_inputs() {
    std::string error;
    if (state_reader.take_newer(&state_rx, &state_seen)) {
      convert::PlantStateData d;
      if (convert::from_msg(state_rx.sample, &d, &error)) {
        // A republished state (same seq: the plant is paused or waiting for its first command)
        // is acted on too: the last command is sent again (see act()).
        const bool newer = !have_state || state_rx.sample.header().epoch() != epoch ||
                           state_rx.sample.header().seq() >= last_k || !armed;
        state = d;
        have_state = true;
        if (newer) acted_on_newest = false;
      } else {
        reject("state", error);
      }
    }
    if (estimate_reader.take_newer(&estimate_rx, &estimate_seen)) {
      if (convert::from_msg(estimate_rx.sample, &estimate, &error)) {
        have_estimate = true;
      } else {
        have_estimate = false;
        reject("estimate", error);
      }
    }
    if (reference_reader.take_newer(&reference_rx, &reference_seen)) {
      if (convert::from_msg(reference_rx.sample, &reference, &error)) {
        have_reference = true;
      } else {
        have_reference = false;
        reject("reference", error);
      }
    }
    while (peer_reader.take_newer(&peer_rx, &peer_seen)) {
      if (peer_rx.sample.controller_id().to_string() != cfg.id) {
        peers[peer_rx.sample.controller_id().to_string()] = {peer_rx.sample.strength(), peer_rx.receive_ns};
      }
    }
  }

  bool is_active() const {
    const std::int64_t now = runtime::monotonic_ns();
    for (const auto& [id, p] : peers) {
      if (p.first > cfg.strength && now - p.second < static_cast<std::int64_t>(cfg.peer_timeout * 1e9)) return false;
    }
    return true;
  }

  /// Whether the inputs for the newest state are ready (see node.h).
  bool ready() const {
    if (!have_state || acted_on_newest || !have_reference || !have_estimate) return false;
    const auto& sh = state_rx.sample.header();
    const std::uint64_t k = sh.seq();
    if (mode == ClockMode::kLockstep) {
      return estimate_rx.sample.header().state_seq() == k && reference_rx.sample.header().state_seq() == k &&
             estimate_rx.sample.header().epoch() == sh.epoch() && reference_rx.sample.header().epoch() == sh.epoch();
    }
    if (estimate_rx.sample.header().state_seq() == k && estimate_rx.sample.header().epoch() == sh.epoch()) return true;
    return runtime::monotonic_ns() - state_rx.receive_ns >= static_cast<std::int64_t>(cfg.estimate_wait * 1e9);
  }

  void act() {
    const auto& sh = state_rx.sample.header();
    const std::uint64_t k = sh.seq();
    acted_on_newest = true;
    if (mode == ClockMode::kRealtime) {
      const double age = (runtime::monotonic_ns() - state_rx.receive_ns) * 1e-9;
      if (age > cfg.max_input_age) {
        ++stale_skips;
        if (reject_log.allow()) {
          spdlog::warn("state {} is {:.1f} ms old on use (this process stalled?): not acting on it", k, age * 1e3);
        }
        return;
      }
      if (estimate_rx.sample.header().state_seq() != k) ++estimate_late;
    }
    double step_h = h;
    if (!armed || sh.epoch() != epoch) {
      epoch = sh.epoch();
      controller->reset(state.t);
      armed = true;
      spdlog::info("armed at t0 = {:.3f} s (epoch {})", state.t, epoch);
    } else if (k > last_k + 1) {
      step_h = static_cast<double>(k - last_k) * h;
    } else if (k <= last_k) {
      // Republished state: nothing new to compute; resend the command computed from it (it
      // may have been lost, and the plant waits for it before closing the loop).
      if (k == last_k && commands > 0) command_writer.write(command_msg);
      return;
    }
    last_k = k;
    const control::ControlInputs in = convert::control_inputs(state, reference, estimate);
    const control::ControlOutput out = controller->step(in, step_h);
    std::string error;
    if (!convert::check_finite(out.u, "u", &error)) {
      // Never publish a non-finite command; the plant would reject it anyway.
      reject("own command", error + " (state " + std::to_string(k) + ")");
      return;
    }
    convert::HeaderFields hf;
    hf.seq = commands;
    hf.epoch = epoch;
    hf.sim_time = state.t;
    hf.source_id = cfg.id;
    hf.state_seq = k;
    hf.estimate_seq = estimate_rx.sample.header().seq();
    hf.reference_seq = reference_rx.sample.header().seq();
    convert::fill_header(hf, &command_msg.header());
    convert::to_msg(out.u, &command_msg);
    bool ok = command_writer.write(command_msg);
    while (!ok && mode == ClockMode::kLockstep && !runtime::stop_requested()) {
      spdlog::warn("command write blocked (a reliable reader is not acknowledging); retrying");
      ok = command_writer.write(command_msg);
    }
    if (!ok) ++write_failures;
    ++commands;

    convert::fill_header(hf, &status_msg.header());
    status_msg.header().seq(commands - 1);
    status_msg.active(is_active());
    status_msg.strength(cfg.strength);
    status_msg.rho(out.rho);
    status_msg.surface_norm(out.surface_norm);
    const bool pt = cfg.law == control::Law::kPtAftsmc;
    status_msg.tc2(pt ? controller->params().Tc2 : 0.0);
    status_msg.tc3(pt ? controller->params().Tc3 : 0.0);
    status_msg.t0(controller->t0());
    convert::to_msg(out.u, &status_msg.u());
    while (!status_writer.write(status_msg)) {
      if (mode == ClockMode::kRealtime || runtime::stop_requested()) break;
    }
  }

  int run() {
    runtime::StartupWait wait(participant);
    wait.require_writer_for(state_reader, "the plant");
    wait.require_writer_for(estimate_reader, "the observer");
    wait.require_writer_for(reference_reader, "the reference");
    wait.require_readers_of(command_writer, "the plant");
    if (!wait.wait(common.startup_timeout, waker)) return 0;
    spdlog::info("{} ({}), strength {}, mode {}", cfg.id, control::to_string(cfg.law), cfg.strength,
                 runtime::to_string(mode));
    while (!runtime::stop_requested()) {
      const auto g = waker.generation();
      if (control_reader.take_newer(&control_rx, &control_seen) &&
          control_rx.sample.command() == msg::SIM_SHUTDOWN) {
        spdlog::info("shutdown requested by '{}'", control_rx.sample.header().source_id().to_string());
        break;
      }
      poll_inputs();
      if (ready()) {
        act();
        continue;
      }
      // Realtime: wake in time for the estimate_wait fallback.
      const auto timeout = (mode == ClockMode::kRealtime && have_state && !acted_on_newest)
                               ? std::chrono::microseconds(std::max<long>(50, static_cast<long>(cfg.estimate_wait * 1e6 / 4)))
                               : std::chrono::microseconds(100000);
      waker.wait_for_change(g, timeout);
    }
    return 0;
  }
};

ControllerNode::ControllerNode(const ControllerConfig& config, const sim::Scenario& scenario,
                               const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}
ControllerNode::~ControllerNode() = default;
int ControllerNode::run() { return impl_->run(); }

std::string ControllerNode::summary() const {
  const Impl& m = *impl_;
  return "commands " + std::to_string(m.commands) + " (write failures " + std::to_string(m.write_failures) +
         "), inputs rejected " + std::to_string(m.rejected) + ", stale states skipped " +
         std::to_string(m.stale_skips) + ", acted before the estimate " + std::to_string(m.estimate_late) +
         "; deadline misses: command (writer) " + std::to_string(m.command_writer.deadline_missed()) +
         ", state (reader) " + std::to_string(m.state_reader.deadline_missed()) + ", estimate (reader) " +
         std::to_string(m.estimate_reader.deadline_missed());
}

}  // namespace skyarm::components
