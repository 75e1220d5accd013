#pragma once
/// @file
/// `skyarm verify`'s files and report (docs/verification.md). A batch directory holds
///     verify.yaml, scenario.yaml   the canonical configuration (config_hash covers both)
///     shard.json                   {hash, shard, shards, runs: [begin, end), restarts: [..)}
///     runs.csv, search.csv         one row per run / per search restart, in index order
/// and, once complete (one unsharded run, or `merge` of every shard),
///     report.json, report.md       promises with Wilson 95 % intervals, settling histogram,
///                                  envelope bins, worst runs, the search's worst case
///     worst/worst-<k>.yaml, worst/replay.sh   the worst runs as `skyarm sim` scenarios
/// The report is computed by reading runs.csv and search.csv back, in order, so an unsharded
/// run and a merge of its shards go through the same bytes and produce the same files.

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/verify/config.h"
#include "common/verify/engine.h"

namespace skyarm::verify {

/// Wilson score interval for k successes in n trials at z (1.96: 95 %); {0, 1} when n = 0.
std::pair<double, double> wilson_interval(long k, long n, double z = 1.96);

/// One batch directory's shard.json.
struct ShardInfo {
  std::string name;
  std::string hash;
  int shard = 0, shards = 1;
  long runs = 0;      ///< of the whole batch
  int restarts = 0;   ///< of the whole batch
  Range run_range, restart_range;
};

/// "I/N" -> {I, N}: 0 <= I < N, N >= 1; std::invalid_argument naming --shard otherwise.
std::pair<int, int> parse_shard(const std::string& text);

struct SliceStats {
  long runs = 0;
  int restarts = 0;
  long evaluations = 0;      ///< runs + search evaluations
  double wall_seconds = 0.0; ///< for the runs and the search
};

/// Writes verify.yaml, scenario.yaml and shard.json into `dir` (created), then evaluates the
/// slice of shard `shard` of `shards` on `jobs` threads into runs.csv and search.csv.
/// `progress(done, total)` is called on the calling thread after each row.
SliceStats run_slice(const VerifyConfig& config, const std::string& dir, int shard, int shards,
                     int jobs, const std::function<void(long, long)>& progress = {});

/// Loads a batch directory's verify.yaml (+ scenario.yaml) and shard.json. ConfigError naming
/// the file when a part is missing or malformed.
VerifyConfig load_batch_config(const std::string& dir);
ShardInfo load_shard_info(const std::string& dir);

/// Checks that `shard_dirs` are every shard of one batch exactly once (same hash, same shard
/// count, each index once, each runs.csv / search.csv complete) and writes the whole batch's
/// files into `out` (verify.yaml, scenario.yaml, shard.json as for an unsharded run, the
/// concatenated CSVs). ConfigError naming the directory and the problem otherwise.
VerifyConfig merge_shards(const std::vector<std::string>& shard_dirs, const std::string& out);

/// Reads `dir`'s runs.csv and search.csv (a complete batch) and writes report.json,
/// report.md and worst/. Returns the report.
nlohmann::json write_report(const VerifyConfig& config, const std::string& dir);

/// The `skyarm sim` command line that replays a run from its scenario file (relative path).
std::string replay_command(const VerifyConfig& config, const RunParams& params,
                           const std::string& scenario_file, const std::string& out_dir);

}  // namespace skyarm::verify
