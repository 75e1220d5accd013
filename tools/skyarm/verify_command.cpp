/// @file
/// `skyarm verify`: Monte Carlo verification of the predefined-time promises over declared
/// distributions, and a worst-case search (common/verify, docs/verification.md).
///
///     skyarm verify --config deploy/verify/paper_envelope.yaml [--runs N] [--seed S]
///                   [--jobs J] [--shard I/N] [--out DIR] [--no-plots]
///     skyarm verify merge --out DIR SHARD_DIR...
///
/// Unsharded: DIR gets the batch files (verify.yaml, scenario.yaml, shard.json, runs.csv,
/// search.csv), the report (report.json, report.md, worst/) and the plots
/// (tools/plot/plot_verify.py). With --shard I/N only the batch files of the slice; `merge`
/// turns every shard's directory into the same files as one unsharded run. timing.json (runs/s,
/// jobs) is the only file that differs between runs of one configuration.
///
/// Exit codes: 0 ok (a broken promise is a finding), 2 bad input (config, flags, shards),
/// 1 runtime failure (cannot write, plotting failed).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/sim/plots.h"
#include "common/verify/config.h"
#include "common/verify/report.h"
#include "tools/skyarm/commands.h"

#ifndef SKYARM_VERIFY_PLOT_SCRIPT
#error "SKYARM_VERIFY_PLOT_SCRIPT must be defined (absolute path of tools/plot/plot_verify.py)"
#endif

namespace skyarm::tools {

namespace {

struct VerifyOptions {
  std::string config_path;
  std::optional<long> runs;
  std::optional<std::uint64_t> seed;
  int jobs = 0;  ///< 0: every core
  std::string shard;
  std::string out_dir = "verify-out";
  bool no_plots = false;
  // merge
  std::string merge_out = "verify-out";
  std::vector<std::string> shard_dirs;
};

void plot(const std::string& dir) {
  if (!std::filesystem::exists(sim::kPlotPython)) {
    throw std::runtime_error(std::string("plots need ") + sim::kPlotPython + " with matplotlib; use --no-plots to skip plots");
  }
  const int status = sim::run_process({sim::kPlotPython, SKYARM_VERIFY_PLOT_SCRIPT, "--dir", dir});
  if (status == 3) throw std::runtime_error(std::string(sim::kPlotPython) + " has no matplotlib; use --no-plots to skip plots");
  if (status != 0) {
    throw std::runtime_error(std::string("plotting failed (") + SKYARM_VERIFY_PLOT_SCRIPT + " exited with " +
                             std::to_string(status) + "); the report is written");
  }
}

void print_summary(const nlohmann::json& j, const std::string& dir) {
  const auto& p = j["promises"];
  auto line = [](const char* name, const nlohmann::json& q) {
    std::printf("  %-10s held %lld / %lld evaluated (%.4f, 95%% CI [%.4f, %.4f]), not evaluated %lld\n", name,
                q["held"].get<long long>(), q["held"].get<long long>() + q["violated"].get<long long>(),
                q["fraction_held"].is_null() ? 0.0 : q["fraction_held"].get<double>(),
                q["ci95_wilson"][0].get<double>(), q["ci95_wilson"][1].get<double>(),
                q["not_evaluated"].get<long long>());
  };
  std::printf("promises over %lld runs (diverged %lld):\n", j["runs"].get<long long>(), j["diverged"].get<long long>());
  line("observer", p["observer"]);
  if (p.contains("pt-aftsmc")) line("pt-aftsmc", p["pt-aftsmc"]);
  const auto& s = j["settling"];
  std::printf("settling: %lld settled, %lld by Tc2 + Tc3 = %g s; max %s s\n", s["settled"].get<long long>(),
              s["settled_by_Tc2_plus_Tc3"].get<long long>(), j["bounds"]["Tc2_plus_Tc3_s"].get<double>(),
              s["max_s"].dump().c_str());
  const auto& se = j["search"];
  if (se.contains("worst")) {
    std::printf("search: %lld restarts, %lld runs; worst score %s (%s): %s the bound\n",
                se["restarts"].get<long long>(), se["evaluations"].get<long long>(),
                se["worst"]["score"].dump().c_str(), se["objective"].get<std::string>().c_str(),
                se["breaks_the_bound"].get<bool>() ? "BREAKS" : "does not break");
  }
  std::printf("report: %s/report.md, %s/report.json; worst runs: %s/worst/\n", dir.c_str(), dir.c_str(), dir.c_str());
}

int run_verify(const VerifyOptions& opt) {
  if (opt.config_path.empty()) throw std::invalid_argument("verify: --config is required (or use `skyarm verify merge`)");
  if (opt.runs && *opt.runs < 1) {
    throw std::invalid_argument("--runs " + std::to_string(*opt.runs) + ": N must be >= 1 (N = 0 runs nothing)");
  }
  if (opt.jobs < 0) throw std::invalid_argument("--jobs " + std::to_string(opt.jobs) + ": must be >= 1 (0: every core)");
  int shard = 0, shards = 1;
  if (!opt.shard.empty()) std::tie(shard, shards) = verify::parse_shard(opt.shard);
  const verify::VerifyConfig config = verify::load_verify_config(opt.config_path, opt.runs, opt.seed);
  for (const std::string& w : config.base.warnings()) std::cerr << "skyarm verify: warning: " << w << "\n";
  const int jobs = opt.jobs > 0 ? opt.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  long last_percent = -1;
  const verify::SliceStats stats = verify::run_slice(config, opt.out_dir, shard, shards, jobs, [&](long done, long total) {
    const long percent = total > 0 ? done * 10 / total : 10;
    if (percent != last_percent) {
      last_percent = percent;
      std::fprintf(stderr, "\rskyarm verify: %ld / %ld", done, total);
      if (done == total) std::fputc('\n', stderr);
    }
  });
  const double rate = stats.wall_seconds > 0.0 ? static_cast<double>(stats.evaluations) / stats.wall_seconds : 0.0;
  std::printf("verify '%s' (hash %s): shard %d/%d, %ld runs + %d search restarts = %ld simulations in %.2f s on %d "
              "threads: %.2f runs/s\n",
              config.name.c_str(), verify::config_hash(config).c_str(), shard, shards, stats.runs, stats.restarts,
              stats.evaluations, stats.wall_seconds, jobs, rate);
  {
    const nlohmann::json timing{{"jobs", jobs}, {"shard", shard}, {"shards", shards}, {"runs", stats.runs},
                                {"restarts", stats.restarts}, {"simulations", stats.evaluations},
                                {"wall_seconds", stats.wall_seconds}, {"runs_per_second", rate}};
    std::ofstream f(opt.out_dir + "/timing.json");
    f << timing.dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write " + opt.out_dir + "/timing.json");
  }
  if (shards > 1) {
    std::printf("shard written to %s; combine every shard with `skyarm verify merge --out DIR <shard dirs>`\n",
                opt.out_dir.c_str());
    return 0;
  }
  const nlohmann::json report = verify::write_report(config, opt.out_dir);
  print_summary(report, opt.out_dir);
  if (!opt.no_plots) plot(opt.out_dir);
  return 0;
}

int run_merge(const VerifyOptions& opt) {
  if (opt.shard_dirs.empty()) throw std::invalid_argument("verify merge: give the shard directories");
  const verify::VerifyConfig config = verify::merge_shards(opt.shard_dirs, opt.merge_out);
  const nlohmann::json report = verify::write_report(config, opt.merge_out);
  std::printf("merged %zu shards of '%s' (hash %s) into %s\n", opt.shard_dirs.size(), config.name.c_str(),
              verify::config_hash(config).c_str(), opt.merge_out.c_str());
  print_summary(report, opt.merge_out);
  if (!opt.no_plots) plot(opt.merge_out);
  return 0;
}

}  // namespace

void register_verify_commands(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<VerifyOptions>();
  CLI::App* verify = app.add_subcommand(
      "verify", "Monte Carlo verification of the predefined-time promises and a worst-case search (no DDS)");
  verify->add_option("--config", opt->config_path, "Batch configuration YAML (deploy/verify/*.yaml)");
  verify->add_option_function<long>("--runs", [opt](long n) { opt->runs = n; }, "Override the number of runs");
  verify->add_option_function<std::uint64_t>("--seed", [opt](std::uint64_t s) { opt->seed = s; },
                                             "Override the master seed");
  verify->add_option("--jobs", opt->jobs, "Threads (default: every core)");
  verify->add_option("--shard", opt->shard, "Run only slice I of N (0 <= I < N) and write a partial result");
  verify->add_option("--out", opt->out_dir, "Output directory")->capture_default_str();
  verify->add_flag("--no-plots", opt->no_plots, "Skip the PNG plots");
  CLI::App* merge = verify->add_subcommand("merge", "Combine the shards of one batch into its report");
  merge->add_option("--out", opt->merge_out, "Output directory")->capture_default_str();
  merge->add_flag("--no-plots", opt->no_plots, "Skip the PNG plots");
  merge->add_option("shards", opt->shard_dirs, "The shard directories (every shard of the batch once)")->required();
  merge->callback([opt, exit_code]() { *exit_code = run_merge(*opt); });
  verify->require_subcommand(0, 1);
  verify->callback([opt, exit_code, verify]() {
    if (verify->got_subcommand("merge")) return;
    *exit_code = run_verify(*opt);
  });
}

}  // namespace skyarm::tools
