/// @file
/// `skyarm sim`: runs the in-process closed loop (common/sim) for one or all laws and writes
///     <out>/<law>.csv      time series (columns: common/sim/output.h)
///     <out>/summary.json   metrics, guarantee verdicts with margins, the scenario
///     <out>/scenario.yaml  the exact configuration used (after --duration)
///     <out>/fig*.png       the paper's Figures 2-5 and tracking-error plots (tools/plot/plot_run.py)
/// and prints a table of settling times and guarantee verdicts.
///
/// Input delays (docs/algorithm.md §6): --delay-state D, --delay-command D (durations with a unit, whole
/// control periods), --delay-observer true|false, --compensation; see common/sim/closed_loop.h.
/// They are flags, not scenario keys: a delay belongs to the loop, not to the aircraft, and the
/// scenario file stays the one the distributed components read. With any of them the run also
/// writes <out>/delays.yaml.
///
/// Exit codes: 0 ok (a violated guarantee or a diverged loop is a finding, reported, not a
/// failure of the tool; with --strict it exits 1), 2 bad input (flags, scenario file), 1
/// runtime failure (cannot write, plotting failed). A diverged loop (a non-finite or huge
/// state, command or estimate) prints "DIVERGED at t = ..." and summary.json says
/// "diverged_at"; its integral metrics cover the steps before (docs/metrics.md).

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/config/config_error.h"
#include "common/config/scenario_loader.h"
#include "common/sim/closed_loop.h"
#include "common/sim/metrics.h"
#include "common/sim/output.h"
#include "common/sim/plots.h"
#include "tools/skyarm/commands.h"

namespace skyarm::tools {

namespace {

struct SimOptions {
  std::string scenario_path;
  std::string law = "all";
  std::string out_dir = "sim-out";
  std::optional<double> duration;
  bool no_plots = false;
  int csv_stride = 1;
  // Input delays (common/sim/closed_loop.h LoopDelays), durations with a unit.
  std::string delay_state = "0ms";
  std::string delay_command = "0ms";
  bool delay_observer = true;
  bool compensation = false;
  bool strict = false;  // exit 1 when a guarantee is violated or the loop diverged
};

/// "5ms", "0.5ms", "250us", "0.005s", "1000000ns" -> seconds. A bare number is rejected (the
/// unit is the usual typo), as in the --netem grammar.
double parse_duration(const std::string& text, const char* flag) {
  static const std::pair<const char*, double> kUnits[] = {{"ns", 1e-9}, {"us", 1e-6}, {"ms", 1e-3}, {"s", 1.0}};
  for (const auto& [unit, scale] : kUnits) {
    const std::size_t n = std::strlen(unit);
    if (text.size() > n && text.compare(text.size() - n, n, unit) == 0) {
      const std::string number = text.substr(0, text.size() - n);
      if (number.find_first_not_of("0123456789.") == std::string::npos &&
          std::count(number.begin(), number.end(), '.') <= 1 && number != ".") {
        return std::stod(number) * scale;
      }
      break;
    }
  }
  throw std::invalid_argument(std::string(flag) + " '" + text +
                              "': must be a non-negative duration with a unit (ns, us, ms, s), e.g. 5ms");
}

std::string format_time(const std::optional<double>& t) {
  if (!t) return "not settled";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f s", *t);
  return buf;
}

std::string format_guarantee(const sim::Guarantee& g) {
  char buf[160];
  if (g.verdict == sim::Verdict::kNotEvaluated) {
    std::snprintf(buf, sizeof buf, "%s by %.3g s: not evaluated (run ends before)", g.name.c_str(),
                  g.deadline);
  } else {
    std::snprintf(buf, sizeof buf, "%s by %.3g s: %s (worst %.3e vs band %.1e)", g.name.c_str(),
                  g.deadline, sim::to_string(g.verdict), g.worst_after_deadline, g.band);
  }
  return buf;
}

void make_plots(const SimOptions& opt, const sim::Scenario& scenario,
                const std::vector<control::Law>& laws) {
  sim::RunPlots r{opt.out_dir, scenario.observer.Tc1, scenario.controller.settling_bound(),
                  scenario.name, {}};
  for (control::Law law : laws) r.laws.emplace_back(control::to_string(law));
  std::string why;
  const sim::PlotStatus status = sim::plot_run(r, &why);
  if (status == sim::PlotStatus::kNoMatplotlib) throw std::runtime_error(why + "; use --no-plots to skip plots");
  if (status != sim::PlotStatus::kWritten) throw std::runtime_error(why + "; the CSV and JSON outputs are written");
}

int run_sim(const SimOptions& opt) {
  std::vector<control::Law> laws;
  if (opt.law == "all") {
    laws = {control::Law::kFtsmc, control::Law::kAftsmc, control::Law::kPtAftsmc};
  } else if (const auto law = control::parse_law(opt.law)) {
    laws = {*law};
  } else {
    throw std::invalid_argument("--law '" + opt.law + "': must be one of ftsmc, aftsmc, pt-aftsmc, all");
  }
  sim::Scenario scenario = config::load_scenario(opt.scenario_path);
  if (opt.duration) {
    scenario.duration = *opt.duration;
    try {
      scenario.validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--duration: ") + e.what());
    }
  }
  for (const std::string& w : scenario.warnings()) std::cerr << "skyarm sim: warning: " << w << "\n";
  sim::LoopDelays delays;
  const double h = scenario.control_period;
  delays.state_steps = sim::LoopDelays::steps_of(parse_duration(opt.delay_state, "--delay-state"), h, "--delay-state");
  delays.command_steps =
      sim::LoopDelays::steps_of(parse_duration(opt.delay_command, "--delay-command"), h, "--delay-command");
  delays.observer_delayed = opt.delay_observer;
  delays.compensation = opt.compensation;

  std::error_code ec;
  std::filesystem::create_directories(opt.out_dir, ec);
  if (ec) throw std::runtime_error("cannot create " + opt.out_dir + ": " + ec.message());

  const std::string yaml = config::emit_scenario_yaml(scenario);
  {
    const std::string path = opt.out_dir + "/scenario.yaml";
    std::ofstream file(path);
    file << yaml;
    if (!file) throw std::runtime_error("cannot write " + path);
  }
  if (delays.any()) {
    // The delays are not scenario keys (a property of the loop, not of the aircraft): record them.
    const std::string path = opt.out_dir + "/delays.yaml";
    std::ofstream file(path);
    file << "# skyarm sim input delays (common/sim/closed_loop.h LoopDelays)\n"
         << "state_delay_steps: " << delays.state_steps << "\n"
         << "command_delay_steps: " << delays.command_steps << "\n"
         << "control_period: " << h << "\n"
         << "observer_delayed: " << (delays.observer_delayed ? "true" : "false") << "\n"
         << "latency_compensation: " << (delays.compensation ? "true" : "false") << "\n";
    if (!file) throw std::runtime_error("cannot write " + path);
  }

  std::vector<sim::RunMetrics> metrics;
  std::vector<double> rtf;
  for (control::Law law : laws) {
    const sim::RunResult run = sim::simulate(scenario, law, delays);
    metrics.push_back(sim::compute_metrics(run.records, scenario, law));
    rtf.push_back(run.wall_seconds > 0.0 ? scenario.duration / run.wall_seconds : INFINITY);
    sim::write_csv(opt.out_dir + "/" + control::to_string(law) + ".csv", run.records, opt.csv_stride);
  }
  sim::write_json(opt.out_dir + "/summary.json", sim::summary_json(scenario, yaml, metrics, rtf));

  std::printf("scenario '%s', %.3g s, h = %g s, observer %s, compensation %s\n",
              scenario.name.c_str(), scenario.duration, scenario.control_period,
              control::enum_name(scenario.observer.mode), control::enum_name(scenario.controller.compensation));
  if (delays.any()) {
    std::printf("input delays: state %d periods (%.3g ms, observer %s), command %d periods (%.3g ms), "
                "latency compensation %s\n",
                delays.state_steps, delays.state_steps * h * 1e3,
                delays.observer_delayed ? "delayed too" : "fresh", delays.command_steps,
                delays.command_steps * h * 1e3, delays.compensation ? "on" : "off");
  }
  std::printf("%-10s %-14s %-14s %-12s %-12s %-10s %s\n", "law", "tracking", "observer",
              "peak|u|", "chattering", "x realtime", "guarantees");
  for (std::size_t i = 0; i < metrics.size(); ++i) {
    const sim::RunMetrics& m = metrics[i];
    std::string verdicts = format_guarantee(m.observer_guarantee);
    if (m.pt_guarantee) verdicts += "; " + format_guarantee(*m.pt_guarantee);
    if (m.aftsmc_settling_bound) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "; Thm-2 bound %.3g s", *m.aftsmc_settling_bound);
      verdicts += buf;
    }
    std::printf("%-10s %-14s %-14s %-12.4g %-12.4g %-10.0f %s\n", control::to_string(m.law),
                format_time(m.tracking_settling_time).c_str(),
                format_time(m.observer_error_settling_time).c_str(), m.peak_abs_u, m.chattering,
                rtf[i], verdicts.c_str());
  }
  bool failed = false;
  for (const sim::RunMetrics& m : metrics) {
    if (m.diverged_at) {
      std::printf("%s: DIVERGED at t = %.3f s (non-finite or |value| > %g); metrics cover the steps before\n",
                  control::to_string(m.law), *m.diverged_at, sim::kDivergedBound);
      failed = true;
    }
    if (m.observer_guarantee.verdict == sim::Verdict::kViolated) failed = true;
    if (m.pt_guarantee && m.pt_guarantee->verdict == sim::Verdict::kViolated) failed = true;
  }
  std::printf("per-coordinate tracking settling times (band %.1e):\n", scenario.metrics.tracking_band);
  for (const sim::RunMetrics& m : metrics) {
    std::printf("  %-10s", control::to_string(m.law));
    for (int c = 0; c < dynamics::kDof; ++c) {
      std::printf(" %s=%s", dynamics::kCoordinateNames[c], format_time(m.coordinates[c].settling_time).c_str());
    }
    std::printf("\n");
  }
  std::fflush(stdout);

  if (!opt.no_plots) make_plots(opt, scenario, laws);
  std::printf("outputs in %s\n", opt.out_dir.c_str());
  if (opt.strict && failed) {
    std::printf("--strict: exit 1 (a guarantee was violated or a loop diverged)\n");
    return 1;
  }
  return 0;
}

}  // namespace

void register_sim_commands(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<SimOptions>();
  CLI::App* sim = app.add_subcommand("sim", "Run the in-process closed-loop simulator (no DDS)");
  sim->add_option("--scenario", opt->scenario_path, "Scenario YAML (deploy/scenarios/*.yaml)")
      ->required();
  sim->add_option("--law", opt->law, "ftsmc | aftsmc | pt-aftsmc | all")->capture_default_str();
  sim->add_option("--out", opt->out_dir, "Output directory")->capture_default_str();
  sim->add_option_function<double>(
      "--duration", [opt](double d) { opt->duration = d; },
      "Override the scenario's duration (s)");
  sim->add_flag("--no-plots", opt->no_plots, "Skip the PNG plots");
  sim->add_flag("--strict", opt->strict, "exit 1 if a guarantee is violated or a loop diverged");
  sim->add_option("--csv-stride", opt->csv_stride, "Write every N-th sample to the CSVs")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sim->add_option("--delay-state", opt->delay_state,
                  "The controller sees the state this late (a duration, e.g. 5ms; whole periods)")
      ->capture_default_str();
  sim->add_option("--delay-command", opt->delay_command,
                  "The command acts this late (a duration, e.g. 5ms; whole periods)")
      ->capture_default_str();
  sim->add_option("--delay-observer", opt->delay_observer,
                  "With --delay-state: the controller's estimate comes from the delayed state too")
      ->capture_default_str();
  sim->add_flag("--compensation", opt->compensation,
                "Latency compensation: predict the state to the time the command acts "
                "(common/control/latency_compensation.h)");
  sim->callback([opt, exit_code]() { *exit_code = run_sim(*opt); });
}

}  // namespace skyarm::tools
