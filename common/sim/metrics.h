#pragma once
/// @file
/// What a run reports (docs/algorithm.md §7), computed from the step records alone so that the
/// distributed run's logger can reuse it on what it recorded.
///
/// Definitions (h = control period, samples k = 0..K, w = eta - eta_d):
/// - settling time of a signal x_k against band b: the first sample time t_j such that
///   |x_k| <= b for every k >= j; "not settled" (std::nullopt) when |x_K| > b.
/// - IAE_i = sum_k |w_i,k| h, ISE_i = sum_k w_i,k^2 h (rectangle rule); overall = sum over i.
/// - peak |u_i| = max_k |u_i,k|; control energy = sum_k ||u_k||^2 h;
///   chattering = sum_(k>=1) ||u_k - u_(k-1)||.
/// - overall tracking settling: of max_i |w_i| (every coordinate in its band).
/// - observer: settling of ||S_k|| and of the TRUE error ||delta_k - delta_hat_k||.
/// - guarantees: the observer's "||delta - delta_hat|| <= observer_band for all t >= t0 + Tc1"
///   and PT-AFTSMC's "max_i |w_i| <= tracking_band for all t >= t0 + Tc2 + Tc3", each with
///   the worst value at or after its deadline and the margin band - worst. A deadline after
///   the last sample cannot be checked: kNotEvaluated.
/// - FTSMC/AFTSMC: Theorem 2's bound with V0 = 0.5 ||S2(t0)||^2 (reported, not promised).

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "common/control/controllers.h"
#include "common/sim/closed_loop.h"

namespace skyarm::sim {

/// Settling time of |values[k]| against band (see above); times[k] the sample times.
std::optional<double> settling_time(const std::vector<double>& times,
                                    const std::vector<double>& values, double band);

struct CoordinateMetrics {
  std::optional<double> settling_time;  ///< of |w_i|
  double iae = 0.0;
  double ise = 0.0;
  double peak_abs_u = 0.0;
};

enum class Verdict { kHeld, kViolated, kNotEvaluated };
const char* to_string(Verdict verdict);

struct Guarantee {
  std::string name;        ///< "observer" or "pt-aftsmc"
  std::string quantity;    ///< what is bounded, e.g. "||delta - delta_hat||"
  double deadline = 0.0;   ///< t0 + Tc1, or t0 + Tc2 + Tc3
  double band = 0.0;
  Verdict verdict = Verdict::kNotEvaluated;
  double worst_after_deadline = 0.0;  ///< max of the quantity over samples t >= deadline
  double margin = 0.0;                ///< band - worst_after_deadline (> 0: held with room)
  std::optional<double> settled_at;   ///< the quantity's own settling time
};

struct RunMetrics {
  control::Law law = control::Law::kPtAftsmc;
  double t0 = 0.0;
  double duration = 0.0;  ///< last sample time - first
  std::array<CoordinateMetrics, dynamics::kDof> coordinates;
  std::optional<double> tracking_settling_time;  ///< of max_i |w_i|
  double iae = 0.0;
  double ise = 0.0;
  double peak_abs_u = 0.0;
  double control_energy = 0.0;
  double chattering = 0.0;
  long saturated_steps = 0;
  std::optional<double> observer_S_settling_time;      ///< of ||S||
  std::optional<double> observer_error_settling_time;  ///< of ||delta - delta_hat||
  double final_tracking_error = 0.0;                   ///< max_i |w_i| at the last sample
  double final_observer_error = 0.0;                   ///< ||delta - delta_hat|| at the last sample
  /// max_k ||delta_k - delta_(k-1)|| / h over the run: the measured ||d delta/dt|| that
  /// Theorem 1 needs below observer.sigma. Above sigma, a violated observer guarantee is the
  /// theorem's assumption failing, not the observer.
  double max_disturbance_rate = 0.0;
  /// Sim time of the first step whose state, command or estimate is non-finite or beyond
  /// kDivergedBound: the loop diverged there. The integral metrics (IAE, ISE, energy,
  /// chattering, peaks, disturbance rate) then cover the steps before it; settling times and
  /// guarantees see the divergence (never settled, violated).
  std::optional<double> diverged_at;
  Guarantee observer_guarantee;
  std::optional<Guarantee> pt_guarantee;         ///< PT-AFTSMC only
  std::optional<double> aftsmc_settling_bound;   ///< FTSMC/AFTSMC only: Theorem 2's t_s1
};

/// |eta_i| (m or rad) or |u_i| beyond this is divergence, not flight.
inline constexpr double kDivergedBound = 1e6;

/// Throws std::invalid_argument if `records` is empty. `t0` is the contract's start (0 for a
/// run from the initial state).
RunMetrics compute_metrics(const std::vector<StepRecord>& records, const Scenario& scenario,
                           control::Law law, double t0 = 0.0);

}  // namespace skyarm::sim
