/// @file
/// `skyarm info FILE` and `skyarm export FILE --out DIR [--topics T...] [--allow-partial]
/// [--no-plots] [--scenario YAML] [--mode lockstep|realtime]`: what a recording holds, and the
/// per-topic CSVs plus the simulator's outputs rebuilt from it. The work is in tools/mcap (info.h, export.h, export_run.h);
/// this is the CLI glue.
///
/// export writes one CSV per topic (export.h), then, if the file holds a control loop (plant
/// state + controller status), the simulator's outputs rebuilt by the recorder's own code
/// (export_run.h): DIR/<law>.csv, DIR/summary.json, DIR/scenario.yaml and (unless --no-plots)
/// DIR/fig*.png from tools/plot/plot_run.py. A file without a loop gets the per-topic CSVs and
/// a one-line note why there are no plots (exit 0).
///
/// Exit codes: 0 ok; 2 the file cannot be opened, is not MCAP, or (export) a named topic is
/// not in it, or the export is partial (the file was cut short or corrupt, or payloads did not
/// decode, or a lockstep loop has gaps: everything readable is still written, and the message
/// says where reading stopped; --allow-partial makes that a warning with exit 0, for files of
/// a killed recorder), or the file holds a loop but not the configuration the simulator
/// outputs need (the "scenario.yaml" attachment or the "skyarm.run" mode metadata: the message
/// names what is missing and the option that supplies it; the per-topic CSVs are written), or
/// --scenario / --mode is invalid; 1 a CSV could not be written, or the plots could not be
/// made (python3-matplotlib missing or plot_run.py failed; CSV and JSON are written, the
/// message says so; --no-plots skips them). When several apply, the larger code wins.
/// `info` describes partial files with exit 0.

#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "common/mcap/mcap.h"
#include "tools/mcap/info.h"
#include "tools/skyarm/commands.h"
#ifdef SKYARM_WITH_DDS
#include "common/config/config_error.h"
#include "tools/mcap/export.h"
#include "tools/mcap/export_run.h"
#endif

namespace skyarm::tools {

void register_mcap_commands(CLI::App& app, int* exit_code) {
  auto file = std::make_shared<std::string>();
  CLI::App* info = app.add_subcommand("info", "Describe an MCAP recording: topics, types, counts, rates, "
                                              "duration, whether it was closed cleanly, where reading stopped");
  info->add_option("file", *file, "MCAP file")->required();
  info->callback([file, exit_code] {
    try {
      const auto report = skyarm::mcap::tools::inspect(*file);
      std::cout << skyarm::mcap::tools::format_info(report);
      *exit_code = 0;
    } catch (const skyarm::mcap::McapError& e) {
      std::cerr << "skyarm info: " << e.what() << "\n";
      *exit_code = 2;
    }
  });

#ifdef SKYARM_WITH_DDS
  struct ExportArgs {
    std::string file, out;
    std::vector<std::string> topics;
    bool allow_partial = false;
    bool no_plots = false;
    std::string scenario, mode;
  };
  auto args = std::make_shared<ExportArgs>();
  CLI::App* ex = app.add_subcommand("export", "Write one CSV per topic of an MCAP recording, payloads decoded, and "
                                              "for a recorded loop the simulator's <law>.csv, summary.json and plots");
  ex->add_option("file", args->file, "MCAP file")->required();
  ex->add_option("--out", args->out, "output directory (created if missing)")->required();
  ex->add_option("--topics", args->topics, "only these topics (default: all)");
  ex->add_flag("--allow-partial", args->allow_partial,
               "exit 0 for a file that ends early or has undecodable messages (still reported)");
  ex->add_flag("--no-plots", args->no_plots, "write the simulator's CSV and summary.json, but no fig*.png");
  ex->add_option("--scenario", args->scenario,
                 "scenario YAML for the simulator outputs (default: the recording's scenario.yaml attachment)");
  ex->add_option("--mode", args->mode, "clock mode of the run: lockstep | realtime (default: the recording's metadata)");
  ex->callback([args, exit_code] {
    namespace t = skyarm::mcap::tools;
    t::ExportResult r;
    try {
      r = t::export_csv(args->file, args->out, args->topics);
    } catch (const skyarm::mcap::McapError& e) {
      std::cerr << "skyarm export: " << e.what() << "\n";
      *exit_code = 2;
      return;
    } catch (const std::invalid_argument& e) {
      std::cerr << "skyarm export: " << e.what() << "\n";
      *exit_code = 2;
      return;
    }
    for (const auto& te : r.topics) {
      std::cout << te.file << ": " << te.rows << " rows (" << te.topic << ", " << te.type << ")\n";
      if (te.undecodable > 0) {
        std::cerr << "skyarm export: " << te.topic << ": " << te.undecodable << " messages do not decode as "
                  << te.type << " (first: " << te.first_undecodable << "); left out\n";
      }
    }
    for (const auto& s : r.skipped) std::cerr << "skyarm export: skipped " << s << "\n";
    if (!r.stopped.empty()) {
      std::cerr << "skyarm export: partial read of " << args->file << ": stopped at byte " << r.bytes_read << " of "
                << r.file_size << ": " << r.stopped << "\n";
    }
    int rc = 0;
    std::vector<std::string> reasons;  // why the exit code is not 0: repeated as the last line
    auto fail = [&](int code, const std::string& why) {
      rc = std::max(rc, code);
      reasons.push_back(why);
    };
    if (!r.complete() && !args->allow_partial) {
      fail(2, "partial read (stopped at byte " + std::to_string(r.bytes_read) + " of " + std::to_string(r.file_size) +
                  "; --allow-partial accepts it)");
    }
    // The simulator's outputs from a recorded loop (export_run.h).
    t::RunExportOptions ro;
    ro.file = args->file;
    ro.out_dir = args->out;
    ro.plots = !args->no_plots;
    ro.scenario = args->scenario;
    ro.mode = args->mode;
    auto log = [](skyarm::recording::LogLevel level, const std::string& m) {
      if (level == skyarm::recording::LogLevel::kInfo) std::cout << m << "\n";
      else std::cerr << "skyarm export: " << m << "\n";
    };
    using S = t::RunExportResult::Status;
    try {
      const t::RunExportResult run = t::export_run(ro, log);
      switch (run.status) {
        case S::kWritten:
          if (run.mode == "lockstep" && run.gaps > 0) {
            std::cerr << "skyarm export: the lockstep loop has " << run.gaps
                      << " gap(s): the recording is not complete (see the warnings above)\n";
            if (!args->allow_partial) fail(2, "the lockstep loop has gaps (--allow-partial accepts it)");
          }
          std::cout << run.csv << ": " << run.records << " records (the simulator's CSV, " << run.mode << ")"
                    << (ro.plots ? "; plots in " + args->out : "; no plots (--no-plots)") << "\n";
          break;
        case S::kNoLoop:
          std::cout << "skyarm export: " << run.message << "\n";
          break;
        case S::kMissingConfig:
          std::cerr << "skyarm export: " << run.message << "; the per-topic CSVs are written\n";
          fail(2, "missing configuration: " + run.message);
          break;
        case S::kNoLaw:
          std::cerr << "skyarm export: " << run.message << "\n";
          fail(2, run.message);
          break;
        case S::kNoPlots:
          std::cerr << "skyarm export: " << run.message << "\n";
          fail(1, "no plots: " + run.message);
          break;
      }
    } catch (const skyarm::config::ConfigError& e) {
      std::cerr << "skyarm export: " << e.what() << "\n";
      fail(2, e.what());
    } catch (const skyarm::mcap::McapError& e) {
      std::cerr << "skyarm export: " << e.what() << "\n";
      fail(2, e.what());
    } catch (const std::invalid_argument& e) {
      std::cerr << "skyarm export: " << e.what() << "\n";
      fail(2, e.what());
    } catch (const std::exception& e) {
      std::cerr << "skyarm export: " << e.what() << "\n";
      fail(1, e.what());
    }
    if (rc != 0) {
      std::string line = "skyarm export: exit " + std::to_string(rc) + ": ";
      for (std::size_t i = 0; i < reasons.size(); ++i) line += (i ? "; " : "") + reasons[i];
      std::cerr << line << "\n";
    }
    *exit_code = rc;
  });
#endif
}

}  // namespace skyarm::tools
