#include "common/verify/engine.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/sim/closed_loop.h"

namespace skyarm::verify {

namespace {

constexpr const char* kCoord[kDof] = {"x", "y", "z", "phi", "theta", "psi", "q1", "q2"};

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string opt(const std::optional<double>& v) { return v ? num(*v) : std::string(); }

const char* verdict_text(sim::Verdict v) {
  switch (v) {
    case sim::Verdict::kHeld: return "held";
    case sim::Verdict::kViolated: return "violated";
    case sim::Verdict::kNotEvaluated: return "not_evaluated";
  }
  return "?";
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (ch != '\r') {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

/// Declared dimensions other than the law, in canonical order.
std::vector<int> value_columns(const VerifyConfig& c) {
  std::vector<int> ids;
  for (const Dimension& d : c.dimensions) {
    if (d.id != kLaw) ids.push_back(d.id);
  }
  return ids;
}

}  // namespace

double RunRow::residual() const {
  if (has_pt && pt_verdict != sim::Verdict::kNotEvaluated) return pt_worst;
  return final_tracking_error;
}

double score_of(Objective objective, const RunRow& row, double duration) {
  if (row.diverged) return INFINITY;
  switch (objective) {
    case Objective::kResidual: return row.residual();
    case Objective::kSettlingTime: {
      if (row.settling) return *row.settling;
      const double e = row.final_tracking_error;
      return duration + e / (1.0 + e);
    }
    case Objective::kObserver:
      return row.observer_verdict == sim::Verdict::kNotEvaluated ? row.final_tracking_error : row.observer_worst;
  }
  return 0.0;
}

RunRow evaluate(const VerifyConfig& config, const RunParams& params, long index, std::uint64_t seed) {
  const sim::Scenario scenario = apply(config, params);
  const sim::LoopDelays delays = delays_of(config, params);
  RunRow row;
  row.index = index;
  row.seed = seed;
  row.params = params;
  sim::RunMetrics m;
  {
    const sim::RunResult run = sim::simulate(scenario, params.law, delays);
    m = sim::compute_metrics(run.records, scenario, params.law);
  }  // the trajectory is freed here
  row.settling = m.tracking_settling_time;
  for (int i = 0; i < kDof; ++i) row.settling_coordinate[static_cast<std::size_t>(i)] = m.coordinates[i].settling_time;
  row.has_pt = m.pt_guarantee.has_value();
  if (row.has_pt) {
    row.pt_verdict = m.pt_guarantee->verdict;
    row.pt_worst = m.pt_guarantee->worst_after_deadline;
  }
  row.observer_verdict = m.observer_guarantee.verdict;
  row.observer_worst = m.observer_guarantee.worst_after_deadline;
  row.observer_settling = m.observer_error_settling_time;
  row.peak_abs_u = m.peak_abs_u;
  row.max_disturbance_rate = m.max_disturbance_rate;
  row.final_tracking_error = m.final_tracking_error;
  row.saturated_steps = m.saturated_steps;
  row.diverged = !std::isfinite(m.final_tracking_error) || m.final_tracking_error > kDivergedError;
  row.score = score_of(config.objective, row, config.base.duration);
  return row;
}

RunRow evaluate_run(const VerifyConfig& config, long index) {
  return evaluate(config, sample(config, index), index, run_seed(config.seed, static_cast<std::uint64_t>(index)));
}

std::string csv_header(const VerifyConfig& c, bool search) {
  std::string h = search ? "restart,seed,law" : "index,seed,law";
  for (int id : value_columns(c)) h += "," + dimension_name(id);
  h += ",state_delay_steps,command_delay_steps,diverged,settling_s";
  for (const char* name : kCoord) h += std::string(",settling_") + name + "_s";
  h += ",pt_verdict,pt_worst,observer_verdict,observer_worst,observer_settling_s,peak_abs_u,"
       "max_disturbance_rate,final_tracking_error,saturated_steps,score";
  if (search) h += ",evaluations";
  return h;
}

std::string csv_line(const VerifyConfig& c, const RunRow& r, bool search) {
  std::ostringstream o;
  char seed[24];
  std::snprintf(seed, sizeof seed, "%016llx", static_cast<unsigned long long>(r.seed));
  o << r.index << ',' << seed << ',' << control::to_string(r.params.law);
  for (int id : value_columns(c)) o << ',' << num(r.params.value[static_cast<std::size_t>(id)]);
  const sim::LoopDelays d = delays_of(c, r.params);
  o << ',' << d.state_steps << ',' << d.command_steps << ',' << (r.diverged ? 1 : 0) << ',' << opt(r.settling);
  for (const auto& s : r.settling_coordinate) o << ',' << opt(s);
  o << ',' << (r.has_pt ? verdict_text(r.pt_verdict) : "n/a") << ',' << num(r.pt_worst) << ','
    << verdict_text(r.observer_verdict) << ',' << num(r.observer_worst) << ',' << opt(r.observer_settling)
    << ',' << num(r.peak_abs_u) << ',' << num(r.max_disturbance_rate) << ',' << num(r.final_tracking_error)
    << ',' << r.saturated_steps << ',' << num(r.score);
  if (search) o << ',' << r.evaluations;
  return o.str();
}

RunRow parse_csv_line(const VerifyConfig& c, const std::string& line, bool search) {
  const std::vector<std::string> f = split(line);
  const std::vector<std::string> names = split(csv_header(c, search));
  if (f.size() != names.size()) {
    throw std::invalid_argument("expected " + std::to_string(names.size()) + " fields, got " + std::to_string(f.size()));
  }
  std::size_t i = 0;
  auto bad = [&](std::size_t col) -> std::invalid_argument {
    return std::invalid_argument("column " + names[col] + ": '" + f[col] + "' is not valid");
  };
  auto to_double = [&](std::size_t col) {
    char* end = nullptr;
    const double v = std::strtod(f[col].c_str(), &end);
    if (f[col].empty() || end != f[col].c_str() + f[col].size()) throw bad(col);
    return v;
  };
  auto to_long = [&](std::size_t col) {
    char* end = nullptr;
    const long v = std::strtol(f[col].c_str(), &end, 10);
    if (f[col].empty() || end != f[col].c_str() + f[col].size()) throw bad(col);
    return v;
  };
  auto to_opt = [&](std::size_t col) -> std::optional<double> {
    if (f[col].empty()) return std::nullopt;
    return to_double(col);
  };
  auto to_verdict = [&](std::size_t col) {
    if (f[col] == "held") return sim::Verdict::kHeld;
    if (f[col] == "violated") return sim::Verdict::kViolated;
    if (f[col] == "not_evaluated" || f[col] == "n/a") return sim::Verdict::kNotEvaluated;
    throw bad(col);
  };
  RunRow r;
  r.params = base_params(c);  // the base values of what is not declared
  r.index = to_long(i++);
  {
    char* end = nullptr;
    r.seed = std::strtoull(f[i].c_str(), &end, 16);
    if (f[i].size() != 16 || end != f[i].c_str() + f[i].size()) throw bad(i);
    ++i;
  }
  const auto law = control::parse_law(f[i]);
  if (!law) throw bad(i);
  r.params.law = *law;
  if (const Dimension* d = c.find(kLaw)) {
    const auto it = std::find(d->laws.begin(), d->laws.end(), *law);
    if (it == d->laws.end()) throw bad(i);
    r.params.value[kLaw] = static_cast<double>(it - d->laws.begin());
  } else if (*law != c.law) {
    throw bad(i);
  }
  ++i;
  for (int id : value_columns(c)) r.params.value[static_cast<std::size_t>(id)] = to_double(i++);
  i += 2;  // the delay steps follow from the values
  r.diverged = to_long(i++) != 0;
  r.settling = to_opt(i++);
  for (auto& s : r.settling_coordinate) s = to_opt(i++);
  r.has_pt = f[i] != "n/a";
  r.pt_verdict = to_verdict(i++);
  r.pt_worst = to_double(i++);
  r.observer_verdict = to_verdict(i++);
  r.observer_worst = to_double(i++);
  r.observer_settling = to_opt(i++);
  r.peak_abs_u = to_double(i++);
  r.max_disturbance_rate = to_double(i++);
  r.final_tracking_error = to_double(i++);
  r.saturated_steps = to_long(i++);
  r.score = to_double(i++);
  if (search) r.evaluations = static_cast<int>(to_long(i++));
  return r;
}

Range shard_range(long n, int shard, int shards) {
  // n * k / shards without overflow: n <= 1e9 (validated) and k <= shards < 2^31 would not
  // fit in 64 bits as a product, so split n = q shards + r.
  const auto at = [&](int k) {
    const long q = n / shards, r = n % shards;
    return q * k + (r * k) / shards;
  };
  return {at(shard), at(shard + 1)};
}

void run_ordered(long begin, long end, int jobs, const std::function<RunRow(long)>& f,
                 const std::function<void(const RunRow&)>& sink) {
  if (end <= begin) return;
  jobs = std::max(1, static_cast<int>(std::min<long>(jobs, end - begin)));
  if (jobs == 1) {
    for (long i = begin; i < end; ++i) sink(f(i));
    return;
  }
  const long window = 16L * jobs;  // rows computed ahead of the next one to deliver, at most
  std::mutex mu;
  std::condition_variable cv;
  std::map<long, RunRow> ready;
  long next_task = begin;
  long next_out = begin;
  bool stop = false;
  std::exception_ptr error;
  auto worker = [&]() {
    for (;;) {
      long i;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return stop || next_task >= end || next_task < next_out + window; });
        if (stop || next_task >= end) return;
        i = next_task++;
      }
      try {
        RunRow row = f(i);
        std::lock_guard<std::mutex> lock(mu);
        ready.emplace(i, std::move(row));
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        stop = true;
      }
      cv.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < jobs; ++t) threads.emplace_back(worker);
  try {
    while (next_out < end) {
      RunRow row;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return stop || ready.count(next_out) != 0; });
        if (stop) break;
        auto it = ready.find(next_out);
        row = std::move(it->second);
        ready.erase(it);
      }
      sink(row);  // outside the lock: writing a file must not stall the workers
      {
        std::lock_guard<std::mutex> lock(mu);
        ++next_out;
      }
      cv.notify_all();
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(mu);
    if (!error) error = std::current_exception();
    stop = true;
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    stop = true;
  }
  cv.notify_all();
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

std::uint64_t restart_seed(std::uint64_t master, std::uint64_t restart) {
  return splitmix64(splitmix64(master ^ 0x5345415243480000ULL) ^ restart);
}

RunRow search_restart(const VerifyConfig& c, int restart) {
  const std::uint64_t seed = restart_seed(c.seed, static_cast<std::uint64_t>(restart));
  RunParams parent = sample_stream(c, seed, -1);
  RunRow best = evaluate(c, parent, restart, seed);
  int evaluations = 1;
  std::vector<const Dimension*> dims;
  for (const Dimension& d : c.dimensions) {
    if (d.id != kLaw && d.varies() && d.range_hi() > d.range_lo()) dims.push_back(&d);
  }
  double step = c.search.initial_step;
  for (int it = 0; it < c.search.iterations && !dims.empty() && !best.diverged; ++it) {
    RunParams child = parent;
    for (const Dimension* d : dims) {
      const double lo = d->range_lo(), hi = d->range_hi();
      const double x = std::clamp((parent.value[static_cast<std::size_t>(d->id)] - lo) / (hi - lo), 0.0, 1.0);
      // A standard normal from two uniforms of this restart's stream (Box-Muller).
      const double u1 = uniform01(seed, d->id, 2 + 2 * it), u2 = uniform01(seed, d->id, 3 + 2 * it);
      const double z = std::sqrt(-2.0 * std::log1p(-u1)) * std::cos(2.0 * M_PI * u2);
      const double xc = std::clamp(x + step * z, 0.0, 1.0);
      child.value[static_cast<std::size_t>(d->id)] = lo + xc * (hi - lo);
    }
    RunRow row = evaluate(c, child, restart, seed);
    ++evaluations;
    if (row.score >= best.score) {
      best = std::move(row);
      parent = child;
      step = std::min(1.0, step * 1.5);
    } else {
      step = std::max(1e-3, step * std::pow(1.5, -0.25));
    }
  }
  best.evaluations = evaluations;
  return best;
}

}  // namespace skyarm::verify
