// The observer process. See node.h for its I/O contract; `observer --help` lists every option.
#include <spdlog/spdlog.h>

#include "common/config/scenario_loader.h"
#include "common/runtime/app.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/shutdown.h"
#include "components/observer/node.h"

int main(int argc, char** argv) {
  using namespace skyarm;
  return runtime::run_component(
      argc, argv, "observer", "SkyArm observer: predefined-time disturbance estimate from the plant's state",
      [](CLI::App&, runtime::CommonOptions& common) -> runtime::Body {
        return [&common]() -> int {
          const components::ObserverConfig cfg = components::ObserverConfig::load(common.config);
          const sim::Scenario scenario = config::load_scenario(common.scenario);
          if (common.check) {
            spdlog::info("configuration OK ({}, {})", common.config, common.scenario);
            return 0;
          }
          components::ObserverNode node(cfg, scenario, common);
          const int rc = node.run();
          runtime::leave_realtime();  // the loop is over: teardown at normal priority
          spdlog::info("summary: {}; {}", node.summary(), runtime::applied_scheduling());
          runtime::arm_teardown_watchdog(rc);
          return rc;
        };
      });
}
