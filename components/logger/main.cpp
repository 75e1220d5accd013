// The logger process. See node.h for its I/O contract; `logger --help` lists every option.
#include <spdlog/spdlog.h>

#include "common/config/scenario_loader.h"
#include "common/runtime/app.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/shutdown.h"
#include "components/logger/node.h"

int main(int argc, char** argv) {
  using namespace skyarm;
  static std::string out;
  static bool no_plots = false;
  static int stride = 0;
  static std::string exact;
  static std::string mcap;
  static std::string command_line;
  for (int i = 0; i < argc; ++i) command_line += (i ? " " : "") + std::string(argv[i]);
  return runtime::run_component(
      argc, argv, "logger",
      "SkyArm logger (recorder): records every topic to MCAP and writes the simulator's CSV, summary JSON and plots",
      [](CLI::App& app, runtime::CommonOptions& common) -> runtime::Body {
        app.add_option("--out", out, "output directory (default: logger.out in the config)");
        app.add_flag("--no-plots", no_plots, "skip the PNG plots");
        app.add_option("--csv-stride", stride, "write every N-th record to the CSV")->check(CLI::PositiveNumber);
        app.add_option("--exact-csv", exact,
                       "also write every record with 17 significant digits to this file (for "
                       "bit-level comparison with the simulator)");
        app.add_option("--mcap", mcap, "record every topic to this MCAP file (default: logger.mcap in the config)");
        return [&common]() -> int {
          components::LoggerConfig cfg = components::LoggerConfig::load(common.config);
          if (!out.empty()) cfg.out_dir = out;
          if (no_plots) cfg.plots = false;
          if (stride > 0) cfg.csv_stride = stride;
          cfg.exact_csv = exact;
          if (!mcap.empty()) cfg.mcap = mcap;
          cfg.command_line = command_line;
          const sim::Scenario scenario = config::load_scenario(common.scenario);
          if (common.check) {
            spdlog::info("configuration OK ({}, {})", common.config, common.scenario);
            return 0;
          }
          components::LoggerNode node(cfg, scenario, common);
          const int rc = node.run();
          runtime::leave_realtime();  // the loop is over: teardown at normal priority
          spdlog::info("summary: {}; {}", node.summary(), runtime::applied_scheduling());
          runtime::arm_teardown_watchdog(rc);
          return rc;
        };
      });
}
