#pragma once
/// @file
/// Subcommand registration for the `skyarm` tool. Each register_* function adds its
/// subcommands to `app`; a subcommand's callback stores its process exit code in
/// `*exit_code` (0 ok, 1 runtime failure, 2 bad input). Callbacks may throw
/// skyarm::config::ConfigError (exit 2) or any std::exception (exit 1); main() maps them.

#include <CLI/CLI.hpp>

namespace skyarm::tools {

/// `skyarm sim`: the in-process simulator (no DDS).
void register_sim_commands(CLI::App& app, int* exit_code);
/// `skyarm verify`, `skyarm verify merge`: Monte Carlo verification (verify_command.cpp).
void register_verify_commands(CLI::App& app, int* exit_code);
/// `skyarm info`, `skyarm export` (DDS builds): MCAP recordings (info_command.cpp).
void register_mcap_commands(CLI::App& app, int* exit_code);

#ifdef SKYARM_WITH_DDS
/// `skyarm launch`, `skyarm topic list|echo|hz`, ...
void register_dds_commands(CLI::App& app, int* exit_code);
/// `skyarm keystore create`: DDS Security keystore (keystore_command.cpp).
void register_keystore_commands(CLI::App& app, int* exit_code);
/// `skyarm play`, `skyarm replay`, `skyarm recheck`: recordings (record_commands.cpp).
void register_record_commands(CLI::App& app, int* exit_code);
/// `skyarm switch <controller-id>`: hot swap (switch_command.cpp).
void register_switch_commands(CLI::App& app, int* exit_code);
/// `skyarm bridge ...`: runs the Foxglove bridge component (bridge_command.cpp).
void register_bridge_commands(CLI::App& app, int* exit_code);
/// `skyarm sweep`: latency sweep of the distributed loop (sweep_command.cpp, sweep.h).
void register_sweep_commands(CLI::App& app, int* exit_code);
#endif

}  // namespace skyarm::tools
