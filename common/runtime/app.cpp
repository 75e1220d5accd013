#include "common/runtime/app.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <iostream>

#include <spdlog/spdlog.h>

#include "common/config/config_error.h"
#include "common/netem/netem_config.h"
#include "common/runtime/logging.h"
#include "common/runtime/security.h"
#include "common/runtime/shutdown.h"
#include "common/runtime/startup.h"

namespace skyarm::runtime {

ClockMode CommonOptions::clock_mode() const {
  return mode == "lockstep" ? ClockMode::kLockstep : ClockMode::kRealtime;
}

int DdsOptions::resolved_domain() const {
  return domain_given ? domain : domain_from_environment().value_or(0);
}

std::optional<std::string> DdsOptions::security_dir() const {
  return security::select_security_dir(security_given ? std::optional<std::string>(security_flag) : std::nullopt);
}

ParticipantOptions DdsOptions::participant(const std::string& name) const {
  ParticipantOptions p;
  p.profiles_file = profiles;
  p.participant_profile = participant_profile;
  p.domain_id = resolved_domain();
  p.name = name;
  p.security_dir = security_dir();
  return p;
}

void add_dds_options(CLI::App& app, DdsOptions* o, bool security) {
  o->profiles = default_profiles_file();
  o->participant_profile = profile::kParticipant;
  app.add_option("--profiles", o->profiles, "Fast DDS XML QoS profiles file (env SKYARM_PROFILES)")
      ->capture_default_str();
  app.add_option("--participant-profile", o->participant_profile,
                 std::string("participant profile in the profiles file: ") + profile::kParticipant +
                     " (shared memory + UDPv4) or " + profile::kParticipantUdp + " (UDPv4 only)")
      ->capture_default_str();
  app.add_option("--domain", o->domain,
                 "DDS domain id, 0..232 (default: env SKYARM_DOMAIN, else ROS_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0, 232))
      ->each([o](const std::string&) { o->domain_given = true; });
  if (!security) return;
  app.add_option("--security", o->security_flag,
                 "DDS Security keystore directory (env SKYARM_SECURITY), made by `skyarm keystore "
                 "create`; the identity is the participant's name")
      ->each([o](const std::string&) { o->security_given = true; });
}

ParticipantOptions CommonOptions::participant(const std::string& name) const {
  ParticipantOptions p;
  p.profiles_file = profiles;
  p.participant_profile = participant_profile;
  p.domain_id = domain;  // resolved by run_component
  p.name = name;
  p.netem = netem;
  p.security_dir = security;
  p.shared_memory = !no_shared_memory;
  p.startup_retry_s = startup_retry;
  return p;
}

std::string default_profiles_file() {
  if (const char* env = std::getenv("SKYARM_PROFILES"); env && *env) return env;
  return SKYARM_DEFAULT_PROFILES;
}
std::string default_scenario_file() { return SKYARM_DEFAULT_SCENARIO; }
std::string default_config_file(const std::string& component) {
  return std::string(SKYARM_DEFAULT_CONFIG_DIR) + "/" + component + ".yaml";
}

std::optional<int> domain_from_environment() {
  for (const char* name : {"SKYARM_DOMAIN", "ROS_DOMAIN_ID"}) {
    const char* env = std::getenv(name);
    if (!env || !*env) continue;
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(env, &end, 10);
    if (errno != 0 || !end || *end != '\0' || v < 0 || v > 232) {
      throw std::invalid_argument(std::string(name) + "='" + env + "' is not a DDS domain id (a whole number in 0..232)");
    }
    return static_cast<int>(v);
  }
  return std::nullopt;
}

void add_common_options(CLI::App& app, CommonOptions* o, const std::string& component) {
  o->config = default_config_file(component);
  o->scenario = default_scenario_file();
  app.add_option("--config", o->config, "component YAML configuration")->capture_default_str();
  add_dds_options(app, o);
  app.add_option("--mode", o->mode,
                 "clock mode: realtime (the plant runs on a wall-clock timer) or lockstep (every "
                 "step waits for the command computed from its state)")
      ->check(CLI::IsMember({"realtime", "lockstep"}))
      ->capture_default_str();
  app.add_option("--scenario", o->scenario, "scenario YAML (model, disturbance, reference, gains)")
      ->capture_default_str();
  app.add_option("--startup-timeout", o->startup_timeout,
                 "seconds to wait for peers before exiting with code 1 (0 = forever)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--startup-retry", o->startup_retry,
                 "secured only: seconds after which an unmet startup wait re-creates the participant "
                 "(a new GUID), doubling each time, within --startup-timeout (0 = never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--log-level", o->log_level, std::string("log level: ") + kLogLevels)
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_option("--netem", o->netem_spec,
                 "latency injection on this process's outgoing datagrams (env SKYARM_NETEM), e.g. "
                 "delay=5ms,jitter=1ms,dist=normal,loss=0.02,dst=127.0.0.1:7413; fields delay, "
                 "jitter, dist, loss, dst, seed, reorder, limit, limit_bytes "
                 "(common/netem/netem_config.h)");
  app.add_flag("--no-shared-memory", o->no_shared_memory,
               "no shared memory with the other processes (UDPv4 only, data sharing off): for a "
               "process that may be killed or stopped while the others fly on, e.g. a failover "
               "controller (Fast DDS 2.9.1 cannot recover a lock it held in a peer's shared memory)");
  app.add_option("--sched-policy", o->sched_policy_flag,
                 "scheduling policy of the process's threads: other, fifo or rr (config: "
                 "scheduling.policy); refused without root or RLIMIT_RTPRIO, then one warning")
      ->check(CLI::IsMember({"other", "fifo", "rr"}));
  app.add_option("--sched-priority", o->sched_priority_flag,
                 "realtime priority 1..99 for --sched-policy fifo|rr (config: scheduling.priority)")
      ->check(CLI::Range(0, 99));
  app.add_option("--sched-dds-priority", o->sched_dds_priority_flag,
                 "priority 1..99 of Fast DDS's own threads (timers, discovery, repairs), same policy; the "
                 "threads that deliver the loop's samples keep --sched-priority; 0 = --sched-priority "
                 "(config: scheduling.dds_priority)")
      ->check(CLI::Range(0, 99));
  app.add_flag("--lock-memory", o->lock_memory_flag,
               "lock the process's memory (mlockall), so no page fault stalls the loop (config: "
               "scheduling.lock_memory)");
  app.add_option("--cpus", o->cpus_flag, "CPU affinity, e.g. 1 or 0,2-3 (config: scheduling.cpus)");
  app.add_flag("--check", o->check, "parse the flags, the config and the scenario, then exit 0");
}

int run_component(int argc, char** argv, const std::string& component,
                  const std::string& description,
                  const std::function<Body(CLI::App&, CommonOptions&)>& declare) {
  install_signal_handling();
  CLI::App app(description, component);
  CommonOptions common;
  Body body;
  try {
    add_common_options(app, &common, component);
    body = declare(app, common);
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    init_logging(component, common.log_level);
    common.domain = common.resolved_domain();
    const CLI::Option* netem_flag = app.get_option("--netem");
    common.netem = netem::select_netem_config(
        netem_flag->count() > 0 ? std::optional<std::string>(common.netem_spec) : std::nullopt);
    common.security = common.security_dir();
    if (common.security) security::preflight_keystore(*common.security);
    common.scheduling = SchedulingOptions::from_config(common.config);
    if (app.get_option("--sched-policy")->count() > 0) {
      const std::string& p = common.sched_policy_flag;
      common.scheduling.policy = p == "fifo" ? SchedPolicy::kFifo : p == "rr" ? SchedPolicy::kRoundRobin : SchedPolicy::kOther;
    }
    if (app.get_option("--sched-priority")->count() > 0) common.scheduling.priority = common.sched_priority_flag;
    if (app.get_option("--sched-dds-priority")->count() > 0) {
      common.scheduling.dds_priority = common.sched_dds_priority_flag;
    }
    if (app.get_option("--lock-memory")->count() > 0) common.scheduling.lock_memory = common.lock_memory_flag;
    if (app.get_option("--cpus")->count() > 0) {
      common.scheduling.cpus = SchedulingOptions::parse_cpus(common.cpus_flag, "--cpus");
    }
    common.scheduling.validate();
    if (!common.check) apply_scheduling(common.scheduling);
    for (int retry = 1;; ++retry) {
      try {
        return body();
      } catch (const StartupStalled& e) {
        if (common.startup_timeout > 0) {
          common.startup_timeout = std::max(0.1, common.startup_timeout - e.waited_s());
        }
        common.startup_retry *= 2.0;
        spdlog::warn("{}. Re-creating the participant (retry {}, a new GUID; docs/security.md, "
                     "\"A secured start that stalls\")",
                     e.what(), retry);
      }
    }
  } catch (const config::ConfigError& e) {
    spdlog::error("configuration: {}", e.what());
    return 2;
  } catch (const ProfileError& e) {
    spdlog::error("QoS profiles: {}", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    spdlog::error("invalid input: {}", e.what());
    return 2;
  } catch (const StartupTimeout& e) {
    spdlog::error("{}", e.what());
    return 1;
  } catch (const DdsError& e) {
    spdlog::error("DDS: {}", e.what());
    return 1;
  } catch (const std::exception& e) {
    spdlog::error("fatal: {}", e.what());
    return 1;
  }
}

}  // namespace skyarm::runtime
