#pragma once
/// @file
/// `skyarm verify`'s batch configuration (docs/verification.md): a base scenario, the law, the
/// number of runs, a master seed, and distributions over named dimensions; plus how each run
/// is drawn from them (seeding) and turned into a scenario and loop delays. DDS-free.
///
/// Dimensions (scalar; canonical ids fix the order of columns, of draws and of the grid):
///   eta.<c>, eta_dot.<c>            initial state, c in x y z phi theta psi q1 q2
///                                   groups: eta.position (x y z), eta.angles (phi..q2),
///                                   eta_dot.all, eta_dot.position, eta_dot.angles
///   disturbance.amplitude_scale a   delta'(t) = a * delta(r t): constant and amplitudes x a
///   disturbance.rate_scale r        omegas and decays x r (so ||d delta/dt|| scales by a r)
///   model.mass_scale, model.inertia_scale   multiply the base scenario's model_error scales
///   delay.state, delay.command      seconds, rounded to the nearest whole control period
///   actuator.limit_scale s          plant.actuator_limit = s * actuator_limit_base
///   law                             fixed or {distribution: choice, values: [..]}
/// Distributions: fixed {value}, uniform {min, max}, normal {mean, stddev[, min, max]} (clamped
/// to [min, max] when given; the search range is [min, max] or mean +- 3 stddev), grid {min,
/// max, points} (the grid dimensions form a Cartesian product; run i takes cell i mod cells,
/// the first grid dimension in canonical order varying fastest).
///
/// Seeding: run_seed(m, i) = splitmix64(splitmix64(m) ^ i); the k-th uniform number of
/// dimension d in a run is u = (splitmix64(run_seed ^ splitmix64((d + 1) * 2^32 + k)) >> 11) 2^-53.
/// Each dimension's value thus depends only on (m, i, d): not on --jobs, sharding or which
/// other dimensions are declared. No std:: distribution is used (their output is not specified
/// by the standard).

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/control/controllers.h"
#include "common/sim/closed_loop.h"
#include "common/sim/scenario.h"

namespace skyarm::verify {

using dynamics::kDof;
using dynamics::VectorN;

/// Canonical dimension ids.
enum DimensionId : int {
  kEta0 = 0,            ///< eta.x .. eta.q2 = 0..7
  kEtaDot0 = 8,         ///< eta_dot.x .. eta_dot.q2 = 8..15
  kAmplitudeScale = 16,
  kRateScale = 17,
  kMassScale = 18,
  kInertiaScale = 19,
  kStateDelay = 20,
  kCommandDelay = 21,
  kActuatorLimitScale = 22,
  kLaw = 23,
  kNumDimensions = 24,
};
/// "eta.x", ..., "law".
std::string dimension_name(int id);

enum class Distribution { kFixed, kUniform, kNormal, kGrid, kChoice };
const char* to_string(Distribution d);

struct Dimension {
  int id = 0;
  Distribution distribution = Distribution::kFixed;
  double value = 0.0;                  ///< fixed
  double min = 0.0, max = 0.0;         ///< uniform, grid; normal when has_bounds
  double mean = 0.0, stddev = 0.0;     ///< normal
  bool has_bounds = false;             ///< normal: clamp to [min, max]
  int points = 0;                      ///< grid, >= 2
  std::vector<control::Law> laws;      ///< choice (law only)
  /// Varies from run to run (not fixed, not a one-value choice).
  bool varies() const;
  /// The range the search moves in and the envelope bins span.
  double range_lo() const;
  double range_hi() const;
};

enum class Objective { kResidual, kSettlingTime, kObserver };
const char* to_string(Objective o);

struct SearchConfig {
  int restarts = 0;       ///< 0: no search
  int iterations = 20;    ///< (1+1)-ES steps after each restart's start point
  double initial_step = 0.2;  ///< ES step size, as a fraction of each dimension's range
};

struct VerifyConfig {
  std::string name = "verify";
  sim::Scenario base;             ///< the scenario every run starts from (after `duration`)
  std::string scenario_file;      ///< as written in the file (canonical form: scenario.yaml)
  control::Law law = control::Law::kPtAftsmc;  ///< when `law` is not a dimension
  long runs = 0;
  std::uint64_t seed = 1;
  std::vector<Dimension> dimensions;  ///< sorted by id, each id at most once
  VectorN actuator_limit_base = VectorN::Constant(std::numeric_limits<double>::infinity());
  bool compensation = false;       ///< the loop's latency compensation (LoopDelays)
  bool observer_delayed = true;
  Objective objective = Objective::kResidual;
  SearchConfig search;
  int worst = 5;                   ///< worst runs written as scenario files
  int histogram_bins = 400;        ///< settling-time histogram over [0, duration]

  const Dimension* find(int id) const;
  /// Throws dynamics::ValidationError naming the key: runs >= 1, ranges, scales > 0, delays >= 0,
  /// actuator_limit_base finite and > 0 when actuator.limit_scale is declared, ...
  void validate() const;
};

/// Reads `path` (the scenario path is relative to the file). Throws config::ConfigError naming
/// file, key and problem. `runs_override`, `seed_override` replace the file's values.
VerifyConfig load_verify_config(const std::string& path, std::optional<long> runs_override = {},
                                std::optional<std::uint64_t> seed_override = {});
VerifyConfig load_verify_config_from_string(const std::string& text, const std::string& origin,
                                            const std::string& base_dir,
                                            std::optional<long> runs_override = {},
                                            std::optional<std::uint64_t> seed_override = {});

/// The canonical text: every key, `scenario: scenario.yaml` (the base scenario is written
/// beside it by the caller, config::emit_scenario_yaml), numbers that round-trip exactly.
std::string emit_verify_yaml(const VerifyConfig& config);
/// FNV-1a 64 of the canonical verify text and the base scenario's text, as 16 hex digits: two
/// shards belong to one batch iff their hashes are equal.
std::string config_hash(const VerifyConfig& config);

std::uint64_t splitmix64(std::uint64_t x);
std::uint64_t run_seed(std::uint64_t master, std::uint64_t index);
/// The k-th uniform number in [0, 1) of dimension d for a stream seed.
double uniform01(std::uint64_t stream_seed, int d, int k);

/// One run's drawn parameters.
struct RunParams {
  std::array<double, kNumDimensions> value{};  ///< by id; law as its index in control::Law
  control::Law law = control::Law::kPtAftsmc;
};

/// The base scenario's values (scales 1, no delay) and the config's law.
RunParams base_params(const VerifyConfig& config);
/// The parameters of run `index` (seed run_seed(config.seed, index)).
RunParams sample(const VerifyConfig& config, long index);
/// Draws from `stream_seed` (the search's start points use their own streams).
RunParams sample_stream(const VerifyConfig& config, std::uint64_t stream_seed, long grid_cell);

/// The base scenario with the params applied, and the loop delays.
sim::Scenario apply(const VerifyConfig& config, const RunParams& params);
sim::LoopDelays delays_of(const VerifyConfig& config, const RunParams& params);

}  // namespace skyarm::verify
