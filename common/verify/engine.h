#pragma once
/// @file
/// The batch engine of `skyarm verify` (docs/verification.md): one run's metrics (a RunRow,
/// from sim::simulate + sim::compute_metrics), their CSV form (exact: %.17g round-trips), the
/// thread pool that delivers rows in index order whatever --jobs is, and the worst-case
/// search (random restarts + a (1+1)-ES in the declared ranges). DDS-free.

#include <array>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/sim/metrics.h"
#include "common/verify/config.h"

namespace skyarm::verify {

/// What one run keeps (the trajectory is dropped as soon as the metrics are computed).
struct RunRow {
  long index = 0;          ///< run index, or restart index for a search row
  std::uint64_t seed = 0;  ///< run_seed / restart_seed
  RunParams params;
  bool diverged = false;   ///< final max_i |w_i| not finite or > kDivergedError
  std::optional<double> settling;              ///< tracking settling time (all coordinates)
  std::array<std::optional<double>, kDof> settling_coordinate{};
  bool has_pt = false;                         ///< the law is PT-AFTSMC
  sim::Verdict pt_verdict = sim::Verdict::kNotEvaluated;
  double pt_worst = 0.0;                       ///< worst max_i |w_i| after Tc2 + Tc3
  sim::Verdict observer_verdict = sim::Verdict::kNotEvaluated;
  double observer_worst = 0.0;                 ///< worst ||delta - delta_hat|| after Tc1
  std::optional<double> observer_settling;     ///< of ||delta - delta_hat||
  double peak_abs_u = 0.0;
  double max_disturbance_rate = 0.0;
  double final_tracking_error = 0.0;
  long saturated_steps = 0;
  double score = 0.0;      ///< by the config's objective (larger = worse; see score_of)
  int evaluations = 1;     ///< search rows: runs the restart made
  /// The residual the envelope reports: pt_worst for PT-AFTSMC when evaluated, else the final
  /// max_i |w_i| (the other laws promise no deadline).
  double residual() const;
};

inline constexpr double kDivergedError = 1e6;

/// The objective's score: residual -> residual(); settling_time -> the settling time, a run
/// that does not settle ranks above every settled one (duration + e / (1 + e), e the final
/// error); observer -> observer_worst (the final error when not evaluated). Diverged: +inf.
double score_of(Objective objective, const RunRow& row, double duration);

/// Runs one closed loop with `params` and keeps its metrics.
RunRow evaluate(const VerifyConfig& config, const RunParams& params, long index, std::uint64_t seed);
/// Run `index` of the batch.
RunRow evaluate_run(const VerifyConfig& config, long index);

/// CSV: header (the declared dimensions are columns, in canonical order) and rows.
std::string csv_header(const VerifyConfig& config, bool search);
std::string csv_line(const VerifyConfig& config, const RunRow& row, bool search);
/// Parses one line; std::invalid_argument naming the column on a malformed field.
RunRow parse_csv_line(const VerifyConfig& config, const std::string& line, bool search);

/// The slice of shard I of N: [n I / N, n (I + 1) / N).
struct Range {
  long begin = 0, end = 0;
};
Range shard_range(long n, int shard, int shards);

/// Evaluates f(i) for i in [begin, end) on `jobs` threads and calls sink(row) on the calling
/// thread in index order (a bounded reorder window: memory does not grow with the range).
/// The first exception a worker throws is rethrown here after the workers stop.
void run_ordered(long begin, long end, int jobs, const std::function<RunRow(long)>& f,
                 const std::function<void(const RunRow&)>& sink);

/// restart_seed(m, r) = splitmix64(splitmix64(m ^ 0x5345415243480000) ^ r) ("SEARCH").
std::uint64_t restart_seed(std::uint64_t master, std::uint64_t restart);
/// One restart of the worst-case search: a start point drawn from the distributions (grid
/// dimensions anywhere in their range), then search.iterations (1+1)-ES steps on the varying
/// continuous dimensions, normalized to [0, 1] by their ranges: child = clip(x + s z), z
/// standard normal per dimension, kept when its score >= the parent's (s x 1.5), else
/// s x 1.5^(-1/4) (the 1/5 success rule), s in [1e-3, 1]. Stops early at a diverged run.
/// Returns the worst run found (index = restart, evaluations = runs made).
RunRow search_restart(const VerifyConfig& config, int restart);

}  // namespace skyarm::verify
