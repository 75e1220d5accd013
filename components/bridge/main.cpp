// The bridge process: a live Foxglove WebSocket view of every SkyArm topic. See node.h for
// its I/O contract; `bridge --help` lists every option; docs/bridge.md is the guide.
#include <spdlog/spdlog.h>

#include "common/config/scenario_loader.h"
#include "common/runtime/app.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/shutdown.h"
#include "components/bridge/node.h"

int main(int argc, char** argv) {
  using namespace skyarm;
  static std::string address;
  static int port = -1;
  static double scene_rate = 0.0, series_rate = 0.0, relay_rate = 0.0;
  static long long max_client_buffer = 0;
  return runtime::run_component(
      argc, argv, "bridge",
      "SkyArm bridge: serves every topic live over the Foxglove WebSocket protocol (foxglove.websocket.v1), "
      "with a 3D view and tracking errors computed from the plant's state",
      [](CLI::App& app, runtime::CommonOptions& common) -> runtime::Body {
        app.add_option("--address", address, "IP address to listen on (default: bridge.address, 127.0.0.1)");
        app.add_option("--port", port, "TCP port (default: bridge.port, 8765; 0: any free port, logged)");
        app.add_option("--scene-rate", scene_rate, "Hz, at most, of skyarm/bridge/tf and skyarm/bridge/scene");
        app.add_option("--series-rate", series_rate, "Hz, at most, of skyarm/bridge/tracking");
        CLI::Option* relay_flag = app.add_option("--relay-rate", relay_rate,
                       "Hz, about, of the relayed per-step topics (state, truth, estimate, reference, commands, "
                       "controller status; default: bridge.relay_rate, 100); 0: every sample");
        app.add_option("--max-client-buffer", max_client_buffer,
                       "bytes that may wait for one client before its new messages are dropped");
        return [&common, relay_flag]() -> int {
          components::BridgeConfig cfg = components::BridgeConfig::load(common.config);
          if (!address.empty()) cfg.address = address;
          if (port >= 0 || port < -1) cfg.port = port;
          if (scene_rate != 0.0) cfg.scene_rate = scene_rate;
          if (series_rate != 0.0) cfg.series_rate = series_rate;
          if (relay_flag->count() > 0) cfg.relay_rate = relay_rate;
          if (max_client_buffer != 0) cfg.max_client_buffer = max_client_buffer;
          cfg.validate("(command line)");
          const sim::Scenario scenario = config::load_scenario(common.scenario);
          if (common.check) {
            spdlog::info("configuration OK ({}, {})", common.config, common.scenario);
            return 0;
          }
          components::BridgeNode node(cfg, scenario, common);
          const int rc = node.run();
          runtime::leave_realtime();  // the loop is over: teardown at normal priority
          spdlog::info("summary: {}", node.summary());
          runtime::arm_teardown_watchdog(rc);
          return rc;
        };
      });
}
