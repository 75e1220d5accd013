/// @file
/// `skyarm`: one command line for the simulator and the distributed system's tools.
/// Exit codes: 0 ok, 1 runtime failure, 2 bad input (flags, config, files).

#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "common/config/config_error.h"
#include "tools/skyarm/commands.h"
#ifdef SKYARM_WITH_DDS
#include "common/runtime/participant.h"
#endif

int main(int argc, char** argv) {
  CLI::App app{"SkyArm: predefined-time control of an aerial manipulator"};
  app.require_subcommand(1);
  int exit_code = 0;
  skyarm::tools::register_sim_commands(app, &exit_code);
  skyarm::tools::register_verify_commands(app, &exit_code);
  skyarm::tools::register_mcap_commands(app, &exit_code);
#ifdef SKYARM_WITH_DDS
  skyarm::tools::register_dds_commands(app, &exit_code);
  skyarm::tools::register_keystore_commands(app, &exit_code);
  skyarm::tools::register_record_commands(app, &exit_code);
  skyarm::tools::register_switch_commands(app, &exit_code);
  skyarm::tools::register_sweep_commands(app, &exit_code);
  skyarm::tools::register_bridge_commands(app, &exit_code);
#endif
  if (argc > 1 && argv[1][0] != '-') {
    // CLI11 says "A subcommand is required" for any unknown word; name it and list the commands.
    std::string known;
    bool found = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      found = found || sub->get_name() == argv[1];
      known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      std::cerr << "skyarm: unknown command '" << argv[1] << "' (commands: " << known << "; skyarm --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const skyarm::config::ConfigError& e) {
    std::cerr << "skyarm: " << e.what() << "\n";
    return 2;
#ifdef SKYARM_WITH_DDS
  } catch (const skyarm::runtime::ProfileError& e) {
    std::cerr << "skyarm: " << e.what() << "\n";
    return 2;
#endif
  } catch (const std::invalid_argument& e) {
    std::cerr << "skyarm: invalid input: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "skyarm: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
