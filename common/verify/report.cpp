#include "common/verify/report.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/config/config_error.h"
#include "common/config/scenario_loader.h"

namespace skyarm::verify {

namespace fs = std::filesystem;

namespace {

constexpr const char* kCoord[kDof] = {"x", "y", "z", "phi", "theta", "psi", "q1", "q2"};

std::string g4(double v) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : (v < 0 ? "-inf" : "nan");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

/// JSON has no infinity: a diverged run's score is written as the string "inf".
nlohmann::json jnum(double v) {
  if (std::isfinite(v)) return v;
  return v > 0 ? "inf" : (v < 0 ? "-inf" : "nan");
}
nlohmann::json jopt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.flush();
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

std::string read_text(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw config::ConfigError(path.string(), "<file>", std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

/// A CSV written line by line, checked at close.
class CsvWriter {
 public:
  CsvWriter(const fs::path& path, const std::string& header) : path_(path), file_(std::fopen(path.c_str(), "wb")) {
    if (file_ == nullptr) throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno));
    line(header);
  }
  ~CsvWriter() {
    if (file_ != nullptr) std::fclose(file_);
  }
  void line(const std::string& text) {
    if (std::fputs(text.c_str(), file_) < 0 || std::fputc('\n', file_) == EOF) {
      throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(errno));
    }
  }
  void close() {
    const bool bad = std::ferror(file_) != 0;
    const int rc = std::fclose(file_);
    file_ = nullptr;
    if (bad || rc != 0) throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(errno));
  }

 private:
  fs::path path_;
  FILE* file_;
};

/// Reads a CSV of rows: checks the header, calls f(row) per line; ConfigError naming file and
/// line on anything malformed. Returns the number of rows.
long read_rows(const VerifyConfig& c, const fs::path& path, bool search, const std::function<void(const RunRow&)>& f) {
  std::ifstream in(path);
  if (!in) throw config::ConfigError(path.string(), "<file>", std::string("cannot open: ") + std::strerror(errno));
  std::string line;
  if (!std::getline(in, line) || line != csv_header(c, search)) {
    throw config::ConfigError(path.string(), "line 1", "the header does not match this batch's configuration");
  }
  long n = 0;
  long line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    RunRow row;
    try {
      row = parse_csv_line(c, line, search);
    } catch (const std::invalid_argument& e) {
      throw config::ConfigError(path.string(), "line " + std::to_string(line_no), e.what());
    }
    f(row);
    ++n;
  }
  return n;
}

nlohmann::json shard_json(const ShardInfo& s) {
  return {{"name", s.name}, {"hash", s.hash}, {"shard", s.shard}, {"shards", s.shards},
          {"runs", s.runs}, {"restarts", s.restarts},
          {"run_range", {s.run_range.begin, s.run_range.end}},
          {"restart_range", {s.restart_range.begin, s.restart_range.end}}};
}

ShardInfo make_shard_info(const VerifyConfig& c, int shard, int shards) {
  ShardInfo s;
  s.name = c.name;
  s.hash = config_hash(c);
  s.shard = shard;
  s.shards = shards;
  s.runs = c.runs;
  s.restarts = c.search.restarts;
  s.run_range = shard_range(c.runs, shard, shards);
  s.restart_range = shard_range(c.search.restarts, shard, shards);
  return s;
}

void write_batch_files(const VerifyConfig& c, const fs::path& dir, const ShardInfo& info) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  write_text(dir / "verify.yaml", "# skyarm verify: the canonical configuration of this batch\n" + emit_verify_yaml(c));
  write_text(dir / "scenario.yaml", config::emit_scenario_yaml(c.base));
  write_text(dir / "shard.json", shard_json(info).dump(2) + "\n");
}

bool breaks_any(const RunRow& r) {
  return r.diverged || r.observer_verdict == sim::Verdict::kViolated ||
         (r.has_pt && r.pt_verdict == sim::Verdict::kViolated);
}

/// Whether a row breaks the bound the objective measures.
bool breaks_objective(const VerifyConfig& c, const RunRow& r) {
  if (r.diverged) return true;
  switch (c.objective) {
    case Objective::kResidual: return r.has_pt && r.pt_verdict == sim::Verdict::kViolated;
    case Objective::kSettlingTime:
      return r.has_pt && (!r.settling || *r.settling > c.base.controller.settling_bound());
    case Objective::kObserver: return r.observer_verdict == sim::Verdict::kViolated;
  }
  return false;
}

struct Promise {
  long n = 0, held = 0, violated = 0, not_evaluated = 0;
  void add(sim::Verdict v) {
    ++n;
    held += v == sim::Verdict::kHeld;
    violated += v == sim::Verdict::kViolated;
    not_evaluated += v == sim::Verdict::kNotEvaluated;
  }
  nlohmann::json json(const std::string& quantity, double deadline, double band) const {
    const long evaluated = held + violated;
    const auto ci = wilson_interval(held, evaluated);
    return {{"quantity", quantity}, {"deadline_s", deadline}, {"band", band}, {"runs", n},
            {"held", held}, {"violated", violated}, {"not_evaluated", not_evaluated},
            {"fraction_held", evaluated > 0 ? nlohmann::json(static_cast<double>(held) / evaluated) : nlohmann::json()},
            {"ci95_wilson", {ci.first, ci.second}}};
  }
};

struct EnvelopeBin {
  long runs = 0, held = 0;
  double max_residual = 0.0, sum_residual = 0.0, max_observer = 0.0;
};

struct Envelope {
  int id = 0;
  double lo = 0.0, hi = 0.0;
  std::vector<EnvelopeBin> bins;
};

struct Ranked {
  RunRow row;
  bool search = false;
};

/// The value the envelope bins a run by: a delay as applied (whole periods).
double effective_value(const VerifyConfig& c, const RunRow& r, int id) {
  const double v = r.params.value[static_cast<std::size_t>(id)];
  if (id == kStateDelay || id == kCommandDelay) {
    return static_cast<double>(std::llround(v / c.base.control_period)) * c.base.control_period;
  }
  return v;
}

class Aggregator {
 public:
  explicit Aggregator(const VerifyConfig& c) : c_(c), hist_(static_cast<std::size_t>(c.histogram_bins), 0) {
    for (const Dimension& d : c.dimensions) {
      if (d.id == kLaw || !d.varies()) continue;
      Envelope e;
      e.id = d.id;
      e.lo = d.range_lo();
      e.hi = d.range_hi();
      e.bins.resize(d.distribution == Distribution::kGrid ? static_cast<std::size_t>(d.points) : 10);
      envelopes_.push_back(std::move(e));
    }
  }

  void add_run(const RunRow& r) {
    ++runs_;
    diverged_ += r.diverged;
    observer_.add(r.observer_verdict);
    if (r.observer_verdict == sim::Verdict::kViolated && r.max_disturbance_rate <= c_.base.observer.sigma) {
      ++observer_violated_with_assumption_;
    }
    if (r.has_pt) pt_.add(r.pt_verdict);
    all_held_ += !breaks_any(r);
    if (r.settling) {
      ++settled_;
      const double t = *r.settling;
      settled_by_deadline_ += t <= tc23() + 1e-9;
      settling_sum_ += t;
      settling_min_ = std::min(settling_min_, t);
      settling_max_ = std::max(settling_max_, t);
      const double width = c_.base.duration / c_.histogram_bins;
      const std::size_t b = std::min(hist_.size() - 1, static_cast<std::size_t>(std::max(0.0, std::floor(t / width))));
      ++hist_[b];
    }
    for (Envelope& e : envelopes_) {
      const double v = effective_value(c_, r, e.id);
      const double f = e.hi > e.lo ? (v - e.lo) / (e.hi - e.lo) : 0.0;
      const long nb = static_cast<long>(e.bins.size());
      // A grid's points are the bin centres; other ranges split into equal bins.
      long b = nb;
      const Dimension* d = c_.find(e.id);
      if (d->distribution == Distribution::kGrid) {
        b = std::lround(f * static_cast<double>(nb - 1));
      } else {
        b = static_cast<long>(std::floor(f * static_cast<double>(nb)));
      }
      EnvelopeBin& bin = e.bins[static_cast<std::size_t>(std::clamp(b, 0L, nb - 1))];
      ++bin.runs;
      bin.held += !breaks_any(r);
      const double res = r.diverged ? INFINITY : r.residual();
      bin.max_residual = std::max(bin.max_residual, res);
      bin.sum_residual += res;
      bin.max_observer = std::max(bin.max_observer, r.diverged ? INFINITY : r.observer_worst);
    }
    rank({r, false});
  }

  void add_search(const RunRow& r) {
    ++restarts_;
    evaluations_ += r.evaluations;
    restarts_breaking_ += breaks_objective(c_, r);
    if (!have_search_best_ || r.score > search_best_.score) {
      search_best_ = r;
      have_search_best_ = true;
    }
    rank({r, true});
  }

  const std::vector<Ranked>& worst() const { return worst_; }

  nlohmann::json report() const {
    nlohmann::json j;
    nlohmann::json dims = nlohmann::json::array();
    for (const Dimension& d : c_.dimensions) {
      nlohmann::json dj{{"name", dimension_name(d.id)}, {"distribution", to_string(d.distribution)}};
      switch (d.distribution) {
        case Distribution::kFixed: dj["value"] = d.value; break;
        case Distribution::kUniform: dj["min"] = d.min; dj["max"] = d.max; break;
        case Distribution::kGrid: dj["min"] = d.min; dj["max"] = d.max; dj["points"] = d.points; break;
        case Distribution::kNormal:
          dj["mean"] = d.mean;
          dj["stddev"] = d.stddev;
          if (d.has_bounds) {
            dj["min"] = d.min;
            dj["max"] = d.max;
          }
          break;
        case Distribution::kChoice: {
          nlohmann::json laws = nlohmann::json::array();
          for (control::Law l : d.laws) laws.push_back(control::to_string(l));
          dj["values"] = laws;
          break;
        }
      }
      dims.push_back(dj);
    }
    j["config"] = {{"name", c_.name}, {"hash", config_hash(c_)}, {"runs", c_.runs},
                   {"seed", std::to_string(c_.seed)}, {"law", control::to_string(c_.law)},
                   {"scenario", c_.base.name}, {"duration_s", c_.base.duration},
                   {"control_period_s", c_.base.control_period}, {"dimensions", dims},
                   {"objective", to_string(c_.objective)}, {"compensation", c_.compensation},
                   {"observer_delayed", c_.observer_delayed},
                   {"search", {{"restarts", c_.search.restarts}, {"iterations", c_.search.iterations},
                               {"initial_step", c_.search.initial_step}}}};
    j["bounds"] = {{"Tc1_s", c_.base.observer.Tc1}, {"Tc2_plus_Tc3_s", tc23()},
                   {"tracking_band", c_.base.metrics.tracking_band},
                   {"observer_band", c_.base.metrics.observer_band}, {"sigma", c_.base.observer.sigma}};
    j["runs"] = runs_;
    j["diverged"] = diverged_;
    const auto all_ci = wilson_interval(all_held_, runs_);
    j["all_promises_held"] = {{"runs", runs_}, {"held", all_held_},
                              {"fraction", runs_ > 0 ? static_cast<double>(all_held_) / runs_ : 0.0},
                              {"ci95_wilson", {all_ci.first, all_ci.second}}};
    nlohmann::json promises;
    promises["observer"] = observer_.json("||delta - delta_hat||", c_.base.observer.Tc1, c_.base.metrics.observer_band);
    promises["observer"]["violated_with_rate_within_sigma"] = observer_violated_with_assumption_;
    if (pt_.n > 0) promises["pt-aftsmc"] = pt_.json("max_i |w_i|", tc23(), c_.base.metrics.tracking_band);
    j["promises"] = promises;

    const double width = c_.base.duration / c_.histogram_bins;
    nlohmann::json counts = nlohmann::json::array();
    for (long n : hist_) counts.push_back(n);
    auto quantile = [&](double q) -> nlohmann::json {  // upper edge of the bin reaching q
      if (settled_ == 0) return nullptr;
      const long target = static_cast<long>(std::ceil(q * static_cast<double>(settled_)));
      long acc = 0;
      for (std::size_t b = 0; b < hist_.size(); ++b) {
        acc += hist_[b];
        if (acc >= std::max(1L, target)) return std::min(settling_max_, width * static_cast<double>(b + 1));
      }
      return settling_max_;
    };
    j["settling"] = {{"runs", runs_}, {"settled", settled_}, {"not_settled", runs_ - settled_},
                     {"settled_by_Tc2_plus_Tc3", settled_by_deadline_},
                     {"min_s", settled_ ? nlohmann::json(settling_min_) : nlohmann::json()},
                     {"max_s", settled_ ? nlohmann::json(settling_max_) : nlohmann::json()},
                     {"mean_s", settled_ ? nlohmann::json(settling_sum_ / settled_) : nlohmann::json()},
                     {"p50_s", quantile(0.5)}, {"p95_s", quantile(0.95)}, {"p99_s", quantile(0.99)},
                     {"histogram", {{"bin_width_s", width}, {"counts", counts}}}};

    nlohmann::json env = nlohmann::json::array();
    for (const Envelope& e : envelopes_) {
      nlohmann::json bins = nlohmann::json::array();
      const double nb = static_cast<double>(e.bins.size());
      const bool grid = c_.find(e.id)->distribution == Distribution::kGrid;
      for (std::size_t b = 0; b < e.bins.size(); ++b) {
        const EnvelopeBin& bin = e.bins[b];
        double lo, hi;
        if (grid) {
          const double step = (e.hi - e.lo) / (nb - 1.0);
          lo = e.lo + step * (static_cast<double>(b) - 0.5);
          hi = e.lo + step * (static_cast<double>(b) + 0.5);
        } else {
          lo = e.lo + (e.hi - e.lo) * static_cast<double>(b) / nb;
          hi = e.lo + (e.hi - e.lo) * static_cast<double>(b + 1) / nb;
        }
        bins.push_back({{"lo", lo}, {"hi", hi}, {"runs", bin.runs}, {"all_held", bin.held},
                        {"max_residual", bin.runs ? jnum(bin.max_residual) : nlohmann::json()},
                        {"mean_residual", bin.runs ? jnum(bin.sum_residual / bin.runs) : nlohmann::json()},
                        {"max_observer_error", bin.runs ? jnum(bin.max_observer) : nlohmann::json()}});
      }
      env.push_back({{"dimension", dimension_name(e.id)}, {"bins", bins}});
    }
    j["envelope"] = env;

    nlohmann::json worst = nlohmann::json::array();
    for (std::size_t k = 0; k < worst_.size(); ++k) {
      const std::string file = "worst/worst-" + std::to_string(k + 1) + ".yaml";
      worst.push_back(row_json(worst_[k].row, worst_[k].search, file, k + 1));
    }
    j["worst"] = worst;
    nlohmann::json search{{"restarts", restarts_}, {"evaluations", evaluations_},
                          {"objective", to_string(c_.objective)},
                          {"restarts_breaking_the_bound", restarts_breaking_}};
    if (have_search_best_) {
      search["worst"] = row_json(search_best_, true, "", 0);
      search["breaks_the_bound"] = breaks_objective(c_, search_best_);
    }
    j["search"] = search;
    return j;
  }

 private:
  double tc23() const { return c_.base.controller.settling_bound(); }

  static bool worse(const Ranked& a, const Ranked& b) {
    if (a.row.score != b.row.score) return a.row.score > b.row.score;
    if (a.search != b.search) return !a.search;
    return a.row.index < b.row.index;
  }

  void rank(Ranked r) {
    if (c_.worst == 0) return;
    if (static_cast<int>(worst_.size()) == c_.worst && !worse(r, worst_.back())) return;
    worst_.insert(std::upper_bound(worst_.begin(), worst_.end(), r, worse), std::move(r));
    if (static_cast<int>(worst_.size()) > c_.worst) worst_.pop_back();
  }

  nlohmann::json row_json(const RunRow& r, bool search, const std::string& file, std::size_t rank) const {
    nlohmann::json params;
    for (const Dimension& d : c_.dimensions) {
      if (d.id == kLaw) continue;
      params[dimension_name(d.id)] = r.params.value[static_cast<std::size_t>(d.id)];
    }
    const sim::LoopDelays delays = delays_of(c_, r.params);
    nlohmann::json settling_c;
    for (int i = 0; i < kDof; ++i) settling_c[kCoord[i]] = jopt(r.settling_coordinate[static_cast<std::size_t>(i)]);
    nlohmann::json j{{"source", search ? "search" : "sample"}, {search ? "restart" : "index", r.index},
                     {"seed", r.seed}, {"law", control::to_string(r.params.law)}, {"params", params},
                     {"state_delay_steps", delays.state_steps}, {"command_delay_steps", delays.command_steps},
                     {"score", jnum(r.score)}, {"diverged", r.diverged}, {"settling_s", jopt(r.settling)},
                     {"settling_by_coordinate_s", settling_c},
                     {"pt_verdict", r.has_pt ? sim::to_string(r.pt_verdict) : "n/a"},
                     {"pt_worst_after_deadline", jnum(r.pt_worst)},
                     {"observer_verdict", sim::to_string(r.observer_verdict)},
                     {"observer_worst_after_deadline", jnum(r.observer_worst)},
                     {"peak_abs_u", jnum(r.peak_abs_u)}, {"max_disturbance_rate", jnum(r.max_disturbance_rate)},
                     {"final_tracking_error", jnum(r.final_tracking_error)},
                     {"saturated_steps", r.saturated_steps}};
    if (search) j["evaluations"] = r.evaluations;
    if (!file.empty()) {
      j["rank"] = rank;
      j["scenario_file"] = file;
      j["replay"] = replay_command(c_, r.params, file, "replay-" + std::to_string(rank));
    }
    return j;
  }

  const VerifyConfig& c_;
  long runs_ = 0, diverged_ = 0, all_held_ = 0, observer_violated_with_assumption_ = 0;
  Promise observer_, pt_;
  long settled_ = 0, settled_by_deadline_ = 0;
  double settling_sum_ = 0.0, settling_min_ = INFINITY, settling_max_ = 0.0;
  std::vector<long> hist_;
  std::vector<Envelope> envelopes_;
  std::vector<Ranked> worst_;
  int restarts_ = 0;
  long evaluations_ = 0, restarts_breaking_ = 0;
  RunRow search_best_;
  bool have_search_best_ = false;
};

std::string markdown(const VerifyConfig& c, const nlohmann::json& j) {
  std::ostringstream md;
  auto s = [](const nlohmann::json& v) -> std::string {
    if (v.is_null()) return "-";
    if (v.is_string()) return v.get<std::string>();
    if (v.is_number_integer()) return std::to_string(v.get<long long>());
    if (v.is_number()) return g4(v.get<double>());
    if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
    return v.dump();
  };
  md << "# skyarm verify: " << c.name << "\n\n"
     << j["runs"] << " runs of `" << c.base.name << "` (" << g4(c.base.duration) << " s, h = "
     << g4(c.base.control_period) << " s), law " << s(j["config"]["law"])
     << (c.find(kLaw) ? " (a choice per run)" : "") << ", master seed " << c.seed << ", config hash `"
     << s(j["config"]["hash"]) << "`.\n\n";
  md << "Dimensions:";
  for (const auto& d : j["config"]["dimensions"]) {
    md << " `" << s(d["name"]) << "` " << s(d["distribution"]);
    if (d.contains("min")) md << " [" << s(d["min"]) << ", " << s(d["max"]) << "]";
    if (d.contains("mean")) md << " mean " << s(d["mean"]) << " sd " << s(d["stddev"]);
    if (d.contains("value")) md << " " << s(d["value"]);
    md << ";";
  }
  md << "\n\n## Promises\n\n| promise | deadline | band | runs | held | violated | not evaluated | fraction held | 95 % CI (Wilson) |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const char* name : {"observer", "pt-aftsmc"}) {
    if (!j["promises"].contains(name)) continue;
    const auto& p = j["promises"][name];
    std::string quantity = s(p["quantity"]);  // its bars would split the table's cells
    for (std::size_t at = quantity.find('|'); at != std::string::npos; at = quantity.find('|', at + 2)) {
      quantity.replace(at, 1, "\\|");
    }
    md << "| " << name << " (" << quantity << ") | " << s(p["deadline_s"]) << " s | " << s(p["band"])
       << " | " << s(p["runs"]) << " | " << s(p["held"]) << " | " << s(p["violated"]) << " | "
       << s(p["not_evaluated"]) << " | " << s(p["fraction_held"]) << " | [" << s(p["ci95_wilson"][0])
       << ", " << s(p["ci95_wilson"][1]) << "] |\n";
  }
  md << "\nEvery promise held (and not diverged): " << s(j["all_promises_held"]["held"]) << " / " << j["runs"]
     << " (95 % CI [" << s(j["all_promises_held"]["ci95_wilson"][0]) << ", "
     << s(j["all_promises_held"]["ci95_wilson"][1]) << "]); diverged: " << j["diverged"]
     << "; observer violations with the measured ||d delta/dt|| <= sigma = " << g4(c.base.observer.sigma) << ": "
     << s(j["promises"]["observer"]["violated_with_rate_within_sigma"]) << ".\n\n";
  const auto& st = j["settling"];
  md << "## Settling time (max_i |w_i| <= " << g4(c.base.metrics.tracking_band) << ")\n\n"
     << "Settled: " << s(st["settled"]) << " / " << s(st["runs"]) << "; by Tc2 + Tc3 = "
     << s(j["bounds"]["Tc2_plus_Tc3_s"]) << " s: " << s(st["settled_by_Tc2_plus_Tc3"]) << ". min "
     << s(st["min_s"]) << " s, mean " << s(st["mean_s"]) << " s, p50 <= " << s(st["p50_s"]) << " s, p95 <= "
     << s(st["p95_s"]) << " s, p99 <= " << s(st["p99_s"]) << " s, max " << s(st["max_s"])
     << " s (quantiles: upper edge of a " << s(st["histogram"]["bin_width_s"]) << " s histogram bin).\n\n";
  md << "## Envelope\n\nPer bin of each varying dimension: runs, runs where every promise held, and the residual "
        "(worst max_i |w_i| after Tc2 + Tc3; the final error for laws without a deadline).\n\n";
  for (const auto& e : j["envelope"]) {
    md << "### " << s(e["dimension"]) << "\n\n| bin | runs | all held | max residual | mean residual | max observer error |\n"
       << "| --- | --- | --- | --- | --- | --- |\n";
    for (const auto& b : e["bins"]) {
      md << "| [" << s(b["lo"]) << ", " << s(b["hi"]) << ") | " << s(b["runs"]) << " | " << s(b["all_held"])
         << " | " << s(b["max_residual"]) << " | " << s(b["mean_residual"]) << " | " << s(b["max_observer_error"]) << " |\n";
    }
    md << "\n";
  }
  md << "## Worst runs (objective: " << to_string(c.objective) << ")\n\n"
     << "| rank | source | run | score | settling | residual after Tc2+Tc3 | observer after Tc1 | diverged | scenario |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& w : j["worst"]) {
    const bool search = s(w["source"]) == "search";
    md << "| " << s(w["rank"]) << " | " << s(w["source"]) << " | " << s(search ? w["restart"] : w["index"]) << " | "
       << s(w["score"]) << " | " << s(w["settling_s"]) << " | " << s(w["pt_worst_after_deadline"]) << " ("
       << s(w["pt_verdict"]) << ") | " << s(w["observer_worst_after_deadline"]) << " (" << s(w["observer_verdict"])
       << ") | " << s(w["diverged"]) << " | `" << s(w["scenario_file"]) << "` |\n";
  }
  md << "\nReplay: `worst/replay.sh` (each line: `" << (j["worst"].empty() ? std::string("-") : s(j["worst"][0]["replay"]))
     << "`, ...).\n\n";
  const auto& se = j["search"];
  md << "## Worst-case search\n\n";
  if (s(se["restarts"]) == "0") {
    md << "Not run (search.restarts = 0).\n";
  } else {
    const auto& w = se["worst"];
    md << s(se["restarts"]) << " restarts, " << s(se["evaluations"]) << " runs, objective " << s(se["objective"])
       << ". Worst found: score " << s(w["score"]) << " (restart " << s(w["restart"]) << ", settling "
       << s(w["settling_s"]) << " s, residual " << s(w["pt_worst_after_deadline"]) << ", observer "
       << s(w["observer_worst_after_deadline"]) << "); it " << (se["breaks_the_bound"].get<bool>() ? "BREAKS" : "does not break")
       << " the theorem's bound. Restarts whose worst breaks it: " << s(se["restarts_breaking_the_bound"]) << ".\n";
  }
  return md.str();
}

}  // namespace

std::pair<double, double> wilson_interval(long k, long n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2.0 * nn)) / denom;
  const double half = z / denom * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::pair<int, int> parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  auto whole = [](const std::string& s) {
    return !s.empty() && s.size() <= 6 && s.find_first_not_of("0123456789") == std::string::npos;
  };
  if (slash == std::string::npos || !whole(text.substr(0, slash)) || !whole(text.substr(slash + 1))) {
    throw std::invalid_argument("--shard '" + text + "': expected I/N with 0 <= I < N (e.g. 0/4)");
  }
  const int i = std::stoi(text.substr(0, slash));
  const int n = std::stoi(text.substr(slash + 1));
  if (n < 1) throw std::invalid_argument("--shard '" + text + "': the shard count N must be >= 1");
  if (i >= n) {
    throw std::invalid_argument("--shard '" + text + "': shard index " + std::to_string(i) +
                                " out of range for " + std::to_string(n) + " shards (0.." + std::to_string(n - 1) + ")");
  }
  return {i, n};
}

SliceStats run_slice(const VerifyConfig& c, const std::string& dir_text, int shard, int shards, int jobs,
                     const std::function<void(long, long)>& progress) {
  if (shards < 1 || shard < 0 || shard >= shards) {
    throw std::invalid_argument("shard index " + std::to_string(shard) + " out of range for " + std::to_string(shards) + " shards");
  }
  if (static_cast<long>(shards) > c.runs) {
    throw std::invalid_argument(std::to_string(shards) + " shards for " + std::to_string(c.runs) +
                                " runs: every shard needs at least one run");
  }
  const fs::path dir(dir_text);
  const ShardInfo info = make_shard_info(c, shard, shards);
  write_batch_files(c, dir, info);
  SliceStats stats;
  const auto start = std::chrono::steady_clock::now();
  const long total = (info.run_range.end - info.run_range.begin) + (info.restart_range.end - info.restart_range.begin);
  long done = 0;
  {
    CsvWriter csv(dir / "runs.csv", csv_header(c, false));
    run_ordered(info.run_range.begin, info.run_range.end, jobs, [&c](long i) { return evaluate_run(c, i); },
                [&](const RunRow& r) {
                  csv.line(csv_line(c, r, false));
                  ++stats.runs;
                  ++stats.evaluations;
                  if (progress) progress(++done, total);
                });
    csv.close();
  }
  {
    CsvWriter csv(dir / "search.csv", csv_header(c, true));
    run_ordered(info.restart_range.begin, info.restart_range.end, jobs,
                [&c](long r) { return search_restart(c, static_cast<int>(r)); },
                [&](const RunRow& r) {
                  csv.line(csv_line(c, r, true));
                  ++stats.restarts;
                  stats.evaluations += r.evaluations;
                  if (progress) progress(++done, total);
                });
    csv.close();
  }
  stats.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

VerifyConfig load_batch_config(const std::string& dir) {
  const fs::path p = fs::path(dir) / "verify.yaml";
  if (!fs::exists(p)) throw config::ConfigError(p.string(), "<file>", "missing: not a skyarm verify batch directory");
  return load_verify_config(p.string());
}

ShardInfo load_shard_info(const std::string& dir) {
  const fs::path p = fs::path(dir) / "shard.json";
  const std::string text = read_text(p);
  ShardInfo s;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    s.name = j.at("name").get<std::string>();
    s.hash = j.at("hash").get<std::string>();
    s.shard = j.at("shard").get<int>();
    s.shards = j.at("shards").get<int>();
    s.runs = j.at("runs").get<long>();
    s.restarts = j.at("restarts").get<int>();
    s.run_range = {j.at("run_range").at(0).get<long>(), j.at("run_range").at(1).get<long>()};
    s.restart_range = {j.at("restart_range").at(0).get<long>(), j.at("restart_range").at(1).get<long>()};
  } catch (const nlohmann::json::exception& e) {
    throw config::ConfigError(p.string(), "<document>", std::string("malformed shard file: ") + e.what());
  }
  return s;
}

VerifyConfig merge_shards(const std::vector<std::string>& dirs, const std::string& out_text) {
  if (dirs.empty()) throw std::invalid_argument("merge: no shard directories given");
  std::vector<std::pair<ShardInfo, std::string>> shards;
  for (const std::string& d : dirs) shards.emplace_back(load_shard_info(d), d);
  const ShardInfo& first = shards.front().first;
  for (const auto& [info, d] : shards) {
    if (info.hash != first.hash) {
      throw config::ConfigError(d, "shard.json", "configuration hash " + info.hash + " differs from " + first.hash +
                                                     " of " + shards.front().second +
                                                     ": the shards come from different configurations");
    }
    if (info.shards != first.shards) {
      throw config::ConfigError(d, "shard.json", "shard count " + std::to_string(info.shards) + " differs from " +
                                                     std::to_string(first.shards) + " of " + shards.front().second);
    }
  }
  std::sort(shards.begin(), shards.end(), [](const auto& a, const auto& b) { return a.first.shard < b.first.shard; });
  for (std::size_t k = 0; k < shards.size(); ++k) {
    if (k > 0 && shards[k].first.shard == shards[k - 1].first.shard) {
      throw config::ConfigError(shards[k].second, "shard.json", "shard " + std::to_string(shards[k].first.shard) +
                                                                    " given twice (also " + shards[k - 1].second + ")");
    }
  }
  for (int k = 0, j = 0; k < first.shards; ++k) {
    if (j >= static_cast<int>(shards.size()) || shards[static_cast<std::size_t>(j)].first.shard != k) {
      throw config::ConfigError(out_text, "merge", "shard " + std::to_string(k) + " of " +
                                                       std::to_string(first.shards) + " is missing");
    }
    ++j;
  }
  const VerifyConfig c = load_batch_config(shards.front().second);
  if (config_hash(c) != first.hash) {
    throw config::ConfigError(shards.front().second, "verify.yaml", "does not match the hash in shard.json (edited?)");
  }
  const fs::path out(out_text);
  for (const auto& [info, d] : shards) {
    if (fs::exists(out) && fs::equivalent(out, d)) {
      throw std::invalid_argument("merge: --out " + out_text + " is one of the shard directories");
    }
  }
  write_batch_files(c, out, make_shard_info(c, 0, 1));
  for (const bool search : {false, true}) {
    const char* file = search ? "search.csv" : "runs.csv";
    CsvWriter csv(out / file, csv_header(c, search));
    for (const auto& [info, d] : shards) {
      const Range range = search ? info.restart_range : info.run_range;
      long expect = range.begin;
      const fs::path path = fs::path(d) / file;
      read_rows(c, path, search, [&](const RunRow& r) {
        if (r.index != expect) {
          throw config::ConfigError(path.string(), "index", "row " + std::to_string(r.index) + " where " +
                                                                std::to_string(expect) + " was expected");
        }
        ++expect;
        csv.line(csv_line(c, r, search));
      });
      if (expect != range.end) {
        throw config::ConfigError(path.string(), "<file>", "has rows " + std::to_string(range.begin) + ".." +
                                                               std::to_string(expect - 1) + ", expected up to " +
                                                               std::to_string(range.end - 1) + " (an unfinished shard?)");
      }
    }
    csv.close();
  }
  return c;
}

std::string replay_command(const VerifyConfig& c, const RunParams& p, const std::string& file, const std::string& out) {
  const sim::LoopDelays d = delays_of(c, p);
  auto ms = [&](int steps) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.12gms", steps * c.base.control_period * 1e3);
    return std::string(buf);
  };
  std::string cmd = "skyarm sim --scenario " + file + " --law " + control::to_string(p.law) + " --no-plots --out " + out;
  if (d.state_steps != 0) cmd += " --delay-state " + ms(d.state_steps);
  if (d.command_steps != 0) cmd += " --delay-command " + ms(d.command_steps);
  if (!d.observer_delayed && d.state_steps != 0) cmd += " --delay-observer false";
  if (d.compensation) cmd += " --compensation";
  return cmd;
}

nlohmann::json write_report(const VerifyConfig& c, const std::string& dir_text) {
  const fs::path dir(dir_text);
  Aggregator agg(c);
  const long runs = read_rows(c, dir / "runs.csv", false, [&](const RunRow& r) { agg.add_run(r); });
  if (runs != c.runs) {
    throw config::ConfigError((dir / "runs.csv").string(), "<file>", "has " + std::to_string(runs) +
                                                                         " rows, the batch has " + std::to_string(c.runs));
  }
  const long restarts = read_rows(c, dir / "search.csv", true, [&](const RunRow& r) { agg.add_search(r); });
  if (restarts != c.search.restarts) {
    throw config::ConfigError((dir / "search.csv").string(), "<file>", "has " + std::to_string(restarts) +
                                                                           " rows, the batch has " + std::to_string(c.search.restarts));
  }
  const nlohmann::json j = agg.report();
  write_text(dir / "report.json", j.dump(2) + "\n");
  write_text(dir / "report.md", markdown(c, j));
  const fs::path worst = dir / "worst";
  std::error_code ec;
  fs::remove_all(worst, ec);
  fs::create_directories(worst, ec);
  if (ec) throw std::runtime_error("cannot create " + worst.string() + ": " + ec.message());
  std::string replay = "#!/bin/sh\n# The worst runs of this batch, replayed one by one by `skyarm sim` (SKYARM: the binary).\n"
                       "set -e\ncd \"$(dirname \"$0\")\"\nSKYARM=\"${SKYARM:-skyarm}\"\n";
  for (std::size_t k = 0; k < agg.worst().size(); ++k) {
    const Ranked& w = agg.worst()[k];
    const std::string name = "worst-" + std::to_string(k + 1) + ".yaml";
    sim::Scenario s = apply(c, w.row.params);
    s.name = c.base.name + "-worst-" + std::to_string(k + 1);
    std::string cmd = replay_command(c, w.row.params, name, "replay-" + std::to_string(k + 1));
    std::string header = "# skyarm verify '" + c.name + "', worst run " + std::to_string(k + 1) + ": " +
                         (w.search ? "search restart " : "run ") + std::to_string(w.row.index) + ", score " +
                         g4(w.row.score) + " (" + to_string(c.objective) + ")\n# replay: " + cmd + "\n";
    write_text(worst / name, header + config::emit_scenario_yaml(s));
    replay += "\"$SKYARM\" " + cmd.substr(std::strlen("skyarm ")) + "\n";
  }
  write_text(worst / "replay.sh", replay);
  fs::permissions(worst / "replay.sh", fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add, ec);
  return j;
}

}  // namespace skyarm::verify
