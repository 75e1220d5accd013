// The controller process. See node.h for its I/O contract; `controller --help` lists every option.
#include <spdlog/spdlog.h>

#include "common/config/scenario_loader.h"
#include "common/runtime/app.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/shutdown.h"
#include "components/controller/node.h"

int main(int argc, char** argv) {
  using namespace skyarm;
  static std::string law;
  static std::string id;
  static int strength = -1;
  static bool no_shadow = false;
  return runtime::run_component(
      argc, argv, "controller", "SkyArm controller: FTSMC, AFTSMC or PT-AFTSMC commands from state, estimate and reference",
      [](CLI::App& app, runtime::CommonOptions& common) -> runtime::Body {
        app.add_option("--law", law, "control law (default: controller.law in the config, pt-aftsmc)")
            ->check(CLI::IsMember({"ftsmc", "aftsmc", "pt-aftsmc"}));
        app.add_option("--id", id, "controller id in commands and status (default controller/<law>)");
        app.add_option("--strength", strength,
                       "OWNERSHIP_STRENGTH of the command writer: the plant applies the strongest "
                       "live controller (default: controller.strength in the config, 10)")
            ->check(CLI::Range(0, 1 << 30));
        app.add_flag("--no-shadow", no_shadow,
                     "a standby does not run its law until it becomes the strongest (comparison "
                     "case for bumpless switching; default: controller.shadow in the config, true)");
        return [&common]() -> int {
          components::ControllerConfig cfg = components::ControllerConfig::load(common.config);
          if (!law.empty()) cfg.law = *control::parse_law(law);
          if (!id.empty()) cfg.id = id;
          if (cfg.id.empty()) cfg.id = std::string("controller/") + control::to_string(cfg.law);
          if (cfg.id.size() > 64) throw std::invalid_argument("--id '" + cfg.id + "': longer than 64 characters");
          if (strength >= 0) cfg.strength = strength;
          if (no_shadow) cfg.shadow = false;
          const sim::Scenario scenario = config::load_scenario(common.scenario);
          if (common.check) {
            spdlog::info("configuration OK ({}, {})", common.config, common.scenario);
            return 0;
          }
          components::ControllerNode node(cfg, scenario, common);
          const int rc = node.run();
          runtime::leave_realtime();  // the loop is over: teardown at normal priority
          spdlog::info("summary: {}; {}", node.summary(), runtime::applied_scheduling());
          runtime::arm_teardown_watchdog(rc);
          return rc;
        };
      });
}
