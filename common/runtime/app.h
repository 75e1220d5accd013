#pragma once
/// @file
/// The one main() shape every component shares: build, run, stop on a signal, exit 0/2/1
/// (docs/architecture.md, "Layers of `common/`").
///
///     int main(int argc, char** argv) {
///       return skyarm::runtime::run_component(argc, argv, "plant", "SkyArm plant",
///           [](CLI::App& app, CommonOptions& common) {   // declare flags
///             ...
///             return [&]() -> int { ...; return 0; };     // body, after parsing
///           });
///     }
///
/// Exit codes: 0 ok (and --help, --check), 2 bad input (invalid flag, config::ConfigError,
/// ProfileError, std::invalid_argument), 1 runtime failure (DdsError, StartupTimeout, any
/// other exception). Signal handling is installed before anything else.
///
/// Common flags: --config, --profiles, --participant-profile, --domain, --mode,
/// --startup-timeout, --startup-retry, --log-level, --check, --scenario, --netem, --security, --no-shared-memory,
/// and the realtime-execution flags --sched-policy, --sched-priority, --sched-dds-priority,
/// --lock-memory, --cpus.
///
/// Secured start retry (startup.h): when the body throws StartupStalled, everything it made
/// has been destroyed by then; the body runs again with --startup-retry doubled and
/// --startup-timeout reduced by the time that attempt waited, so the whole start stays within
/// --startup-timeout. Each retry is logged as a warning naming what was missing and the peers.
///
/// Realtime execution (scheduling.h) is applied to the main thread after the flags and the
/// config's `scheduling` section are read and before the body runs, so the participant the body
/// creates, and every Fast DDS thread, inherits it.
///
/// --security DIR (env SKYARM_SECURITY when the flag is absent): every participant of the
/// process runs with DDS Security from the keystore DIR (`skyarm keystore create`), its identity
/// chosen by the participant name. The keystore's shared files are checked before the body (so
/// --check validates them too); a missing or bad file is a SecurityError naming it: exit 2.
///
/// --netem SPEC (env SKYARM_NETEM when the flag is absent) turns latency injection on for
/// every participant of the process (common/netem/netem_config.h has the grammar). The spec is
/// parsed after the flags, before the body (so --check validates it too); a bad spec is a
/// ConfigError naming the source and the field: exit 2.

#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "common/netem/netem_config.h"
#include "common/runtime/participant.h"
#include "common/runtime/scheduling.h"

namespace skyarm::runtime {

/// How any SkyArm process joins the DDS domain, component or tool (`skyarm topic`, `skyarm
/// switch`, `skyarm play`, the benchmarks): its flags (add_dds_options), resolved the same way.
struct DdsOptions {
  std::string profiles;     ///< Fast DDS XML profiles
  std::string participant_profile = profile::kParticipant;
  int domain = 0;           ///< --domain as given (meaningful if domain_given)
  bool domain_given = false;
  std::string security_flag;    ///< --security as given (meaningful if security_given)
  bool security_given = false;  ///< --security was on the command line (even empty)

  /// --domain, else domain_from_environment(), else 0. Throws std::invalid_argument for a bad
  /// SKYARM_DOMAIN / ROS_DOMAIN_ID.
  int resolved_domain() const;
  /// --security, else SKYARM_SECURITY, else none (security::select_security_dir). Throws
  /// security::SecurityError for an empty flag.
  std::optional<std::string> security_dir() const;
  /// The participant `name` (its keystore identity when secured) with these options alone.
  ParticipantOptions participant(const std::string& name) const;
};

/// Adds --profiles, --participant-profile, --domain and, with `security`, --security.
void add_dds_options(CLI::App& app, DdsOptions* options, bool security = true);

/// A component's options: the DDS ones and the rest of add_common_options().
struct CommonOptions : DdsOptions {
  std::string config;       ///< component YAML (deploy/config/<component>.yaml)
  std::string mode = "realtime";  ///< realtime | lockstep
  double startup_timeout = 30.0;  ///< s, 0 = wait forever
  /// Secured only: re-create the component when its startup wait is still unmet after this
  /// many seconds (doubling each time, within startup_timeout; startup.h). 0 = never.
  double startup_retry = 8.0;
  std::string log_level = "info";
  bool check = false;             ///< parse config and flags, then exit 0
  std::string scenario;           ///< scenario YAML (deploy/scenarios/paper.yaml)
  std::string netem_spec;         ///< --netem as given (meaningful only if the flag was given)
  /// Latency injection in force (from --netem, else SKYARM_NETEM), resolved by run_component
  /// before the body runs; nullopt = off. Copied into every participant().
  std::optional<netem::NetemConfig> netem;
  /// DDS Security keystore in force (--security, else SKYARM_SECURITY; common/runtime/
  /// security.h), checked by run_component before the body; nullopt = unsecured. Copied into
  /// every participant().
  std::optional<std::string> security;
  bool no_shared_memory = false;  ///< --no-shared-memory (ParticipantOptions::shared_memory = false)
  /// Realtime execution in force: the config's `scheduling` section overridden by the
  /// --sched-policy, --sched-priority, --sched-dds-priority, --lock-memory and --cpus flags
  /// (scheduling.h). Resolved by run_component before the body; applied there too, unless
  /// --check.
  SchedulingOptions scheduling;
  std::string sched_policy_flag;  ///< --sched-policy as given
  int sched_priority_flag = 0;    ///< --sched-priority as given
  int sched_dds_priority_flag = 0;  ///< --sched-dds-priority as given
  bool lock_memory_flag = false;  ///< --lock-memory
  std::string cpus_flag;          ///< --cpus as given

  ClockMode clock_mode() const;
  /// ParticipantOptions for a participant named `name`: the resolved domain and keystore, the
  /// latency injection, shared memory, the startup retry.
  ParticipantOptions participant(const std::string& name) const;
};

/// Source tree defaults (compiled in, overridable by flags and the SKYARM_PROFILES env var).
std::string default_profiles_file();
std::string default_scenario_file();
std::string default_config_file(const std::string& component);

/// The DDS domain the environment names: SKYARM_DOMAIN, else ROS_DOMAIN_ID (ROS 2's variable,
/// accepted as a fallback), else nullopt. A value that is not a whole number in 0..232 throws
/// std::invalid_argument naming the variable and the value: never a silent default.
std::optional<int> domain_from_environment();

/// Adds the common flags to `app`, with defaults for `component`.
void add_common_options(CLI::App& app, CommonOptions* options, const std::string& component);

/// Declares flags, parses, initializes logging, runs the body, maps exceptions to exit codes.
/// `declare` adds the component's own flags and returns the body to run after parsing.
using Body = std::function<int()>;
int run_component(int argc, char** argv, const std::string& component,
                  const std::string& description,
                  const std::function<Body(CLI::App&, CommonOptions&)>& declare);

}  // namespace skyarm::runtime
