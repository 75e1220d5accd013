#include "common/sim/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace skyarm::sim {

std::optional<double> settling_time(const std::vector<double>& times,
                                    const std::vector<double>& values, double band) {
  if (times.size() != values.size()) {
    throw std::invalid_argument("settling_time: times and values differ in length");
  }
  if (values.empty()) return std::nullopt;
  // Walk back from the end to the last sample outside the band.
  std::size_t j = values.size();
  while (j > 0 && std::abs(values[j - 1]) <= band) --j;
  if (j == values.size()) return std::nullopt;  // the last sample is outside
  return times[j];
}

const char* to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::kHeld: return "held";
    case Verdict::kViolated: return "VIOLATED";
    case Verdict::kNotEvaluated: return "not evaluated";
  }
  return "?";
}

namespace {

Guarantee check_guarantee(std::string name, std::string quantity, double deadline, double band,
                          const std::vector<double>& times, const std::vector<double>& values) {
  Guarantee g;
  g.name = std::move(name);
  g.quantity = std::move(quantity);
  g.deadline = deadline;
  g.band = band;
  g.settled_at = settling_time(times, values, band);
  bool any = false;
  double worst = 0.0;
  // A tiny tolerance on the comparison so that a deadline that is an exact multiple of h
  // includes its own sample despite k * h rounding.
  const double eps = 1e-9 * std::max(1.0, std::abs(deadline));
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (times[k] + eps >= deadline) {
      any = true;
      // A non-finite value (a diverged run) is the worst there is: std::max would skip a NaN.
      worst = std::isfinite(values[k]) ? std::max(worst, std::abs(values[k]))
                                       : std::numeric_limits<double>::infinity();
    }
  }
  if (!any) {
    g.verdict = Verdict::kNotEvaluated;
    return g;
  }
  g.worst_after_deadline = worst;
  g.margin = band - worst;
  g.verdict = worst <= band ? Verdict::kHeld : Verdict::kViolated;
  return g;
}

}  // namespace

RunMetrics compute_metrics(const std::vector<StepRecord>& records, const Scenario& scenario,
                           control::Law law, double t0) {
  if (records.empty()) throw std::invalid_argument("compute_metrics: no records");
  const double h = scenario.control_period;
  const std::size_t n = records.size();
  RunMetrics m;
  m.law = law;
  m.t0 = t0;
  m.duration = records.back().t - records.front().t;

  // The first step that left the finite world (NaN, inf, or absurdly large): divergence.
  std::size_t n_ok = n;
  for (std::size_t k = 0; k < n; ++k) {
    const StepRecord& r = records[k];
    const bool finite = r.eta.allFinite() && r.eta_dot.allFinite() && r.u.allFinite() && r.delta_hat.allFinite() &&
                        r.S.allFinite() && r.eta.cwiseAbs().maxCoeff() < kDivergedBound &&
                        r.u.cwiseAbs().maxCoeff() < kDivergedBound;
    if (!finite) {
      n_ok = k;
      m.diverged_at = r.t;
      break;
    }
  }

  std::vector<double> times(n), w_max(n), s_norm(n), err_norm(n);
  std::array<std::vector<double>, dynamics::kDof> w_i;
  for (auto& v : w_i) v.resize(n);

  for (std::size_t k = 0; k < n; ++k) {
    const StepRecord& r = records[k];
    times[k] = r.t;
    const VectorN w = r.eta - r.eta_d;
    w_max[k] = w.allFinite() ? w.cwiseAbs().maxCoeff() : std::numeric_limits<double>::infinity();
    s_norm[k] = r.S.norm();
    err_norm[k] = (r.delta - r.delta_hat).allFinite() ? (r.delta - r.delta_hat).norm()
                                                       : std::numeric_limits<double>::infinity();
    for (int i = 0; i < dynamics::kDof; ++i) {
      w_i[i][k] = std::isfinite(w[i]) ? w[i] : std::numeric_limits<double>::infinity();
    }
    if (k >= n_ok) continue;  // diverged: the integral metrics stop before it
    for (int i = 0; i < dynamics::kDof; ++i) {
      CoordinateMetrics& c = m.coordinates[i];
      c.iae += std::abs(w[i]) * h;
      c.ise += w[i] * w[i] * h;
      c.peak_abs_u = std::max(c.peak_abs_u, std::abs(r.u[i]));
    }
    m.control_energy += r.u.squaredNorm() * h;
    if (k > 0) {
      m.chattering += (r.u - records[k - 1].u).norm();
      const double dt = r.t - records[k - 1].t;
      if (dt > 0.0) {
        m.max_disturbance_rate = std::max(m.max_disturbance_rate, (r.delta - records[k - 1].delta).norm() / dt);
      }
    }
    if (r.saturated) ++m.saturated_steps;
  }
  for (int i = 0; i < dynamics::kDof; ++i) {
    CoordinateMetrics& c = m.coordinates[i];
    c.settling_time = settling_time(times, w_i[i], scenario.metrics.tracking_band);
    m.iae += c.iae;
    m.ise += c.ise;
    m.peak_abs_u = std::max(m.peak_abs_u, c.peak_abs_u);
  }
  m.tracking_settling_time = settling_time(times, w_max, scenario.metrics.tracking_band);
  m.observer_S_settling_time = settling_time(times, s_norm, scenario.metrics.observer_band);
  m.observer_error_settling_time = settling_time(times, err_norm, scenario.metrics.observer_band);
  m.final_tracking_error = w_max.back();
  m.final_observer_error = err_norm.back();

  m.observer_guarantee =
      check_guarantee("observer", "||delta - delta_hat||", t0 + scenario.observer.Tc1,
                      scenario.metrics.observer_band, times, err_norm);
  if (law == control::Law::kPtAftsmc) {
    m.pt_guarantee = check_guarantee("pt-aftsmc", "max_i |w_i|",
                                     t0 + scenario.controller.settling_bound(),
                                     scenario.metrics.tracking_band, times, w_max);
  } else {
    // V0 = 0.5 S2(t0)^T S2(t0); the first record's surface norm is ||S2(t0)||.
    const double s0 = records.front().surface_norm;
    m.aftsmc_settling_bound = control::aftsmc_settling_bound(scenario.controller, 0.5 * s0 * s0);
  }
  return m;
}

}  // namespace skyarm::sim
