#pragma once
/// @file
/// `skyarm sweep`, the pure parts (no DDS, no processes; unit-tested in
/// tests/unit/sim/sweep_test.cpp): flag parsing and validation, which processes a link's delay
/// goes on, reading one run's results (the logger's summary.json, the monitor's report), the
/// table (CSV and Markdown) and the latency budget.
///
/// Links (a `--netem` on a process delays ALL of its outgoing datagrams, so a link is the
/// output of one process; no destination filter is needed, none is used):
///   estimate   netem on the observer: the estimate (and the observer's status) is late.
///   state      netem on the plant: the sensor path. Every consumer of the state sees it late:
///              the controller, and the observer too, so the estimate is computed from the
///              late state (the plant's truth and status are late as well). This is what a
///              latency between the aircraft and a ground station does; the reference is not
///              affected (its time base is the minimum over states of publish time - sim time).
///   command    netem on the controller: the command (and the controller's status) is late.
///   roundtrip  netem on the plant and on the controller, each with the delay: the state AND
///              the command are each late by it (the loop delay grows by twice the delay).
/// A delay is the one-way delay added on each slowed link (netem `delay=<d>ms`); 0 ms still
/// installs the netem transport (`delay=0ms`), so every row uses the same UDP transport.
///
/// "Every promise held" for a run: the monitor's verdict, its report's all_held ("pending", a
/// promise not checked before the run ended, is not held), since the budget is the monitor's
/// and must agree with its tolerances (deploy/config/monitor.yaml). The logger's strict-band
/// verdicts (observer by Tc1, PT-AFTSMC by Tc2 + Tc3 at the paper's 1e-2 band, summary.json)
/// are reported beside it and decide only when no monitor ran. The run must also have ended
/// normally (exit 0) with a summary.
/// Latency budget (per compensation mode): the largest delay d such that every run with a
/// delay <= d held (a monotone prefix: a lucky row above a broken one does not raise it);
/// none if the 0 ms run broke.

#include <optional>
#include <string>
#include <vector>

namespace skyarm::tools::sweep {

enum class Link { kEstimate, kState, kCommand, kRoundtrip };
enum class CompensationMode { kOff, kOn, kBoth };

/// "estimate" | "state" | "command" | "roundtrip"; std::invalid_argument naming --link otherwise.
Link parse_link(const std::string& text);
const char* to_string(Link link);
/// "off" | "on" | "both"; std::invalid_argument naming --compensation otherwise.
CompensationMode parse_compensation(const std::string& text);
/// The compensation settings to run, in order: {false}, {true} or {false, true}.
std::vector<bool> compensation_runs(CompensationMode mode);
/// Processes that get the netem spec for `link` (names in deploy/launch/demo.yaml).
std::vector<std::string> netem_processes(Link link);
/// "delay=<d>ms" (d printed exactly, e.g. "delay=0.5ms").
std::string netem_spec(double delay_ms);

/// "0,1,2,5" (milliseconds, comma-separated, no unit): non-negative, finite, strictly
/// increasing, at most 1000 ms each (the netem cap is 60 s; a sweep row beyond the plant's
/// stale limits says nothing more), at least one. std::invalid_argument naming --delays and the
/// offending element otherwise.
std::vector<double> parse_delays(const std::string& text);
/// --duration: > 0 and finite, or absent (the scenario's).
void check_duration(const std::optional<double>& duration);

struct RunRow {
  double delay_ms = 0.0;
  bool compensation = false;
  int exit_code = 0;                    ///< of the launch (0 ok)
  bool have_summary = false;            ///< the logger wrote summary.json
  std::optional<double> settling_s;     ///< tracking settling time (all coordinates in band)
  /// Worst max_i |w_i| after Tc2 + Tc3; inf: diverged or no result; nullopt: the run ended
  /// before Tc2 + Tc3 (not evaluated).
  std::optional<double> residual;
  std::string tracking_verdict = "n/a"; ///< "held" | "violated" | "not evaluated" | "n/a"
  std::optional<double> observer_worst; ///< worst ||delta - delta_hat|| after Tc1 (nullopt: not evaluated)
  std::string observer_verdict = "n/a";
  std::optional<long long> deadline_misses;  ///< monitor report: sum over topics
  /// "held" (report all_held) | "broken" (a promise broken) | "pending" (none broken, not all
  /// checked: the run ended before a deadline) | "n/a" (no monitor report)
  std::string monitor_verdict = "n/a";
  std::optional<double> loop_p50_ms;    ///< monitor report latency.plant_loop.p50_ms
  std::string note;                     ///< why a run gave no result, the broken promises' causes

  /// Every promise held (see the file comment).
  bool all_held() const;
};

/// Fills the result fields of `row` from the logger's summary.json (`summary_path`, law
/// pt-aftsmc or the only law in it) and the monitor's report (`monitor_path`, may not exist).
/// A missing or malformed file is a note on the row, never an exception.
void read_run_outputs(const std::string& summary_path, const std::string& monitor_path, RunRow* row);

/// CSV: header + one line per row (columns: see kCsvHeader in sweep.cpp).
std::string csv_table(const std::vector<RunRow>& rows, const std::string& link);
/// Markdown: a title line, how it was run, and one table row per run.
std::string markdown_table(const std::vector<RunRow>& rows, const std::string& link,
                           const std::string& context);

/// The budget for one compensation setting (see the file comment); std::nullopt: none held.
std::optional<double> latency_budget_ms(const std::vector<RunRow>& rows, bool compensation);
/// The monitor config fragment: `monitor: {latency_budget_s: ...}` with comments saying how it
/// was measured; without a budget, only comments (the monitor keeps its own default).
std::string budget_yaml(const std::optional<double>& budget_off_ms,
                        const std::optional<double>& budget_on_ms, const std::string& link,
                        const std::string& context);

}  // namespace skyarm::tools::sweep
