#include "tools/skyarm/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace skyarm::tools::sweep {

using nlohmann::json;

Link parse_link(const std::string& text) {
  if (text == "estimate") return Link::kEstimate;
  if (text == "state") return Link::kState;
  if (text == "command") return Link::kCommand;
  if (text == "roundtrip") return Link::kRoundtrip;
  throw std::invalid_argument("--link '" + text + "': must be one of estimate, state, command, roundtrip");
}

const char* to_string(Link link) {
  switch (link) {
    case Link::kEstimate: return "estimate";
    case Link::kState: return "state";
    case Link::kCommand: return "command";
    case Link::kRoundtrip: return "roundtrip";
  }
  return "?";
}

CompensationMode parse_compensation(const std::string& text) {
  if (text == "off") return CompensationMode::kOff;
  if (text == "on") return CompensationMode::kOn;
  if (text == "both") return CompensationMode::kBoth;
  throw std::invalid_argument("--compensation '" + text + "': must be one of off, on, both");
}

std::vector<bool> compensation_runs(CompensationMode mode) {
  switch (mode) {
    case CompensationMode::kOff: return {false};
    case CompensationMode::kOn: return {true};
    case CompensationMode::kBoth: return {false, true};
  }
  return {false};
}

std::vector<std::string> netem_processes(Link link) {
  switch (link) {
    case Link::kEstimate: return {"observer"};
    case Link::kState: return {"plant"};
    case Link::kCommand: return {"controller"};
    case Link::kRoundtrip: return {"plant", "controller"};
  }
  return {};
}

namespace {
std::string fmt_g(double v, const char* f = "%g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
}  // namespace

std::string netem_spec(double delay_ms) { return "delay=" + fmt_g(delay_ms, "%.9g") + "ms"; }

std::vector<double> parse_delays(const std::string& text) {
  std::vector<double> out;
  std::size_t start = 0;
  int index = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::string where = "--delays '" + text + "': element " + std::to_string(index) + " '" + item + "'";
    if (item.empty()) throw std::invalid_argument(where + ": empty (use e.g. 0,1,2,5)");
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      throw std::invalid_argument(where + ": not a number of milliseconds (no unit: 0,1,2,5)");
    }
    if (used != item.size()) {
      throw std::invalid_argument(where + ": not a number of milliseconds (no unit: 0,1,2,5)");
    }
    if (!std::isfinite(v) || v < 0.0) throw std::invalid_argument(where + ": must be finite and >= 0");
    if (v > 1000.0) throw std::invalid_argument(where + ": must be <= 1000 ms");
    if (!out.empty() && v <= out.back()) throw std::invalid_argument(where + ": delays must be strictly increasing");
    out.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
    ++index;
  }
  return out;
}

void check_duration(const std::optional<double>& duration) {
  if (duration && (!std::isfinite(*duration) || *duration <= 0.0)) {
    throw std::invalid_argument("--duration " + fmt_g(*duration) + ": must be > 0 (s)");
  }
}

bool RunRow::all_held() const {
  if (exit_code != 0 || !have_summary) return false;
  if (monitor_verdict != "n/a") return monitor_verdict == "held";
  return tracking_verdict == "held" && observer_verdict == "held";
}

namespace {

bool read_json(const std::string& path, json* out, std::string* why) {
  std::ifstream in(path);
  if (!in) {
    *why = "no " + path;
    return false;
  }
  try {
    in >> *out;
  } catch (const std::exception& e) {
    *why = path + ": " + e.what();
    return false;
  }
  return true;
}

/// A JSON number, or NaN (null, "nan", "inf" strings: the writers' non-finite forms).
double number_or_nan(const json& j) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (s == "inf") return INFINITY;
    if (s == "-inf") return -INFINITY;
  }
  return NAN;
}

void add_note(RunRow* row, const std::string& note) {
  if (!row->note.empty()) row->note += "; ";
  row->note += note;
}

}  // namespace

void read_run_outputs(const std::string& summary_path, const std::string& monitor_path, RunRow* row) {
  json summary;
  std::string why;
  if (read_json(summary_path, &summary, &why)) {
    try {
      const json& runs = summary.at("runs");
      const json* run = nullptr;
      if (runs.contains("pt-aftsmc")) {
        run = &runs.at("pt-aftsmc");
      } else if (runs.size() == 1) {
        run = &runs.begin().value();
      } else {
        throw std::runtime_error("no pt-aftsmc run in it");
      }
      row->have_summary = true;
      const json& settle = run->at("overall").at("tracking_settling_time");
      if (settle.is_number()) row->settling_s = settle.get<double>();
      bool tracking_seen = false;
      for (const json& g : run->at("guarantees")) {
        const std::string name = g.at("name").get<std::string>();
        const std::string verdict = g.at("verdict").get<std::string>();
        const double worst = number_or_nan(g.at("worst_after_deadline"));
        if (name == "observer") {
          row->observer_verdict = verdict;
          if (verdict != "not evaluated") row->observer_worst = std::isnan(worst) ? INFINITY : worst;
          if (verdict != "not evaluated" && std::isnan(worst)) row->observer_verdict = "violated";
        } else {
          tracking_seen = true;
          row->tracking_verdict = verdict;
          // A non-finite record makes the metric's max NaN (written as null): diverged.
          if (verdict != "not evaluated") row->residual = std::isnan(worst) ? INFINITY : worst;
          if (verdict != "not evaluated" && std::isnan(worst)) {
            row->tracking_verdict = "violated";
            add_note(row, "diverged (non-finite tracking error)");
          }
        }
      }
      if (!tracking_seen) add_note(row, "no tracking guarantee in the summary (law without one)");
      const double final_err = number_or_nan(run->at("overall").at("final_tracking_error"));
      if (!std::isfinite(final_err) && row->tracking_verdict == "held") {
        row->tracking_verdict = "violated";
        row->residual = INFINITY;
        add_note(row, "diverged (non-finite final error)");
      }
    } catch (const std::exception& e) {
      row->have_summary = false;
      add_note(row, summary_path + ": " + e.what());
    }
  } else {
    add_note(row, why);
  }
  if (!row->have_summary) row->residual = INFINITY;  // no result

  json report;
  if (monitor_path.empty() || !read_json(monitor_path, &report, &why)) return;
  try {
    row->monitor_verdict = report.at("all_held").get<bool>() ? "held" : "pending";
    long long misses = 0;
    if (report.contains("deadline_misses")) {
      for (const auto& [topic, m] : report.at("deadline_misses").items()) misses += m.at("total").get<long long>();
    }
    row->deadline_misses = misses;
    if (report.contains("latency") && report.at("latency").contains("plant_loop")) {
      const double p50 = number_or_nan(report.at("latency").at("plant_loop").at("p50_ms"));
      if (std::isfinite(p50)) row->loop_p50_ms = p50;
    }
    if (report.contains("promises")) {
      for (const json& p : report.at("promises")) {
        if (p.value("verdict", "") == "broken") {
          row->monitor_verdict = "broken";
          std::string note = "monitor: " + p.value("subject", "?") + " broken (" + p.value("level", "?") + "), cause " +
                             p.value("cause", "?");
          // The alarm of the first sample over the band (docs/monitor.md): when, against the deadline.
          if (p.contains("paper_band") && p.at("paper_band").value("first_violation_t_s", json()).is_number()) {
            note += ", first violation and alarm at t = " +
                    fmt_g(p.at("paper_band").at("first_violation_t_s").get<double>(), "%.3f") + " s (deadline " +
                    fmt_g(p.value("deadline_s", 0.0), "%.3f") + " s)";
          }
          add_note(row, note);
        }
      }
    }
  } catch (const std::exception& e) {
    row->monitor_verdict = "n/a";
    add_note(row, monitor_path + ": " + e.what());
  }
}

namespace {
std::string opt_num(const std::optional<double>& v, const char* f) { return v ? fmt_g(*v, f) : ""; }
std::string residual_text(double r) { return std::isfinite(r) ? fmt_g(r, "%.3e") : "inf"; }
std::string residual_text(const std::optional<double>& r) { return r ? residual_text(*r) : "n/a"; }
std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += (c == '"') ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return out + "\"";
}
std::string md_escape(const std::string& s) {
  std::string out;
  for (char c : s) out += (c == '|') ? std::string("\\|") : std::string(1, c == '\n' ? ' ' : c);
  return out;
}
}  // namespace

std::string csv_table(const std::vector<RunRow>& rows, const std::string& link) {
  std::ostringstream out;
  out << "link,delay_ms,compensation,exit_code,settling_s,residual_after_tc23,tracking_verdict,"
         "observer_worst_after_tc1,observer_verdict,deadline_misses,monitor_verdict,loop_p50_ms,"
         "all_held,note\n";
  for (const RunRow& r : rows) {
    out << link << ',' << fmt_g(r.delay_ms, "%.9g") << ',' << (r.compensation ? "on" : "off") << ','
        << r.exit_code << ',' << opt_num(r.settling_s, "%.4f") << ',' << residual_text(r.residual) << ','
        << csv_quote(r.tracking_verdict) << ',' << residual_text(r.observer_worst) << ','
        << csv_quote(r.observer_verdict) << ','
        << (r.deadline_misses ? std::to_string(*r.deadline_misses) : std::string()) << ','
        << r.monitor_verdict << ',' << opt_num(r.loop_p50_ms, "%.3f") << ',' << (r.all_held() ? "yes" : "no")
        << ',' << csv_quote(r.note) << '\n';
  }
  return out.str();
}

std::string markdown_table(const std::vector<RunRow>& rows, const std::string& link,
                           const std::string& context) {
  std::ostringstream out;
  out << "# Latency sweep: " << link << " link\n\n" << context << "\n\n";
  out << "| delay (ms) | compensation | tracking settles | residual after Tc2+Tc3 | tracking | "
         "observer worst after Tc1 | observer | deadline misses | monitor | loop p50 (ms) | all held | note |\n";
  out << "| ---: | --- | ---: | ---: | --- | ---: | --- | ---: | --- | ---: | --- | --- |\n";
  for (const RunRow& r : rows) {
    out << "| " << fmt_g(r.delay_ms, "%.9g") << " | " << (r.compensation ? "on" : "off") << " | "
        << (r.settling_s ? fmt_g(*r.settling_s, "%.3f s") : std::string("not settled")) << " | "
        << residual_text(r.residual) << " | " << r.tracking_verdict << " | " << residual_text(r.observer_worst)
        << " | " << r.observer_verdict << " | "
        << (r.deadline_misses ? std::to_string(*r.deadline_misses) : std::string("n/a")) << " | "
        << r.monitor_verdict << " | " << (r.loop_p50_ms ? fmt_g(*r.loop_p50_ms, "%.2f") : std::string("n/a"))
        << " | " << (r.all_held() ? "**yes**" : "no") << " | "
        << md_escape(r.exit_code != 0 ? "exit " + std::to_string(r.exit_code) + (r.note.empty() ? "" : "; " + r.note)
                                      : r.note)
        << " |\n";
  }
  return out.str();
}

std::optional<double> latency_budget_ms(const std::vector<RunRow>& rows, bool compensation) {
  std::vector<const RunRow*> mine;
  for (const RunRow& r : rows) {
    if (r.compensation == compensation) mine.push_back(&r);
  }
  std::sort(mine.begin(), mine.end(), [](const RunRow* a, const RunRow* b) { return a->delay_ms < b->delay_ms; });
  std::optional<double> budget;
  for (const RunRow* r : mine) {
    if (!r->all_held()) break;
    budget = r->delay_ms;
  }
  return budget;
}

std::string budget_yaml(const std::optional<double>& budget_off_ms, const std::optional<double>& budget_on_ms,
                        const std::string& link, const std::string& context) {
  std::ostringstream out;
  out << "# Monitor config fragment written by `skyarm sweep` (tools/skyarm/sweep.h).\n"
      << "# The latency budget: the largest one-way delay injected on the " << link
      << " link at which every promise held\n"
      << "# (the monitor's all_held; the logger's strict bands only where no monitor ran) in this and every smaller row.\n";
  for (std::istringstream lines(context); !lines.eof();) {
    std::string line;
    std::getline(lines, line);
    if (!line.empty()) out << "# " << line << "\n";
  }
  auto say = [&](const char* what, const std::optional<double>& b) {
    out << "# " << what << ": " << (b ? fmt_g(*b, "%.9g") + " ms" : std::string("none (the promise broke at the smallest delay)"))
        << "\n";
  };
  say("compensation off (the paper's law)", budget_off_ms);
  say("compensation on", budget_on_ms);
  if (budget_off_ms && *budget_off_ms > 0.0) {
    out << "monitor:\n  latency_budget_s: " << fmt_g(*budget_off_ms * 1e-3, "%.9g") << "\n";
  } else if (budget_on_ms && *budget_on_ms > 0.0 && !budget_off_ms) {
    out << "# Only the compensated controller has a budget: use it with compensation.enabled: true.\n"
        << "monitor:\n  latency_budget_s: " << fmt_g(*budget_on_ms * 1e-3, "%.9g") << "\n";
  } else {
    out << "# No positive budget: the monitor keeps its configured latency_budget_s.\n";
  }
  return out.str();
}

}  // namespace skyarm::tools::sweep
