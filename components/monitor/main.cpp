// The guarantee monitor process. See node.h for its I/O contract and report; `monitor --help`
// lists every option.
#include <cstdlib>
#include <string>

#include <spdlog/spdlog.h>

#include "common/config/scenario_loader.h"
#include "common/runtime/app.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/shutdown.h"
#include "components/monitor/node.h"

int main(int argc, char** argv) {
  using namespace skyarm;
  static std::string report;
  static double latency_budget = -1.0;
  static bool quiet = false;
  return runtime::run_component(
      argc, argv, "monitor",
      "SkyArm guarantee monitor: deadline misses, link latency, the observer's and PT-AFTSMC's "
      "predefined-time promises; alarms on skyarm/monitor/alarm and a JSON report at exit",
      [](CLI::App& app, runtime::CommonOptions& common) -> runtime::Body {
        app.add_option("--report", report, "write the JSON report to this file at exit (default: none)");
        app.add_option("--latency-budget", latency_budget,
                       "s: overrides monitor.latency_budget_s in the config (the sweep's result)")
            ->check(CLI::PositiveNumber);
        app.add_flag("--quiet", quiet,
                     "console: only the promise verdicts (no alarm lines); also SKYARM_QUIET=1, set by skyarm launch -q");
        return [&common]() -> int {
          components::MonitorNodeConfig cfg = components::MonitorNodeConfig::load(common.config);
          cfg.report_path = report;
          const char* env_quiet = std::getenv("SKYARM_QUIET");
          cfg.quiet = quiet || (env_quiet != nullptr && std::string(env_quiet) == "1");
          if (latency_budget > 0) cfg.checks.latency_budget_s = latency_budget;
          // The paper's bands are the scenario's (the ones the recorder's strict verdicts use).
          const sim::Scenario scenario = config::load_scenario(common.scenario);
          cfg.checks.observer_band = scenario.metrics.observer_band;
          cfg.checks.tracking_band = scenario.metrics.tracking_band;
          cfg.checks.validate();
          if (common.check) {
            spdlog::info("configuration OK ({}, {})", common.config, common.scenario);
            return 0;
          }
          components::MonitorNode node(cfg, scenario, common);
          const int rc = node.run();
          runtime::leave_realtime();  // the loop is over: teardown at normal priority
          spdlog::info("summary: {}; {}", node.summary(), runtime::applied_scheduling());
          runtime::arm_teardown_watchdog(rc);
          return rc;
        };
      });
}
