#include "components/logger/node.h"

#include <sys/wait.h>
#include <spawn.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/config/scenario_loader.h"
#include "common/convert/convert.h"
#include "common/dynamics/plant.h"
#include "common/runtime/clock.h"
#include "common/runtime/participant.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"
#include "common/runtime/stats.h"
#include "common/runtime/yaml_config.h"
#include "common/sim/metrics.h"
#include "common/sim/output.h"

extern char** environ;

namespace skyarm::components {

using dynamics::VectorN;
using runtime::ClockMode;
using runtime::Reader;
using runtime::ReaderMode;
using runtime::Received;

LoggerConfig LoggerConfig::load(const std::string& path) {
  LoggerConfig c;
  runtime::YamlReader r(path);
  auto s = r.section("logger");
  s.string("out", &c.out_dir);
  s.boolean("plots", &c.plots);
  s.integer("csv_stride", &c.csv_stride, 1, 1000000);
  s.number("drain_quiet", &c.drain_quiet, runtime::YamlReader::positive());
  s.string("source_id", &c.source_id);
  s.finish();
  r.finish();
  return c;
}

namespace {

constexpr const char* kPython = "/usr/bin/python3";

/// What one step's samples left for the record (indexed by state seq k).
struct Slot {
  bool has_state = false;
  convert::PlantStateData state;
  bool saturated = false;            // state k's flag: the command over [t_(k-1), t_k] was clipped
  std::string applied_controller;    // whose command produced state k
  bool has_truth = false;
  VectorN delta = VectorN::Zero();
  bool has_estimate = false;
  convert::EstimateData estimate;
  struct Status {
    std::string controller_id;
    std::string law;
    double rho;
    double surface_norm;
    double t0;
    std::uint64_t reference_seq;
  };
  std::vector<Status> statuses;
  struct Command {
    std::string controller_id;
    VectorN u;
  };
  std::vector<Command> commands;
};

struct ReferenceSample {
  bool valid = false;
  double t = 0.0;
  VectorN eta_d = VectorN::Zero();
  VectorN eta_dot_d = VectorN::Zero();
};

template <class T>
T& at(std::vector<T>& v, std::uint64_t i) {
  if (i >= v.size()) v.resize(static_cast<std::size_t>(i) + 1);
  return v[static_cast<std::size_t>(i)];
}

int run_process(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc != 0) throw std::runtime_error(std::string("cannot start ") + args[0] + ": " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace

struct LoggerNode::Impl {
  LoggerConfig cfg;
  sim::Scenario scenario;
  runtime::CommonOptions common;
  ClockMode mode;
  dynamics::Model true_model;
  dynamics::Plant limiter;  // only for saturate(): the plant's actuator limit

  runtime::Waker waker;
  runtime::ScopedWakerAttach attach{&waker};
  runtime::Participant participant;
  Reader<msg::PlantState> state_reader;
  Reader<msg::PlantTruth> truth_reader;
  Reader<msg::DisturbanceEstimate> estimate_reader;
  Reader<msg::Reference> reference_reader;
  Reader<msg::ControlCommand> command_reader;
  Reader<msg::ControllerStatus> status_reader;
  Reader<msg::SimControl> control_reader;

  std::vector<Slot> slots;
  std::vector<ReferenceSample> references;
  std::uint32_t epoch = 0;
  bool epoch_known = false;
  std::uint64_t rejected = 0, restarts = 0;
  std::uint64_t n_state = 0, n_truth = 0, n_estimate = 0, n_reference = 0, n_command = 0, n_status = 0;
  std::int64_t first_ns = 0, last_ns = 0;

  // Filled by build().
  std::map<std::string, std::uint64_t> missing;
  std::string law_name;
  /// sim_time of the reference the controller used minus t_k (realtime: how far ahead of the
  /// state the controller's reference was; lockstep: 0).
  runtime::LatencyHistogram reference_lead;

  Impl(const LoggerConfig& c, const sim::Scenario& s, const runtime::CommonOptions& o)
      : cfg(c), scenario(s), common(o), mode(o.clock_mode()), true_model(s.true_model_params()),
        limiter(true_model, s.plant, nullptr, nullptr), participant(o.participant(cfg.source_id)),
        state_reader(participant, mode, &waker, ReaderMode::kQueue, profile(runtime::profile::kRecorderReader)),
        truth_reader(participant, mode, &waker, ReaderMode::kQueue, profile(runtime::profile::kRecorderReader)),
        estimate_reader(participant, mode, &waker, ReaderMode::kQueue, profile(runtime::profile::kRecorderReader)),
        reference_reader(participant, mode, &waker, ReaderMode::kQueue, profile(runtime::profile::kRecorderReader)),
        command_reader(participant, mode, &waker, ReaderMode::kQueue,
                       mode == ClockMode::kLockstep ? runtime::profile::kLockstepRecorderCommandReader
                                                    : runtime::profile::kRecorderCommandReader),
        status_reader(participant, mode, &waker, ReaderMode::kQueue, profile(runtime::profile::kRecorderReader)),
        control_reader(participant, mode, &waker, ReaderMode::kLatest) {}

  /// Realtime: the recorder profile; lockstep: the topic's own (lossless) lockstep profile.
  std::string profile(const char* recorder) const { return mode == ClockMode::kLockstep ? std::string() : recorder; }

  bool accept_epoch(std::uint32_t e) {
    if (!epoch_known) {
      epoch = e;
      epoch_known = true;
      return true;
    }
    if (e == epoch) return true;
    if (e > epoch) {
      spdlog::info("epoch {} -> {}: the plant was reset, recording restarts", epoch, e);
      epoch = e;
      slots.clear();
      references.clear();
      ++restarts;
      return true;
    }
    return false;  // a late sample of an older epoch
  }

  /// Takes every queued sample. Returns how many.
  std::size_t drain() {
    std::size_t n = 0;
    std::string error;
    std::vector<msg::PlantState> states;
    n += state_reader.take_all(&states);
    for (auto& s : states) {
      if (!accept_epoch(s.header().epoch())) continue;
      Slot& slot = at(slots, s.header().seq());
      if (!convert::from_msg(s, &slot.state, &error)) {
        ++rejected;
        spdlog::warn("state {}: {}", s.header().seq(), error);
        continue;
      }
      slot.has_state = true;
      slot.saturated = s.saturated();
      slot.applied_controller = s.applied_controller().to_string();
      ++n_state;
    }
    std::vector<msg::PlantTruth> truths;
    n += truth_reader.take_all(&truths);
    for (auto& s : truths) {
      if (!accept_epoch(s.header().epoch())) continue;
      Slot& slot = at(slots, s.header().seq());
      if (convert::from_msg(s, &slot.delta, &error)) {
        slot.has_truth = true;
        ++n_truth;
      } else {
        ++rejected;
      }
    }
    std::vector<msg::DisturbanceEstimate> estimates;
    n += estimate_reader.take_all(&estimates);
    for (auto& s : estimates) {
      if (!accept_epoch(s.header().epoch()) || s.header().state_seq() == msg::kNoInput) continue;
      Slot& slot = at(slots, s.header().state_seq());
      if (convert::from_msg(s, &slot.estimate, &error)) {
        slot.has_estimate = true;
        ++n_estimate;
      } else {
        ++rejected;
      }
    }
    std::vector<msg::Reference> refs;
    n += reference_reader.take_all(&refs);
    for (auto& s : refs) {
      if (!accept_epoch(s.header().epoch())) continue;
      convert::ReferenceData d;
      if (convert::from_msg(s, &d, &error)) {
        ReferenceSample& r = at(references, s.header().seq());
        r.valid = true;
        r.t = s.header().sim_time();
        r.eta_d = d.eta_d;
        r.eta_dot_d = d.eta_dot_d;
        ++n_reference;
      } else {
        ++rejected;
      }
    }
    std::vector<msg::ControllerStatus> statuses;
    n += status_reader.take_all(&statuses);
    for (auto& s : statuses) {
      if (!accept_epoch(s.header().epoch()) || s.header().state_seq() == msg::kNoInput) continue;
      at(slots, s.header().state_seq())
          .statuses.push_back({s.controller_id().to_string(), s.law().to_string(), s.rho(), s.surface_norm(), s.t0(), s.header().reference_seq()});
      ++n_status;
    }
    std::vector<msg::ControlCommand> commands;
    n += command_reader.take_all(&commands);
    for (auto& s : commands) {
      if (!accept_epoch(s.header().epoch()) || s.header().state_seq() == msg::kNoInput) continue;
      VectorN u;
      if (convert::from_msg(s, &u, &error)) {
        at(slots, s.header().state_seq()).commands.push_back({s.controller_id().to_string(), u});
        ++n_command;
      } else {
        ++rejected;
      }
    }
    if (n > 0) {
      last_ns = runtime::monotonic_ns();
      if (first_ns == 0) first_ns = last_ns;
    }
    return n;
  }

  /// Builds the simulator's records from the slots (see node.h). Fills `missing`.
  std::vector<sim::StepRecord> build(double* t0) {
    std::vector<sim::StepRecord> records;
    missing.clear();
    reference_lead.reset();
    std::optional<sim::StepRecord> prev;
    *t0 = 0.0;
    bool t0_set = false;
    for (std::size_t k = 0; k < slots.size(); ++k) {
      const Slot& s = slots[k];
      if (!s.has_state) {
        ++missing["state"];
        continue;
      }
      sim::StepRecord r = prev.value_or(sim::StepRecord());
      r.t = s.state.t;
      r.eta = s.state.eta;
      r.eta_dot = s.state.eta_dot;
      if (s.has_truth) r.delta = s.delta; else ++missing["truth"];
      if (s.has_estimate) {
        r.delta_hat = s.estimate.delta_hat;
        r.S = s.estimate.S;
      } else {
        ++missing["estimate"];
      }
      // Whose command acted after state k: state k+1 says; else the only/first one.
      const Slot* next = k + 1 < slots.size() && slots[k + 1].has_state ? &slots[k + 1] : nullptr;
      const std::string owner = next ? next->applied_controller : std::string();
      const Slot::Status* status = nullptr;
      for (const auto& st : s.statuses) {
        if (st.controller_id == owner || (owner.empty() && status == nullptr)) status = &st;
      }
      if (!status && !s.statuses.empty()) status = &s.statuses.front();
      if (status) {
        r.rho = status->rho;
        r.surface_norm = status->surface_norm;
        law_name = status->law;
        if (!t0_set) {
          *t0 = status->t0;
          t0_set = true;
        }
        const std::uint64_t rs = status->reference_seq;
        if (rs < references.size() && references[static_cast<std::size_t>(rs)].valid) {
          const ReferenceSample& ref = references[static_cast<std::size_t>(rs)];
          reference_lead.add(ref.t - s.state.t);
          if (mode == ClockMode::kLockstep) {
            r.eta_d = ref.eta_d;
            r.eta_dot_d = ref.eta_dot_d;
          }
        } else {
          ++missing["reference"];
        }
      } else {
        ++missing["controller_status"];
      }
      if (mode == ClockMode::kRealtime) {
        // The plant's true tracking error at t_k: eta_d(t_k) from the scenario's reference
        // signal (what the reference process publishes), not the possibly later reference the
        // controller compared with (its lead is reported as reference_lead_s).
        r.eta_d = scenario.reference.value(r.t);
        r.eta_dot_d = scenario.reference.first_derivative(r.t);
      }
      if (next) {
        r.u = next->state.u_applied;
        r.saturated = next->saturated;
      } else if (!s.commands.empty()) {
        const Slot::Command* cmd = &s.commands.front();
        for (const auto& c : s.commands) {
          if (status && c.controller_id == status->controller_id) cmd = &c;
        }
        r.u = limiter.saturate(cmd->u);
        r.saturated = (r.u.array() != cmd->u.array()).any();
      } else {
        ++missing["command"];
      }
      records.push_back(r);
      prev = r;
    }
    return records;
  }

  void write_exact_csv(const std::string& path, const std::vector<sim::StepRecord>& records) const {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
    std::fprintf(f, "%s\n", sim::csv_header().c_str());
    for (const auto& r : records) {
      std::fprintf(f, "%.17g", r.t);
      for (const VectorN* v : {&r.eta, &r.eta_d, &r.eta_dot, &r.eta_dot_d, &r.delta, &r.delta_hat, &r.S, &r.u}) {
        for (int i = 0; i < dynamics::kDof; ++i) std::fprintf(f, ",%.17g", (*v)[i]);
      }
      std::fprintf(f, ",%.17g,%.17g,%d\n", r.rho, r.surface_norm, r.saturated ? 1 : 0);
    }
    if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path);
  }

  int write_outputs() {
    double t0 = 0.0;
    const std::vector<sim::StepRecord> records = build(&t0);
    std::uint64_t gaps = 0;
    for (const auto& [what, n] : missing) {
      gaps += n;
      spdlog::warn("{} step(s) without a {} sample{}", n, what,
                   mode == ClockMode::kRealtime ? " (filled with the previous step's value)" : "");
    }
    if (records.empty()) {
      spdlog::error("nothing recorded: no plant state arrived (domain {})", common.domain);
      return 1;
    }
    const auto law = control::parse_law(law_name);
    if (!law) {
      spdlog::error("no controller status recorded: cannot tell which law ran");
      return 1;
    }
    std::error_code ec;
    std::filesystem::create_directories(cfg.out_dir, ec);
    if (ec) throw std::runtime_error("cannot create " + cfg.out_dir + ": " + ec.message());
    const std::string yaml = config::emit_scenario_yaml(scenario);
    {
      std::ofstream file(cfg.out_dir + "/scenario.yaml");
      file << yaml;
      if (!file) throw std::runtime_error("cannot write " + cfg.out_dir + "/scenario.yaml");
    }
    const std::string csv = cfg.out_dir + "/" + control::to_string(*law) + ".csv";
    sim::write_csv(csv, records, cfg.csv_stride);
    if (!cfg.exact_csv.empty()) write_exact_csv(cfg.exact_csv, records);
    const sim::RunMetrics metrics = sim::compute_metrics(records, scenario, *law, t0);
    const double wall = last_ns > first_ns ? (last_ns - first_ns) * 1e-9 : 0.0;
    const double sim_span = records.back().t - records.front().t;
    nlohmann::json summary =
        sim::summary_json(scenario, yaml, {metrics}, {wall > 0 ? sim_span / wall : 0.0});
    nlohmann::json dist;
    dist["mode"] = runtime::to_string(mode);
    dist["records"] = records.size();
    dist["samples"] = {{"state", n_state},       {"truth", n_truth},     {"estimate", n_estimate},
                       {"reference", n_reference}, {"command", n_command}, {"controller_status", n_status}};
    dist["missing"] = missing;
    dist["rejected_samples"] = rejected;
    dist["recording_restarts"] = restarts;
    dist["reference_lead_s"] = {{"p50", reference_lead.p50()}, {"p99", reference_lead.p99()},
                                {"max", reference_lead.max()}, {"steps_behind_state", reference_lead.invalid()}};
    summary["distributed"] = dist;
    sim::write_json(cfg.out_dir + "/summary.json", summary);
    spdlog::info("wrote {} records to {} and {}/summary.json", records.size(), csv, cfg.out_dir);
    if (cfg.plots) {
      const std::vector<std::string> args{kPython, SKYARM_PLOT_SCRIPT, "--dir", cfg.out_dir,
                                          "--tc1", std::to_string(scenario.observer.Tc1),
                                          "--tc23", std::to_string(scenario.controller.Tc2 + scenario.controller.Tc3),
                                          "--title", scenario.name + " (distributed, " + runtime::to_string(mode) + ")",
                                          "--laws", control::to_string(*law)};
      const int rc = run_process(args);
      if (rc != 0) {
        spdlog::error("plotting failed ({} exited with {}); CSV and JSON are written", SKYARM_PLOT_SCRIPT, rc);
        return 1;
      }
    }
    if (mode == ClockMode::kLockstep && gaps > 0) {
      spdlog::error("lockstep recording has {} gap(s): the run is not complete", gaps);
      return 1;
    }
    return 0;
  }

  int run() {
    runtime::StartupWait wait(participant);
    wait.require_writer_for(state_reader, "the plant");
    if (!wait.wait(common.startup_timeout, waker)) return write_outputs();
    Received<msg::SimControl> control_rx;
    std::uint64_t control_seen = 0;
    bool shutdown = false;
    while (!runtime::stop_requested() && !shutdown) {
      const auto g = waker.generation();
      if (control_reader.take_newer(&control_rx, &control_seen) &&
          control_rx.sample.command() == msg::SIM_SHUTDOWN) {
        spdlog::info("shutdown requested by '{}'", control_rx.sample.header().source_id().to_string());
        shutdown = true;
      }
      if (drain() == 0 && !shutdown) waker.wait_for_change(g, std::chrono::milliseconds(50));
    }
    // Samples in flight on other topics: take until quiet.
    std::int64_t quiet_since = runtime::monotonic_ns();
    while (runtime::monotonic_ns() - quiet_since < static_cast<std::int64_t>(cfg.drain_quiet * 1e9)) {
      const auto g = waker.generation();
      if (drain() > 0) quiet_since = runtime::monotonic_ns();
      waker.wait_for_change(g, std::chrono::milliseconds(20));
    }
    return write_outputs();
  }
};

LoggerNode::LoggerNode(const LoggerConfig& config, const sim::Scenario& scenario, const runtime::CommonOptions& common)
    : impl_(std::make_unique<Impl>(config, scenario, common)) {}
LoggerNode::~LoggerNode() = default;
int LoggerNode::run() { return impl_->run(); }

std::string LoggerNode::summary() const {
  const Impl& m = *impl_;
  return "samples: state " + std::to_string(m.n_state) + ", truth " + std::to_string(m.n_truth) + ", estimate " +
         std::to_string(m.n_estimate) + ", reference " + std::to_string(m.n_reference) + ", command " +
         std::to_string(m.n_command) + ", controller status " + std::to_string(m.n_status) + "; rejected " +
         std::to_string(m.rejected);
}

}  // namespace skyarm::components
