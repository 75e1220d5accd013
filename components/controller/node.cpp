#include "components/controller/node.h"

#include <cmath>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

#include <spdlog/spdlog.h>

#include "common/config/yaml_reader.h"
#include "common/convert/convert.h"
#include "common/runtime/clock.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"
#include "common/supervision/failover_policy.h"
#include "common/supervision/law_schedule.h"
#include "common/supervision/stall_watch.h"
#include "components/common/node_util.h"

namespace skyarm::components {

using runtime::ClockMode;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;
using runtime::Writer;

ControllerConfig ControllerConfig::load(const std::string& path) {
  ControllerConfig c;
  config::YamlReader r(path);
  auto ctl = r.section("controller");
  std::string law = control::to_string(c.law);
  ctl.string("law", &law, {"ftsmc", "aftsmc", "pt-aftsmc"});
  c.law = *control::parse_law(law);
  ctl.string("id", &c.id);
  ctl.integer("strength", &c.strength, 0, 1 << 30);
  ctl.boolean("shadow", &c.shadow);
  ctl.finish();
  auto rt = r.section("realtime");
  rt.number("estimate_wait", &c.estimate_wait, config::YamlReader::non_negative());
  rt.number("max_input_age", &c.max_input_age, config::YamlReader::positive());
  rt.number("peer_timeout", &c.peer_timeout, config::YamlReader::positive());
  rt.number("stall_recovery", &c.stall_recovery, config::YamlReader::non_negative());
  rt.number("stall_after", &c.stall_after, config::YamlReader::positive());
  rt.number("takeover_confirm", &c.takeover_confirm, config::YamlReader::positive());
  rt.finish();
  if (c.takeover_confirm >= c.peer_timeout) {
    throw config::ConfigError(path, "realtime.takeover_confirm",
                              "= " + std::to_string(c.takeover_confirm) + ": must be < realtime.peer_timeout (" +
                                  std::to_string(c.peer_timeout) + ")");
  }
  auto comp = r.section("compensation");  // latency compensation (compensation.h)
  comp.boolean("enabled", &c.compensation.enabled);
  comp.integer("substeps", &c.compensation.substeps, 1, 100);
  comp.integer("max_horizon", &c.compensation.max_horizon, 0, 10000);
  comp.integer("age_window", &c.compensation.age_window, 1, 10000);
  comp.finish();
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
  ControllerCompensation compensation{cfg.compensation, nominal, h};  // latency compensation (off: the paper's law)

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  // The event-driven hot path (realtime): the state and estimate listeners run on_input(),
  // which acts as soon as the state and the estimate computed from it are both there (and a
  // reference segment is in force at the time it evaluates eta_d); the loop handles switch
  // requests, stalls, shutdown and the estimate_wait fallback.
  // step_mutex guards everything below the readers; `live` is false until run() starts the
  // loop and after it ends.
  std::mutex step_mutex;
  bool live = false;
  // Every peer's newest status, as the peer reader's listener took them (peer_hook): several
  // controllers share the status topic, and the reader's latch keeps only the newest sample of
  // any of them, which is most often this controller's own. Declared before the reader.
  struct PeerSeen {
    std::string law;
    int strength = 0;
    std::int64_t receive_ns = 0;
    bool fresh = false;  // not yet given to the policy
  };
  std::mutex peer_mutex;
  std::map<std::string, PeerSeen, std::less<>> peer_inbox;
  runtime::Participant participant;
  runtime::ConfigAnnouncement config_announcement;  // first: see config_consensus.h
  Reader<msg::PlantState> state_reader;
  Reader<msg::DisturbanceEstimate> estimate_reader;
  Reader<msg::ReferenceSegment> reference_reader;
  Reader<msg::ControllerStatus> peer_reader;
  Reader<msg::SimControl> control_reader;
  Reader<msg::SwitchRequest> switch_reader;
  Writer<msg::ControlCommand> command_writer;
  Writer<msg::ControllerStatus> status_writer;

  Received<msg::PlantState> state_rx;
  Received<msg::DisturbanceEstimate> estimate_rx;
  Received<msg::SimControl> control_rx;
  std::uint64_t state_seen = 0, estimate_seen = 0, control_seen = 0;
  bool have_state = false, have_estimate = false;

  convert::PlantStateData state;
  convert::EstimateData estimate;
  // The reference (node.h "Reference"): the segments received, the plant's time base, and
  // eta_d at reference_time for the step being computed.
  std::vector<msg::ReferenceSegment> segment_rx;
  sim::ReferenceTrack track;
  sim::PlantTimeBase time_base;
  sim::ReferencePoint reference;
  double reference_time = std::nan("");
  std::uint64_t reference_seq = msg::kNoInput;
  msg::ControlCommand command_msg;
  msg::ControllerStatus status_msg;
  supervision::LawSchedule schedule;           // when the law runs, over which interval
  bool acted_on_newest = true;
  // Hot swap (node.h "Hot swap").
  supervision::FailoverPolicy policy;          // peers, strength, who may write (docs/failover.md)
  int strength = 0;                            // current OWNERSHIP_STRENGTH of command_writer
  bool writing = true;                         // the last decision let it write
  std::uint64_t withheld = 0;                  // commands computed and not written (standby of another law)
  std::vector<msg::SwitchRequest> requests;
  std::uint64_t switch_request_id = msg::kNoInput;
  std::uint32_t stalls = 0;
  supervision::StallWatch stall_watch{seconds(cfg.stall_after), seconds(cfg.stall_recovery)};
  bool owner = false;                          // the plant's newest state applied our command
  double contract_t0 = 0.0;                    // status t0: arm or takeover time
  double takeover_time = -1.0;
  std::uint64_t switches = 0, takeovers = 0, demotions = 0, idle_steps = 0;
  const std::int64_t estimate_wait_ns = seconds(cfg.estimate_wait).count();
  // When the loop thread wakes by itself next (monotonic ns; step_mutex). Realtime, between
  // states: at the next state's estimate_wait fallback as predicted from the last state's
  // arrival, so that a state whose estimate is on time wakes no thread but the listeners' (the
  // listener notifies only when the loop would wake after the fallback is due).
  std::int64_t loop_wake_ns = 0;

  std::uint64_t commands = 0, rejected = 0, stale_skips = 0, estimate_late = 0, write_failures = 0;
  RateLimitedLog reject_log{std::chrono::seconds(1)};

  Impl(const ControllerConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c), scenario(s), common(o), mode(o.clock_mode()), h(s.control_period), nominal(s.model),
        controller(control::make_controller(c.law, nominal, s.controller)),
        participant(o.participant(cfg.id)),
        config_announcement(participant, mode, cfg.id, config::EffectiveConfig::of(s, runtime::to_string(mode))),
        state_reader(participant, mode, &waker, ReaderMode::kLatest, {}, input_hook()),
        estimate_reader(participant, mode, &waker, ReaderMode::kLatest, {}, input_hook()),
        reference_reader(participant, mode, &waker, ReaderMode::kQueue),
        // No wake-up of the loop per status (every controller's, its own included, 1 kHz each):
        // peer_hook files them, and poll_inputs() hands them to the policy at the next input.
        peer_reader(participant, mode, &waker, ReaderMode::kLatest, {}, [] {}, peer_hook()),
        control_reader(participant, mode, &waker, ReaderMode::kLatest),
        switch_reader(participant, mode, &waker, ReaderMode::kQueue),
        command_writer(participant, mode, {}, c.strength, &waker),
        status_writer(participant, mode),
        schedule(c.shadow, s.control_period),
        policy(c.id, control::to_string(c.law), c.strength, failover_config(c)) {
    command_msg.controller_id(cfg.id);
    command_msg.law(control::to_string(cfg.law));
    status_msg.controller_id(cfg.id);
    status_msg.law(control::to_string(cfg.law));
    strength = c.strength;
  }

  /// Realtime: the inputs' listeners run on_input(). Lockstep: the loop does, since a reliable
  /// write may block until acknowledged, and acknowledgments may arrive on that listener thread.
  std::function<void()> input_hook() {
    if (mode != ClockMode::kRealtime) return {};
    return [this] { on_input(); };
  }

  /// Listener thread: a state or an estimate was latched.
  void on_input() {
    std::lock_guard<std::mutex> lock(step_mutex);
    if (!live) return;
    const supervision::Duration now = now_d();
    // The loop is overdue by more than stall_after: this process was stopped or starved, and
    // the loop, not a listener, decides what is stale (on_stall).
    if (stall_watch.overdue(now)) {
      waker.notify();
      return;
    }
    if (stall_watch.recovering(now)) return;
    poll_inputs();
    if (ready()) {
      act();
    } else if (have_state && !acted_on_newest && loop_wake_ns > state_rx.receive_ns + estimate_wait_ns) {
      waker.notify();  // the loop acts at the estimate_wait fallback, and plans to wake after it
    }
  }

  static supervision::FailoverConfig failover_config(const ControllerConfig& c) {
    supervision::FailoverConfig f;
    f.peer_timeout = seconds(c.peer_timeout);
    f.confirm_time = seconds(c.takeover_confirm);
    return f;
  }
  static supervision::Duration seconds(double s) {
    // Clamped: a non-finite or negative age from the wire is not a duration.
    if (!(s >= 0.0)) s = 0.0;
    return runtime::from_seconds(std::min(s, 3600.0));
  }
  static supervision::Duration now_d() { return supervision::Duration(runtime::monotonic_ns()); }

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
        const bool newer =
            !have_state || schedule.acts_on(state_rx.sample.header().seq(), state_rx.sample.header().epoch());
        state = d;
        have_state = true;
        const auto& h = state_rx.sample.header();
        time_base.on_state(h.epoch(), h.seq(), h.publish_time_ns(), h.sim_time());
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
    segment_rx.clear();
    reference_reader.take_all(&segment_rx);
    for (const auto& m : segment_rx) {
      sim::ReferenceSegment seg;
      if (!convert::from_msg(m, &seg, &error) || !track.add(std::move(seg))) {
        reject("reference segment", error);
      } else {
        spdlog::info("reference segment {} from '{}': in force from t = {:.3f} s", m.header().seq(),
                     m.header().source_id().to_string(), m.t_start());
      }
    }
    std::lock_guard<std::mutex> lock(peer_mutex);
    for (auto& [id, p] : peer_inbox) {
      if (!p.fresh) continue;
      p.fresh = false;
      policy.on_peer(id, p.law, p.strength, supervision::Duration(p.receive_ns));
    }
  }

  /// Listener thread: notes a peer status in peer_inbox (allocates only for a new controller).
  Reader<msg::ControllerStatus>::SampleHook peer_hook() {
    return [this](const msg::ControllerStatus& status, std::int64_t receive_ns) {
      const std::string_view id(status.controller_id().c_str());
      if (id == cfg.id) return;  // its own status, delivered to its own reader
      std::lock_guard<std::mutex> lock(peer_mutex);
      auto it = peer_inbox.find(id);
      if (it == peer_inbox.end()) it = peer_inbox.emplace(std::string(id), PeerSeen{}).first;
      it->second.law.assign(status.law().c_str());
      it->second.strength = status.strength();
      it->second.receive_ns = std::max(it->second.receive_ns, receive_ns);
      it->second.fresh = true;
    };
  }

  /// No controller with a higher strength published a status within peer_timeout (+ `extra_ns`).
  bool strongest() const { return policy.strongest(now_d()); }

  /// Active = the plant applies our commands (its newest state's applied_controller); before
  /// the plant applied anything: the strongest live controller.
  bool is_active() const {
    const std::string applied = state_rx.sample.applied_controller().to_string();
    if (have_state && !applied.empty() && applied != "safe_action") return owner;
    return strongest();
  }

  /// Changes the command writer's OWNERSHIP_STRENGTH with step_mutex released (`lock` holds it
  /// on entry and on return): DataWriter::set_qos re-pairs the writer with every local reader
  /// and takes their locks, which the input listeners hold while they wait for step_mutex.
  bool set_strength_unlocked(std::unique_lock<std::mutex>& lock, int value) {
    lock.unlock();
    const bool ok = command_writer.set_strength(value);
    lock.lock();
    return ok;
  }

  /// Switch requests naming this controller: become the strongest (max known strength + 1).
  void handle_switch_requests(std::unique_lock<std::mutex>& lock) {
    requests.clear();
    if (switch_reader.take_all(&requests) == 0) return;
    for (const auto& r : requests) {
      if (r.controller_id().to_string() != cfg.id) {
        spdlog::info("switch request {}: '{}' is made the owner (this controller keeps strength {})",
                     r.request_id(), r.controller_id().to_string(), strength);
        continue;
      }
      switch_request_id = r.request_id();
      ++switches;
      const int top = policy.max_known_strength();
      policy.on_switch_request();  // may write while the strongest (failover_policy.h rule 2)
      if (policy.above_all_known()) {
        spdlog::info("switch request {}: already the strongest (strength {})", r.request_id(), strength);
      } else if (top >= (1 << 30)) {
        reject("switch request", "strength would exceed 2^30");
      } else if (set_strength_unlocked(lock, top + 1)) {
        spdlog::info("switch request {} from '{}': strength {} -> {}", r.request_id(),
                     r.header().source_id().to_string(), strength, top + 1);
        strength = top + 1;
        policy.set_strength(strength);
      } else {
        reject("switch request", "set_strength(" + std::to_string(top + 1) + ") failed");
      }
    }
  }

  /// The loop did not run for longer than it asked to wait plus stall_after: this process was
  /// stopped (SIGSTOP) or starved. Everything it holds is stale: drop it, stay silent for
  /// stall_recovery, and if it owned the command stream, step below the strongest other live
  /// controller (which took over at its DEADLINE) so that it does not take the aircraft back.
  void on_stall(supervision::Duration stalled, std::unique_lock<std::mutex>& lock) {
    // Before its first command (start-up: discovery, first samples) a slow loop holds nothing
    // that could reach the plant: not a stall that matters.
    if (commands == 0) return;
    ++stalls;
    const supervision::Duration now = now_d();
    stall_watch.recover_from(now);
    // Demote only if the plant said it applied our commands (not the start-up strength guess).
    const bool was_active = owner;
    have_state = have_estimate = false;
    acted_on_newest = true;
    owner = false;
    schedule.resync();
    const int below = policy.strongest_live_peer(now, stalled);
    spdlog::warn("stalled for {:.1f} ms (SIGSTOP or starvation): inputs dropped, silent for {:.0f} ms{}",
                 std::chrono::duration<double, std::milli>(stalled).count(), cfg.stall_recovery * 1e3,
                 was_active ? " (it was the active controller)" : "");
    if (was_active && below >= 0 && below <= strength) {
      const int lowered = std::max(0, below - 1);
      if (set_strength_unlocked(lock, lowered)) {
        ++demotions;
        spdlog::warn("stale owner: strength {} -> {} (below the controller that took over; "
                     "`skyarm switch {}` makes it active again)", strength, lowered, cfg.id);
        strength = lowered;
        policy.set_strength(strength);
      }
    }
  }

  /// The sim time at which the law compares its state with eta_d (docs/algorithm.md, "Timing
  /// inputs"): lockstep, the state's own t_k; realtime, this process's current time on the
  /// plant's time base.
  double reference_now() const {
    return mode == ClockMode::kLockstep ? state.t : time_base.now(runtime::wall_ns());
  }

  /// Whether the inputs for the newest state are ready (see node.h).
  bool ready() const {
    if (!have_state || acted_on_newest || !have_estimate || track.at(reference_now()) == nullptr) return false;
    const auto& sh = state_rx.sample.header();
    const std::uint64_t k = sh.seq();
    if (mode == ClockMode::kLockstep) {
      return estimate_rx.sample.header().state_seq() == k && estimate_rx.sample.header().epoch() == sh.epoch();
    }
    if (estimate_rx.sample.header().state_seq() == k && estimate_rx.sample.header().epoch() == sh.epoch()) return true;
    return runtime::monotonic_ns() - state_rx.receive_ns >= estimate_wait_ns;
  }

  void act() {
    const auto& sh = state_rx.sample.header();
    const std::uint64_t k = sh.seq();
    acted_on_newest = true;
    if (mode == ClockMode::kRealtime) {
      const double age = runtime::to_seconds(runtime::monotonic_ns() - state_rx.receive_ns);
      if (age > cfg.max_input_age) {
        ++stale_skips;
        if (reject_log.allow()) {
          spdlog::warn("state {} is {:.1f} ms old on use (this process stalled?): not acting on it", k, age * 1e3);
        }
        return;
      }
      if (estimate_rx.sample.header().state_seq() != k) ++estimate_late;
    }
    update_owner();
    using Action = supervision::LawSchedule::Action;
    const supervision::LawSchedule::Step step = schedule.on_state(k, sh.epoch(), cfg.shadow || strongest());
    if (step.started) spdlog::info("no shadow: starting the law at t = {:.3f} s (strongest live controller)", state.t);
    if (step.stopped) spdlog::info("no shadow: a stronger controller is live; law stopped at t = {:.3f} s", state.t);
    if (step.action == Action::kIdle) {
      ++idle_steps;
      publish_status(nullptr, sh);
      return;
    }
    if (step.action == Action::kResend) {
      // Republished state: nothing new to compute; resend the command computed from it (it
      // may have been lost, and the plant waits for it before closing the loop).
      if (step.same && commands > 0 && writing) command_writer.write(command_msg);
      return;
    }
    if (step.action == Action::kArm) {
      controller->reset(state.t);
      contract_t0 = state.t;
      spdlog::info("armed at t0 = {:.3f} s (epoch {})", state.t, schedule.epoch());
    }
    reference_time = reference_now();
    const sim::ReferenceSegment* segment = track.at(reference_time);
    if (segment == nullptr || !track.evaluate(reference_time, &reference)) return;  // (ready() checked it)
    reference_seq = segment->seq;
    const control::ControlInputs in = compensation.inputs(state, k, sh.epoch(), state_rx.sample.applied_command_age(),
                                                          reference, reference_time, estimate);
    const control::ControlOutput out = controller->step(in, step.h);
    compensation.record_sent(out.u);  // the commands in flight, for the next predictions
    std::string error;
    if (!convert::check_finite(out.u, "u", &error)) {
      // Never publish a non-finite command; the plant would reject it anyway.
      reject("own command", error + " (state " + std::to_string(k) + ")");
      return;
    }
    convert::HeaderFields hf;
    hf.seq = commands;
    hf.epoch = schedule.epoch();
    hf.sim_time = state.t;
    hf.source_id = cfg.id;
    hf.state_seq = k;
    hf.estimate_seq = estimate_rx.sample.header().seq();
    hf.reference_seq = reference_seq;
    convert::fill_header(hf, &command_msg.header());
    convert::to_msg(out.u, &command_msg);
    if (mode == ClockMode::kRealtime &&
        runtime::monotonic_ns() - state_rx.receive_ns > runtime::from_seconds(cfg.max_input_age).count()) {
      ++stale_skips;  // stalled between the age check above and here: never publish it
      return;
    }
    if (mode == ClockMode::kRealtime && !may_write()) {
      ++withheld;  // standby of another law beside a live owner: computed (shadow), not written
      ++commands;
      publish_status(&out, sh);
      return;
    }
    bool ok = command_writer.write(command_msg);
    while (!ok && mode == ClockMode::kLockstep && !runtime::stop_requested()) {
      spdlog::warn("command write blocked (a reliable reader is not acknowledging); retrying");
      ok = command_writer.write(command_msg);
    }
    if (!ok) ++write_failures;
    ++commands;

    publish_status(&out, sh);
  }

  /// The failover policy's verdict for the newest state (docs/failover.md); logs when it starts
  /// or stops writing.
  bool may_write() {
    const supervision::Decision d = policy.decide(state_rx.sample.applied_controller().to_string(),
                                                  seconds(state_rx.sample.applied_command_age()), now_d());
    if (d.write != writing) {
      spdlog::info("{} at t = {:.3f} s ({}; owner '{}', applied command age {:.1f} ms)",
                   d.write ? "writing commands" : "withholding commands", state.t, supervision::to_string(d.reason),
                   state_rx.sample.applied_controller().to_string(), state_rx.sample.applied_command_age() * 1e3);
    }
    writing = d.write;
    return d.write;
  }

  /// The plant's newest state says whose command it applied: a change to us is a takeover,
  /// which re-arms the contract at the time the plant started applying our command (t - h).
  /// rho and the rest of the law's state are kept (bumpless: node.h "Hot swap").
  void update_owner() {
    const bool now_owner = state_rx.sample.applied_controller().to_string() == cfg.id;
    if (now_owner && !owner) {
      ++takeovers;
      takeover_time = std::max(0.0, state.t - h);
      if (schedule.armed() && schedule.running()) {
        contract_t0 = takeover_time;
        spdlog::info("took over the command stream at t = {:.3f} s: contract re-armed (t0 = {:.3f} s{}), rho {:.4g} kept",
                     state.t, contract_t0,
                     control::to_string(cfg.law) == std::string("pt-aftsmc") ? ", promise by t0 + Tc2 + Tc3" : "",
                     status_msg.rho());
      }
    }
    owner = now_owner;
  }

  /// ControllerStatus for state `sh` (every step, also idle: peers and `skyarm switch` see it).
  /// `out` null: the law did not run (no-shadow standby).
  void publish_status(const control::ControlOutput* out, const msg::SampleHeader& sh) {
    convert::HeaderFields hf;
    hf.seq = status_writer.written();
    hf.epoch = sh.epoch();
    hf.sim_time = state.t;
    hf.source_id = cfg.id;
    hf.state_seq = sh.seq();
    hf.estimate_seq = estimate_rx.sample.header().seq();
    hf.reference_seq = reference_seq;
    convert::fill_header(hf, &status_msg.header());
    status_msg.active(is_active());
    status_msg.strength(strength);
    if (out) {
      status_msg.rho(out->rho);
      status_msg.surface_norm(out->surface_norm);
      convert::to_msg(out->u, &status_msg.u());
    }
    const bool pt = cfg.law == control::Law::kPtAftsmc;
    status_msg.tc2(pt ? controller->params().Tc2 : 0.0);
    status_msg.tc3(pt ? controller->params().Tc3 : 0.0);
    status_msg.t0(contract_t0);
    status_msg.shadow(cfg.shadow);
    status_msg.computing(out != nullptr);
    status_msg.switch_request_id(switch_request_id);
    status_msg.stalls(stalls);
    status_msg.takeover_time(takeover_time);
    status_msg.reference_time(out ? reference_time : std::nan(""));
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
    // A gap of stall_after (50 ms) past the requested wait: 20 ms (max_input_age) fired on
    // plain CPU starvation with eight 1 kHz processes on 2 cores and demoted a healthy owner;
    // states older than max_input_age are still never acted on (act()), and the plant rejects
    // commands from states older than its stale.hold_after (50 ms).
    // Idle waits are capped at max_input_age / 2, so that a stall is always seen as the loop
    // not having run (node.h "Stalls").
    const long idle_wait_us = std::max<long>(1000, static_cast<long>(cfg.max_input_age * 1e6 / 2));
    std::unique_lock<std::mutex> lock(step_mutex);
    live = true;
    while (!runtime::stop_requested()) {
      const auto g = waker.generation();
      const supervision::Duration top = now_d();
      if (const auto stalled = stall_watch.top(top); stalled && mode == ClockMode::kRealtime) on_stall(*stalled, lock);
      if (control_reader.take_newer(&control_rx, &control_seen) &&
          control_rx.sample.command() == msg::SIM_SHUTDOWN) {
        spdlog::info("shutdown requested by '{}'", control_rx.sample.header().source_id().to_string());
        break;
      }
      handle_switch_requests(lock);
      poll_inputs();
      if (mode == ClockMode::kRealtime && stall_watch.recovering(top)) {
        // Recovering from a stall: drain what piled up, act on nothing.
        have_state = have_estimate = false;
        acted_on_newest = true;
      } else if (ready()) {
        act();
        continue;
      }
      // Realtime: a state waits for its estimate; wake once, when the estimate_wait fallback
      // is due (the estimate's listener acts before that if the estimate comes).
      std::chrono::nanoseconds timeout = std::chrono::microseconds(mode == ClockMode::kRealtime ? idle_wait_us : 100000);
      if (mode == ClockMode::kRealtime && have_state) {
        const std::int64_t now_ns = runtime::monotonic_ns();
        const std::int64_t due = state_rx.receive_ns + estimate_wait_ns - now_ns;
        if (!acted_on_newest) {
          timeout = std::chrono::nanoseconds(std::max<std::int64_t>(due, 20000));
        } else if (const std::int64_t next = due + runtime::from_seconds(h).count(); next > 20000) {
          timeout = std::min(timeout, std::chrono::nanoseconds(next));  // the next state's fallback
        }
      }
      loop_wake_ns = runtime::monotonic_ns() + timeout.count();
      stall_watch.waiting(timeout);
      lock.unlock();
      waker.wait_for_change(g, timeout);
      lock.lock();
    }
    live = false;  // no listener acts from here on (the writers go before the readers)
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
         "), " + (m.cfg.shadow ? "shadow" : "no shadow") + ", strength " + std::to_string(m.strength) +
         ", switch requests " + std::to_string(m.switches) + ", takeovers " + std::to_string(m.takeovers) +
         ", commands withheld " + std::to_string(m.withheld) +
         ", stalls " + std::to_string(m.stalls) + ", demotions " + std::to_string(m.demotions) +
         ", idle steps " + std::to_string(m.idle_steps) + ", inputs rejected " + std::to_string(m.rejected) + ", stale states skipped " +
         std::to_string(m.stale_skips) + ", acted before the estimate " + std::to_string(m.estimate_late) +
         "; deadline misses: command (writer) " + std::to_string(m.command_writer.deadline_missed()) +
         ", state (reader) " + std::to_string(m.state_reader.deadline_missed()) + ", estimate (reader) " +
         std::to_string(m.estimate_reader.deadline_missed());
}

}  // namespace skyarm::components
