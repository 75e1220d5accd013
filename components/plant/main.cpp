// The plant process. See node.h for its I/O contract and deploy/config/plant.yaml for its
// parameters; `plant --help` lists every option.
#include <spdlog/spdlog.h>

#include "common/config/scenario_loader.h"
#include "common/runtime/app.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/shutdown.h"
#include "components/plant/node.h"

int main(int argc, char** argv) {
  using namespace skyarm;
  static double duration = -2.0;  // sentinel: not given
  static int min_state_readers = -1, min_truth_readers = -1;  // -1: the config's
  return runtime::run_component(
      argc, argv, "plant", "SkyArm plant: the simulated aerial manipulator (state, truth, status)",
      [](CLI::App& app, runtime::CommonOptions& common) -> runtime::Body {
        app.add_option("--duration", duration,
                       "seconds of simulated time to run (default: plant.duration in the config, "
                       "itself defaulting to the scenario's duration); 0 = until stopped (realtime)")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--min-state-readers", min_state_readers,
                       "startup: wait for this many state readers (default: plant.min_state_readers)")
            ->check(CLI::Range(0, 64));
        app.add_option("--min-truth-readers", min_truth_readers,
                       "startup: wait for this many truth readers, e.g. logger + monitor (default: "
                       "plant.min_truth_readers)")
            ->check(CLI::Range(0, 64));
        return [&common]() -> int {
          components::PlantConfig cfg = components::PlantConfig::load(common.config);
          if (duration >= 0.0) cfg.duration = duration;
          if (min_state_readers >= 0) cfg.min_state_readers = min_state_readers;
          if (min_truth_readers >= 0) cfg.min_truth_readers = min_truth_readers;
          const sim::Scenario scenario = config::load_scenario(common.scenario);
          if (common.clock_mode() == runtime::ClockMode::kLockstep && cfg.duration == 0.0) {
            throw std::invalid_argument("--duration 0 (unbounded) needs --mode realtime");
          }
          if (common.check) {
            spdlog::info("configuration OK ({}, {})", common.config, common.scenario);
            return 0;
          }
          components::PlantNode node(cfg, scenario, common);
          const int rc = node.run();
          runtime::leave_realtime();  // the loop is over: teardown at normal priority
          spdlog::info("summary: {}; {}", node.summary(), runtime::applied_scheduling());
          runtime::arm_teardown_watchdog(rc);
          return rc;
        };
      });
}
