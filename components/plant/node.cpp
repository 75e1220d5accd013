#include "components/plant/node.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <set>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/config/yaml_reader.h"
#include "common/control/safe_action.h"
#include "common/runtime/clock.h"
#include "common/runtime/config_consensus.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"
#include "common/supervision/handover.h"
#include "common/supervision/plant_supervisor.h"
#include "components/common/node_util.h"

namespace skyarm::components {

using dynamics::VectorN;
using runtime::ClockMode;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;
using runtime::Writer;

PlantConfig PlantConfig::load(const std::string& path) {
  PlantConfig c;
  config::YamlReader r(path);
  auto plant = r.section("plant");
  plant.number("duration", &c.duration);
  plant.number("status_period", &c.status_period, config::YamlReader::positive());
  plant.boolean("publish_acceleration", &c.publish_acceleration);
  plant.integer("min_state_readers", &c.min_state_readers, 0, 64);
  plant.integer("min_truth_readers", &c.min_truth_readers, 0, 64);
  plant.string("source_id", &c.source_id);
  plant.string("config_mismatch", &c.config_mismatch, {"refuse", "warn"});
  plant.finish();
  auto stale = r.section("stale");
  stale.number("hold_after", &c.hold_after, config::YamlReader::positive());
  stale.number("safe_after", &c.safe_after, config::YamlReader::positive());
  stale.finish();
  if (c.safe_after <= c.hold_after) {
    throw config::ConfigError(path, "stale.safe_after",
                              "= " + std::to_string(c.safe_after) +
                                  ": must be > stale.hold_after (" + std::to_string(c.hold_after) + ")");
  }
  auto safe = r.section("safe");
  std::vector<double> damping(c.damping.data(), c.damping.data() + dynamics::kDof);
  safe.vector("damping", &damping, dynamics::kDof, config::YamlReader::non_negative());
  for (int i = 0; i < dynamics::kDof; ++i) c.damping[i] = damping[static_cast<std::size_t>(i)];
  safe.finish();
  auto lockstep = r.section("lockstep");
  lockstep.number("command_timeout", &c.command_timeout, config::YamlReader::positive());
  lockstep.number("republish_after", &c.republish_after, config::YamlReader::positive());
  lockstep.finish();
  if (c.republish_after >= c.command_timeout) {
    throw config::ConfigError(path, "lockstep.republish_after",
                              "= " + std::to_string(c.republish_after) + ": must be < lockstep.command_timeout (" +
                                  std::to_string(c.command_timeout) + ")");
  }
  auto hotswap = r.section("hotswap");
  hotswap.number("request_window", &c.request_window, config::YamlReader::positive());
  hotswap.number("blend_time", &c.blend_time, config::YamlReader::non_negative());
  hotswap.finish();
  r.finish();
  return c;
}

namespace {
constexpr std::size_t kRing = 8192;  // publish times kept for loop latency (8 s at 1 kHz)

const char* mode_name(msg::PlantMode m) {
  switch (m) {
    case msg::PLANT_NORMAL: return "NORMAL";
    case msg::PLANT_HOLDING: return "HOLDING";
    case msg::PLANT_SAFE: return "SAFE";
  }
  return "?";
}
}  // namespace

struct PlantNode::Impl {
  PlantConfig cfg;
  sim::Scenario scenario;
  runtime::CommonOptions common;
  ClockMode mode;
  double h;
  long last_k;  // K: last step index (-1: unbounded)
  config::EffectiveConfig own_config;  ///< what it publishes and compares the others with

  dynamics::Model nominal;
  dynamics::Model true_model;
  dynamics::Plant plant;
  dynamics::DynamicsTerms terms;

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  runtime::Participant participant;
  runtime::ConfigAnnouncement config_announcement;  // first: see config_consensus.h
  runtime::ConfigCheck config_check;
  std::set<std::string> fenced;  ///< controllers whose configuration differs (refuse: commands rejected)
  Writer<msg::PlantState> state_writer;
  Writer<msg::PlantTruth> truth_writer;
  Writer<msg::PlantStatus> status_writer;
  Writer<msg::SimControl> control_writer;
  Reader<msg::ControlCommand> command_reader;
  Reader<msg::SimControl> control_reader;
  Reader<msg::SwitchRequest> switch_reader;

  // Loop state.
  long k = 0;
  std::uint32_t epoch = 0;
  bool paused = false;
  bool shutdown_received = false;
  msg::PlantState state_msg;
  msg::PlantTruth truth_msg;
  msg::PlantStatus status_msg;
  Received<msg::ControlCommand> cmd_rx;
  std::uint64_t cmd_seen = 0;
  std::uint64_t control_seen = 0;
  Received<msg::SimControl> control_rx;

  // The command being applied: the gate's good command (its state and arrival), its payload.
  supervision::CommandGate gate;
  VectorN u_good = VectorN::Zero();
  std::uint64_t u_good_seq = msg::kNoInput;
  std::uint64_t last_rejected_state_seq = msg::kNoInput;
  std::string u_good_controller;
  double applied_age = 0.0;
  std::uint64_t applied_seq = msg::kNoInput;
  std::string applied_controller;
  msg::PlantMode plant_mode = msg::PLANT_NORMAL;

  // Counters.
  std::uint64_t steps = 0;
  std::uint64_t applied = 0;
  std::uint64_t rejected = 0;
  std::uint64_t rejected_size = 0, rejected_epoch = 0, rejected_order = 0, rejected_stale = 0, rejected_config = 0;
  std::uint64_t safe_steps = 0, holding_steps = 0;
  stats::LatencyHistogram loop_latency;
  stats::LatencyHistogram command_age;
  std::array<std::int64_t, kRing> publish_ns{};
  std::array<std::uint64_t, kRing> publish_seq{};
  RateLimitedLog reject_log{std::chrono::seconds(1)};
  double diverged_at = -1.0;  ///< sim time of the first non-finite plant state (< 0: none)
  std::uint64_t republished = 0;  ///< lockstep: states sent again (no command within republish_after)
  RateLimitedLog republish_log{std::chrono::seconds(1)};
  std::int64_t last_status_ns = 0;
  std::int64_t run_start_ns = 0;
  std::int64_t run_end_ns = 0;
  // The command reader's deadline misses when the loop ended: the controllers fall silent on
  // SIM_SHUTDOWN, and the misses of that silence are not the loop's.
  std::uint64_t command_misses_in_run = 0;
  std::uint64_t timer_skipped = 0;
  std::string timer_lateness;

  // Owner changes and the blend (node.h "Owner changes"; supervision::Handover). A fresh
  // command = a newly taken good command, at the tick that first applies it.
  std::vector<msg::SwitchRequest> switch_scratch;
  supervision::Handover handover;
  bool fresh_pending = false;           // take_command() took a new good command this tick
  bool truth_pending = false;           // truth_msg holds the last state's truth, not yet written
  VectorN last_u = VectorN::Zero();     // the command integrated last (blended, or the safe action)
  bool last_was_safe = false;           // the last step applied the safe action

  Impl(const PlantConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c),
        scenario(s),
        common(o),
        mode(o.clock_mode()),
        h(s.control_period),
        last_k(cfg.duration == 0.0 ? -1
                                   : (cfg.duration < 0 ? s.num_periods()
                                                       : static_cast<long>(std::llround(cfg.duration / h)))),
        own_config(config::EffectiveConfig::of(s, runtime::to_string(mode))),
        nominal(s.model),
        true_model(s.true_model_params()),
        plant(true_model, s.plant, &scenario.disturbance,
              scenario.model_error.external_force == sim::Signal() ? nullptr
                                                                    : &scenario.model_error.external_force),
        participant(o.participant(cfg.source_id)),
        config_announcement(participant, mode, cfg.source_id, own_config),
        config_check(participant, mode, cfg.source_id, own_config, &waker),
        state_writer(participant, mode, {}, -1, &waker),
        truth_writer(participant, mode, {}, -1, &waker),
        status_writer(participant, mode),
        control_writer(participant, mode),
        command_reader(participant, mode, &waker, ReaderMode::kLatest),
        control_reader(participant, mode, &waker, ReaderMode::kLatest),
        switch_reader(participant, mode, nullptr, ReaderMode::kQueue),
        gate(runtime::from_seconds(c.hold_after),
             mode == ClockMode::kRealtime),
        handover({runtime::from_seconds(c.request_window), runtime::from_seconds(c.blend_time),
                  runtime::from_seconds(s.control_period)}) {
    if (mode == ClockMode::kRealtime && last_k < 0 && cfg.duration != 0.0) last_k = s.num_periods();
    reset_plant();
  }

  void reset_plant() {
    dynamics::PlantState init;
    init.t = 0.0;
    init.eta = scenario.initial.eta;
    init.eta_dot = scenario.initial.eta_dot;
    plant.reset(init);
    k = 0;
    gate.reset();
    u_good.setZero();
    u_good_seq = msg::kNoInput;
    applied_seq = msg::kNoInput;
    applied_controller.clear();
    applied_age = 0.0;
    fresh_pending = false;
    handover.reset();
    last_was_safe = false;
  }

  double t_of(long step) const { return static_cast<double>(step) * h; }

  void publish_state() {
    const dynamics::PlantState& st = plant.state();
    const VectorN eta_ddot = plant.measured_acceleration();
    const VectorN& u_prev = plant.last_applied_command();
    convert::PlantStateData d;
    d.t = t_of(k);
    d.eta = st.eta;
    d.eta_dot = st.eta_dot;
    d.has_eta_ddot = cfg.publish_acceleration;
    d.eta_ddot = eta_ddot;
    d.u_applied = u_prev;
    convert::HeaderFields hf;
    hf.seq = static_cast<std::uint64_t>(k);
    hf.epoch = epoch;
    hf.sim_time = d.t;
    hf.source_id = cfg.source_id;
    hf.state_seq = static_cast<std::uint64_t>(k);
    hf.command_seq = applied_seq;
    convert::fill_header(hf, &state_msg.header());
    convert::to_msg(d, &state_msg);
    state_msg.applied_command_seq(applied_seq);
    state_msg.applied_controller(applied_controller);
    state_msg.applied_command_age(applied_age);
    state_msg.saturated(plant.last_step_saturated());

    // Truth: the nominal-model total disturbance, as sim::ClosedLoop records it.
    nominal.evaluate(st.eta, st.eta_dot, &terms);
    const VectorN delta = eta_ddot - terms.acceleration(u_prev);
    convert::fill_header(hf, &truth_msg.header());
    convert::to_msg(delta, &truth_msg);

    const std::int64_t now = runtime::monotonic_ns();
    publish_ns[static_cast<std::size_t>(k) % kRing] = now;
    publish_seq[static_cast<std::size_t>(k) % kRing] = static_cast<std::uint64_t>(k);
    write_or_retry(state_writer, state_msg);
    // Realtime: the truth (for the monitor and the recorders, not the loop) waits for the next
    // tick (flush_truth), so that writing it does not compete for the two cores with the
    // observer and the controller while they answer this state (docs/realtime.md).
    truth_pending = true;
    if (mode != ClockMode::kRealtime) flush_truth();
  }

  /// Writes the truth of the last published state, if not written yet.
  void flush_truth() {
    if (!truth_pending) return;
    truth_pending = false;
    write_or_retry(truth_writer, truth_msg);
  }

  /// Lockstep writers block on a full history and fail after max_blocking_time: retry then
  /// (a reader is slow, not gone). Realtime writers never block.
  template <class T>
  void write_or_retry(Writer<T>& w, T& sample) {
    while (!w.write(sample)) {
      if (mode == ClockMode::kRealtime || runtime::stop_requested()) return;
      spdlog::warn("{}: write blocked (a reliable reader is not acknowledging); retrying", w.topic_name());
    }
  }

  /// Publish time of state `seq` on the monotonic clock, or -1 if out of the ring.
  std::int64_t published_at(std::uint64_t seq) const {
    const std::size_t i = static_cast<std::size_t>(seq % kRing);
    return publish_seq[i] == seq && publish_ns[i] != 0 ? publish_ns[i] : -1;
  }

  void reject(const char* why, const std::string& detail, std::uint64_t* counter) {
    ++rejected;
    last_rejected_state_seq = cmd_rx.sample.header().state_seq();
    ++*counter;
    if (reject_log.allow()) {
      spdlog::warn("rejected command {} from '{}': {} ({} rejected so far)",
                   cmd_rx.sample.header().seq(), cmd_rx.sample.controller_id().to_string(),
                   why + (detail.empty() ? std::string() : ": " + detail), rejected);
    }
  }

  /// Takes the configurations that arrived (node.h "Configuration consistency"): a process
  /// whose configuration differs is logged at error level; under `refuse` a controller's is
  /// fenced (its commands rejected). Returns the mismatches heard of for the first time.
  std::vector<runtime::ConfigVerdict> poll_config() {
    std::vector<runtime::ConfigVerdict> mismatched;
    for (runtime::ConfigVerdict& v : config_check.poll()) {
      if (v.matches) {
        if (fenced.erase(v.source)) spdlog::info("configuration of '{}' now equals the plant's", v.source);
        continue;
      }
      spdlog::error("configuration mismatch: {}", v.describe(cfg.source_id));
      if (cfg.config_mismatch == "refuse") fenced.insert(v.source);
      mismatched.push_back(std::move(v));
    }
    return mismatched;
  }

  /// Checks the newest received command; takes it as the good command if it passes.
  /// Returns true if a new good command was taken.
  bool take_command() {
    if (!command_reader.take_newer(&cmd_rx, &cmd_seen)) return false;
    const auto& hdr = cmd_rx.sample.header();
    supervision::CommandCandidate c;
    c.controller = cmd_rx.sample.controller_id().to_string();
    // A controller not seen before (a new owner): its configuration is checked first.
    if (c.controller != u_good_controller || !gate.have_command()) poll_config();
    const bool is_fenced = !fenced.empty() && fenced.count(c.controller) > 0;
    // Loop latency: state published -> command from that state received (plant clock).
    const std::int64_t pub = published_at(hdr.state_seq());
    if (!is_fenced && pub >= 0 && cmd_rx.receive_ns >= pub) loop_latency.add(runtime::to_seconds(cmd_rx.receive_ns - pub));
    VectorN u;
    if (!convert::from_msg(cmd_rx.sample, &u, &c.invalid) && c.invalid.empty()) c.invalid = "not a command vector";
    c.epoch = hdr.epoch();
    c.state_seq = hdr.state_seq();
    c.received = std::chrono::nanoseconds(cmd_rx.receive_ns);
    if (pub >= 0) c.state_published = std::chrono::nanoseconds(pub);
    const supervision::GateVerdict v = gate.offer(c, epoch, static_cast<std::uint64_t>(k), is_fenced);
    if (!v.taken()) {
      std::uint64_t* counter = &rejected_order;
      switch (v.rejection) {
        case supervision::Rejection::kConfig: counter = &rejected_config; break;
        case supervision::Rejection::kInvalid: counter = &rejected_size; break;
        case supervision::Rejection::kEpoch: counter = &rejected_epoch; break;
        case supervision::Rejection::kStale: counter = &rejected_stale; break;
        default: break;  // unknown state, out of order
      }
      reject(supervision::to_string(v.rejection), v.detail, counter);
      return false;
    }
    u_good = u;
    u_good_seq = hdr.seq();
    u_good_controller = c.controller;
    fresh_pending = true;
    return true;
  }

  /// Keeps the newest switch request (the plant only times the handover it asks for).
  void poll_switch_requests() {
    switch_scratch.clear();
    if (switch_reader.take_all(&switch_scratch) == 0) return;
    const msg::SwitchRequest& r = switch_scratch.back();
    handover.request(r.request_id(), r.controller_id().to_string(),
                     std::chrono::nanoseconds(r.header().publish_time_ns()),
                     std::chrono::nanoseconds(runtime::monotonic_ns()));
    spdlog::info("switch request {} from '{}': make '{}' the owner", r.request_id(),
                 r.header().source_id().to_string(), r.controller_id().to_string());
  }

  /// Called at the tick that applies a fresh command (`now`: the tick's monotonic time, k: the
  /// step it is applied over).
  void on_fresh_applied(std::int64_t now) {
    fresh_pending = false;
    const supervision::Handover::Fresh f =
        handover.fresh(u_good_controller, u_good, gate.good_received(), k, sim_time(k), std::chrono::nanoseconds(now),
                       std::chrono::nanoseconds(runtime::wall_ns()), last_u);
    if (f.opened) {
      const supervision::OwnerChange& c = *f.opened;
      spdlog::info("owner change {}: '{}' -> '{}' at t = {:.3f} s ({}): switch time {:.3f} ms, gap {:.3f} ms "
                   "({} steps), unblended jump {:.4g} (step change so far p50 {:.4g}, p99 {:.4g}), blend {:.0f} ms",
                   handover.count(), c.from, c.to, c.t,
                   c.requested() ? "request " + std::to_string(c.request_id) : std::string("failover"),
                   c.switch_time * 1e3, c.gap * 1e3, c.gap_steps, c.jump, handover.step_change().p50(),
                   handover.step_change().p99(), cfg.blend_time * 1e3);
    }
    if (f.closed) on_change_closed(*f.closed);
  }

  supervision::CommandBlend::Duration sim_time(long step) const { return runtime::from_seconds(t_of(step)); }

  /// A change whose blend is over (or a new change started, or the run ended): published with its
  /// largest applied step as last_switch_jump.
  void on_change_closed(const supervision::OwnerChange& c) {
    spdlog::info("owner change '{}' -> '{}' at t = {:.3f} s blended: largest applied step {:.4g} (unblended jump "
                 "{:.4g}; bound {:.4g} = new owner's step {:.4g} + h / blend time x jump)",
                 c.from, c.to, c.t, c.applied_jump, c.jump, c.bound, c.own_step);
    status_msg.last_switch_from(c.from);
    status_msg.last_switch_to(c.to);
    status_msg.last_switch_request_id(c.request_id);
    status_msg.last_switch_time(c.switch_time);
    status_msg.last_switch_gap(c.gap);
    status_msg.last_switch_jump(c.applied_jump);
    publish_status();
  }

  void set_mode(msg::PlantMode m) {
    if (m == plant_mode) return;
    spdlog::log(m == msg::PLANT_NORMAL ? spdlog::level::info : spdlog::level::warn,
                "mode {} -> {} at t = {:.3f} s", mode_name(plant_mode), mode_name(m), t_of(k));
    plant_mode = m;
    publish_status();
  }

  /// Applies `u` over [t_k, t_(k+1)] and advances k.
  void integrate(const VectorN& u, std::uint64_t seq, const std::string& controller, double age) {
    plant.step(u, h);
    last_u = u;
    last_was_safe = controller == "safe_action";
    applied_seq = seq;
    applied_controller = controller;
    applied_age = age;
    ++steps;
    ++k;
    if (diverged_at < 0.0 && !(plant.state().eta.allFinite() && plant.state().eta_dot.allFinite())) {
      // The plant flies on (its states are published as they are, and every reader rejects
      // them by name); this says once, here, when and why the loop stopped meaning anything.
      diverged_at = t_of(k);
      spdlog::error("the loop diverged: the plant's state is not finite from t = {:.3f} s (step {}); "
                    "the last applied command came from '{}'",
                    diverged_at, k, controller.empty() ? std::string("nobody") : controller);
    }
  }

  void publish_status() {
    convert::HeaderFields hf;
    hf.seq = status_writer.written();
    hf.epoch = epoch;
    hf.sim_time = t_of(k);
    hf.source_id = cfg.source_id;
    hf.state_seq = static_cast<std::uint64_t>(k);
    hf.command_seq = applied_seq;
    convert::fill_header(hf, &status_msg.header());
    status_msg.mode(plant_mode);
    status_msg.steps(steps);
    status_msg.commands_applied(applied);
    status_msg.commands_rejected(rejected);
    status_msg.command_deadline_misses(command_reader.deadline_missed());
    status_msg.loop_latency_p50(loop_latency.p50());
    status_msg.loop_latency_p99(loop_latency.p99());
    status_msg.loop_latency_max(loop_latency.max());
    status_msg.owner(applied_controller);
    status_msg.owner_changes(handover.count());
    status_msg.commands_rejected_stale(rejected_stale);
    status_msg.step_change_p50(handover.step_change().p50());
    status_msg.step_change_p99(handover.step_change().p99());
    status_msg.max_command_gap(runtime::to_seconds(handover.max_gap().count()));
    status_writer.write(status_msg);
    last_status_ns = runtime::monotonic_ns();
  }

  void maybe_status() {
    if (runtime::monotonic_ns() - last_status_ns >= runtime::from_seconds(cfg.status_period).count()) {
      poll_config();  // a process started later
      publish_status();
    }
  }

  /// Handles sim control. Returns true on a reset (the caller republishes state 0).
  bool handle_control() {
    if (!control_reader.take_newer(&control_rx, &control_seen)) return false;
    const auto& c = control_rx.sample;
    if (c.header().source_id().to_string() == cfg.source_id) return false;  // our own SIM_SHUTDOWN
    switch (c.command()) {
      case msg::SIM_PAUSE:
        spdlog::info("paused by '{}'", c.header().source_id().to_string());
        paused = true;
        return false;
      case msg::SIM_RESUME:
        spdlog::info("resumed by '{}'", c.header().source_id().to_string());
        paused = false;
        return false;
      case msg::SIM_SHUTDOWN:
        spdlog::info("shutdown requested by '{}'", c.header().source_id().to_string());
        shutdown_received = true;
        runtime::request_stop();
        return false;
      case msg::SIM_RESET:
        spdlog::info("reset by '{}': epoch {} -> {}", c.header().source_id().to_string(), epoch, c.new_epoch());
        epoch = c.new_epoch();
        reset_plant();
        return true;
    }
    return false;
  }

  void broadcast_shutdown() {
    msg::SimControl c;
    convert::HeaderFields hf;
    hf.epoch = epoch;
    hf.sim_time = t_of(k);
    hf.source_id = cfg.source_id;
    convert::fill_header(hf, &c.header());
    c.command(msg::SIM_SHUTDOWN);
    c.new_epoch(epoch);
    control_writer.write(c);
    // Reliable: give the readers a moment to acknowledge before the participant goes away.
    control_writer.native()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  }

  bool startup() {
    runtime::StartupWait wait(participant);
    wait.require_writer_for(command_reader, "a controller");
    wait.require_readers_of(state_writer, "observer, controller", cfg.min_state_readers);
    // A recorder and a monitor read the truth: with them waited for, the recording and the
    // checks start at step 0 (docs/monitor.md, "A recording from step 0").
    if (cfg.min_truth_readers > 0) {
      wait.require_readers_of(truth_writer, "logger, monitor", cfg.min_truth_readers);
      wait.require_readers_of(status_writer, "logger, monitor", cfg.min_truth_readers);
    }
    // Every process it waited for announced its configuration before those endpoints. A
    // matched writer's sample normally arrives within milliseconds; one missing for 3 s is read
    // again by a new reader (ConfigCheck::reread), which gets every writer's history anew.
    auto incomplete_since = std::chrono::steady_clock::now();
    wait.require(
        "the configuration of every process with a writer of " + std::string(runtime::topic::kConfig),
        [this, &incomplete_since] {
          poll_config();
          const auto now = std::chrono::steady_clock::now();
          if (config_check.complete()) {
            incomplete_since = now;
            return 1;
          }
          if (now - incomplete_since >= std::chrono::seconds(3)) {
            spdlog::warn("configuration: {} for 3 s: reading every process's configuration again",
                         config_check.progress());
            config_check.reread();
            incomplete_since = now;
          }
          return 0;
        },
        1, [this] { return config_check.progress(); });
    if (!wait.wait(common.startup_timeout, waker)) return false;
    std::vector<std::string> refused;
    for (const auto& [source, v] : config_check.verdicts()) {
      if (!v.matches) refused.push_back(v.describe(cfg.source_id));
    }
    if (!refused.empty() && cfg.config_mismatch == "refuse") {
      std::string what;
      for (const auto& r : refused) what += (what.empty() ? "" : "; ") + r;
      throw std::invalid_argument("configuration mismatch, the loop is not closed: " + what +
                                  ". Every process must load the same scenario and run in the same mode "
                                  "(plant.config_mismatch: warn flies anyway)");
    }
    if (mode == ClockMode::kRealtime && cfg.min_truth_readers > 0) await_recorders();
    return true;
  }

  /// Realtime: the plant's writers matching the recorder's readers is not the recorder's
  /// readers matching the plant's writers (each side completes discovery on its own; a
  /// best-effort sample sent before the reader has matched is dropped: the recording then
  /// started at state 13 or 20, not 0). The plant announced its state and truth writers before
  /// its status writer, and a participant processes another's announcements in order: once a
  /// reader of the status has acknowledged a status sample, that participant has matched the
  /// state and truth writers too. So: one status sample, then wait (bounded) for every
  /// reliable status reader (logger, monitor) to acknowledge it.
  void await_recorders() {
    publish_status();
    const double bound_s = 5.0;
    if (!status_writer.native()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(bound_s))) {
      spdlog::warn("startup: the status readers did not acknowledge within {:.0f} s; the recording may "
                   "miss the first steps", bound_s);
    }
  }

  int run_lockstep() {
    using Clock = std::chrono::steady_clock;
    run_start_ns = runtime::monotonic_ns();
    publish_status();
    for (;;) {
      publish_state();
      // Wait for the command computed from state k.
      const auto give_up = Clock::now() + runtime::from_seconds(cfg.command_timeout);
      const auto republish_every = runtime::from_seconds(cfg.republish_after);
      auto republish_at = Clock::now() + republish_every;
      bool got = false;
      bool held = false;
      while (!got && !held) {
        const auto g = waker.generation();
        if (runtime::stop_requested()) return 0;
        if (handle_control()) break;  // reset: republish state 0
        if (take_command() && gate.good_state_seq() == static_cast<std::uint64_t>(k)) {
          got = true;
          break;
        }
        if (last_rejected_state_seq == static_cast<std::uint64_t>(k)) {
          // The command for state k was rejected: hold the last good one (zero before any)
          // and go on, as realtime would.
          last_rejected_state_seq = msg::kNoInput;
          held = true;
          break;
        }
        if (Clock::now() >= give_up) {
          spdlog::error("lockstep: no command for state {} (t = {:.3f} s) within {} s; "
                        "command writers matched: {}",
                        k, t_of(k), cfg.command_timeout, command_reader.matched());
          return 1;
        }
        if (Clock::now() >= republish_at) {
          // A reader missed state k (or a stage after it lost its output) and nothing else
          // would resend it: the same samples again. Every stage answers a repeated state by
          // resending what it computed from it, and computes nothing twice.
          ++republished;
          if (republish_log.allow()) {
            spdlog::warn("lockstep: no command for state {} after {} s; republishing it ({} so far)", k,
                         cfg.republish_after, republished);
          }
          write_or_retry(state_writer, state_msg);
          write_or_retry(truth_writer, truth_msg);
          republish_at = Clock::now() + republish_every;
        }
        waker.wait_for_change(g, std::min({give_up, republish_at, Clock::now() + std::chrono::milliseconds(100)}));
      }
      if (!got && !held) continue;
      if (got) ++applied;
      if (last_k >= 0 && k >= last_k) break;  // the last record's command: recorded, not integrated
      integrate(u_good, u_good_seq, u_good_controller, 0.0);
      maybe_status();
    }
    run_end_ns = runtime::monotonic_ns();
    command_misses_in_run = command_reader.deadline_missed();
    publish_status();
    // Lockstep is lossless: before SIM_SHUTDOWN, every reliable reader of the states holds them
    // all. A reader that matched late gets them from the writer's history meanwhile: seen, a
    // secured recorder whose first handshake stalled and that re-created its participant
    // (docs/security.md) after the plant had already flown the run.
    const double bound_s = 10.0;
    if (!state_writer.native()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(bound_s))) {
      spdlog::warn("lockstep: a reader of the states did not acknowledge them all within {:.0f} s", bound_s);
    }
    return 0;
  }

  int run_realtime() {
    const std::int64_t period_ns = runtime::from_seconds(h).count();
    // Close the loop: republish state 0 until its command arrives.
    {
      runtime::PeriodicTimer arm(period_ns);
      arm.start();
      const std::int64_t give_up = runtime::monotonic_ns() +
                                   runtime::from_seconds(common.startup_timeout).count();
      while (!gate.have_command()) {
        if (arm.wait_next() < 0) return 0;
        flush_truth();
        handle_control();
        publish_state();
        take_command();
        if (common.startup_timeout > 0 && runtime::monotonic_ns() > give_up) {
          throw runtime::StartupTimeout("no command computed from state 0 within " +
                                        std::to_string(common.startup_timeout) + " s (controller, "
                                        "observer and reference must all be running)");
        }
      }
    }
    spdlog::info("loop closed: first command from '{}'", u_good_controller);
    fresh_pending = true;  // the first command: starts the gap and owner bookkeeping
    runtime::PeriodicTimer timer(period_ns);
    timer.start();
    run_start_ns = timer.start_ns();
    publish_status();
    using std::chrono::nanoseconds;
    const auto hold_after = runtime::from_seconds(cfg.hold_after);
    const auto safe_after = runtime::from_seconds(cfg.safe_after);
    while (!runtime::stop_requested()) {
      const std::int64_t tick = timer.wait_next();
      if (tick < 0) break;
      // What the last step owes its readers off the loop's critical path: the truth, the status.
      flush_truth();
      maybe_status();
      if (handle_control()) {
        publish_state();
        continue;
      }
      if (paused) {
        publish_state();  // same k: readers keep seeing the plant, deadlines stay quiet
        continue;
      }
      poll_switch_requests();
      take_command();
      const std::int64_t now = runtime::monotonic_ns();
      const supervision::PlantHealth health =
          supervision::supervise(nanoseconds(now) - gate.good_received(), hold_after, safe_after);
      VectorN u;
      if (health == supervision::PlantHealth::kNormal) {
        set_mode(msg::PLANT_NORMAL);
        u = u_good;
      } else if (health == supervision::PlantHealth::kHolding) {
        set_mode(msg::PLANT_HOLDING);
        ++holding_steps;
        u = u_good;
      } else {
        set_mode(msg::PLANT_SAFE);
        ++safe_steps;
        const dynamics::PlantState& st = plant.state();
        u = control::safe_action(nominal, st.eta, st.eta_dot, cfg.damping);
      }
      double age = 0.0;
      const std::int64_t pub = published_at(gate.good_state_seq());
      if (pub >= 0) age = runtime::to_seconds(now - pub);
      if (plant_mode != msg::PLANT_SAFE) {
        command_age.add(age);
        ++applied;
        if (fresh_pending) on_fresh_applied(now);
        u = handover.apply(u, k, sim_time(k), last_u, last_was_safe);
        integrate(u, u_good_seq, u_good_controller, age);
        if (const auto closed = handover.close(sim_time(k))) on_change_closed(*closed);
      } else {
        integrate(u, msg::kNoInput, "safe_action", 0.0);
      }
      publish_state();
      if (last_k >= 0 && k >= last_k) break;
    }
    flush_truth();
    if (const auto closed = handover.close(sim_time(k), true)) on_change_closed(*closed);
    run_end_ns = runtime::monotonic_ns();
    command_misses_in_run = command_reader.deadline_missed();
    timer_skipped = timer.skipped_ticks();
    timer_lateness = timer.lateness().summary_ms();
    publish_status();
    return 0;
  }
};

PlantNode::PlantNode(const PlantConfig& config, const sim::Scenario& scenario,
                     const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}

PlantNode::~PlantNode() = default;

int PlantNode::run() {
  Impl& m = *impl_;
  spdlog::info("plant: mode {}, h = {} s, {} steps, profiles {}, domain {}",
               runtime::to_string(m.mode), m.h, m.last_k < 0 ? std::string("unbounded") : std::to_string(m.last_k),
               m.common.profiles, m.common.domain);
  if (!m.startup()) return 0;
  const int rc = m.mode == ClockMode::kLockstep ? m.run_lockstep() : m.run_realtime();
  if (rc == 0 && !m.shutdown_received) m.broadcast_shutdown();
  return rc;
}

std::string PlantNode::summary() const {
  const Impl& m = *impl_;
  const double wall = m.run_end_ns > m.run_start_ns ? runtime::to_seconds(m.run_end_ns - m.run_start_ns) : 0.0;
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "steps %llu (t = %.3f s) in %.3f s wall (%.0f steps/s); commands applied %llu, "
                "rejected %llu (invalid %llu, epoch %llu, order %llu, stale %llu, config %llu); holding %llu "
                "steps, safe %llu steps; deadline misses: command (reader) %llu, state (writer) %llu",
                static_cast<unsigned long long>(m.steps), m.t_of(m.k), wall,
                wall > 0 ? static_cast<double>(m.steps) / wall : 0.0,
                static_cast<unsigned long long>(m.applied), static_cast<unsigned long long>(m.rejected),
                static_cast<unsigned long long>(m.rejected_size),
                static_cast<unsigned long long>(m.rejected_epoch),
                static_cast<unsigned long long>(m.rejected_order),
                static_cast<unsigned long long>(m.rejected_stale),
                static_cast<unsigned long long>(m.rejected_config),
                static_cast<unsigned long long>(m.holding_steps),
                static_cast<unsigned long long>(m.safe_steps),
                static_cast<unsigned long long>(m.command_misses_in_run),
                static_cast<unsigned long long>(m.state_writer.deadline_missed()));
  std::string s = buf;
  s += "; loop latency " + m.loop_latency.summary_ms();
  if (m.mode == ClockMode::kLockstep) s += "; states republished " + std::to_string(m.republished);
  if (m.diverged_at >= 0.0) {
    std::snprintf(buf, sizeof buf, "; DIVERGED at t = %.3f s (state not finite)", m.diverged_at);
    s += buf;
  }
  if (m.mode == ClockMode::kRealtime) {
    auto ms = [](std::chrono::nanoseconds d) { return std::chrono::duration<double, std::milli>(d).count(); };
    std::snprintf(buf, sizeof buf,
                  "; owner changes %llu, longest command gap %.3f ms (%ld steps; between one owner's "
                  "commands %.3f ms (%ld steps)), command step change p50 %.4g p99 %.4g max %.4g",
                  static_cast<unsigned long long>(m.handover.count()), ms(m.handover.max_gap()),
                  m.handover.max_gap_steps(), ms(m.handover.max_owner_gap()), m.handover.max_owner_gap_steps(),
                  m.handover.step_change().p50(), m.handover.step_change().p99(), m.handover.step_change().max());
    s += buf;
    for (std::size_t i = 0; i < m.handover.changes().size(); ++i) {
      const auto& c = m.handover.changes()[i];
      std::snprintf(buf, sizeof buf,
                    "; switch %zu '%s' -> '%s' at t = %.3f s (%s): time %.3f ms, gap %.3f ms (%ld steps), jump %.4g "
                    "(unblended %.4g, bound %.4g)",
                    i + 1, c.from.c_str(), c.to.c_str(), c.t,
                    !c.requested() ? "failover"
                                                  : ("request " + std::to_string(c.request_id)).c_str(),
                    c.switch_time * 1e3, c.gap * 1e3, c.gap_steps, c.applied_jump, c.jump, c.bound);
      s += buf;
    }
  }
  if (m.mode == ClockMode::kRealtime) {
    s += "; applied command age " + m.command_age.summary_ms();
    s += "; timer lateness " + m.timer_lateness + ", skipped ticks " + std::to_string(m.timer_skipped);
  }
  return s;
}

}  // namespace skyarm::components
