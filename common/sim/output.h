#pragma once
/// @file
/// Run outputs: a CSV time series per law and a JSON summary (metrics, guarantees with margins,
/// the scenario). Shared by `skyarm sim` and the distributed demo's logger.
///
/// CSV columns (header row; coordinate names from dynamics::kCoordinateNames):
///     t, eta_<c> x8, eta_d_<c> x8, eta_dot_<c> x8, eta_dot_d_<c> x8, delta_<c> x8,
///     delta_hat_<c> x8, S_<c> x8, u_<c> x8, rho, surface_norm, saturated
/// Numbers are written with 12 significant digits (enough for plots and analysis; the
/// bit-exact trajectory is what ClosedLoop returns in memory).

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/sim/closed_loop.h"
#include "common/sim/metrics.h"

namespace skyarm::sim {

/// The CSV header line (without newline).
std::string csv_header();

/// Significant digits of the CSV numbers: 12 for the figures and the readers of a run (the
/// simulator's outputs are compared byte for byte at this precision), 17 for a CSV that
/// round-trips every double exactly (the logger's --exact-csv, for bit-for-bit comparisons).
inline constexpr int kCsvDigits = 12;
inline constexpr int kExactCsvDigits = 17;

/// Writes every `stride`-th record (and always the last one), each number with `digits`
/// significant digits (%.<digits>g). Throws std::runtime_error naming the path when the file
/// cannot be written; std::invalid_argument if stride < 1 or digits is not in 1..17.
void write_csv(const std::string& path, const std::vector<StepRecord>& records, int stride = 1,
               int digits = kCsvDigits);

nlohmann::json to_json(const RunMetrics& metrics);
nlohmann::json to_json(const Guarantee& guarantee);
/// The scenario's parameters, key for key with the YAML (signals as constant + terms).
nlohmann::json to_json(const Scenario& scenario);
nlohmann::json to_json(const Signal& signal);

/// {"scenario": .., "scenario_yaml": .., "runs": {"<law>": metrics, ..}, "warnings": [..]}.
/// `scenario_yaml` is the exact configuration text the run used (config::emit_scenario_yaml).
nlohmann::json summary_json(const Scenario& scenario, const std::string& scenario_yaml,
                            const std::vector<RunMetrics>& runs,
                            const std::vector<double>& real_time_factors = {});

/// Writes `json` pretty-printed; throws std::runtime_error naming the path on failure.
void write_json(const std::string& path, const nlohmann::json& json);

}  // namespace skyarm::sim
