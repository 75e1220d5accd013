#pragma once
/// @file
/// Starts the lockstep loop's four processes (observer, reference, controller pt-aftsmc, and the
/// plant for `duration` s, waiting for 4 state readers) in a ProcessGroup: the recorder tests
/// add their own logger. `args(name, extra)` builds one process's command line (the caller's
/// binary dir, domain, profiles and participant profile); the logs go to <dir>/<name>.log.

#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "tests/e2e/process_group.h"

namespace skyarm::testing {

using LoopArgs = std::function<std::vector<std::string>(const char* name, const std::vector<std::string>& extra)>;

/// One lockstep process's command line: <build>/bin/<name> on `domain` with the shipped
/// profiles and the paper's scenario (60 s startup timeout, log level info), then `extra`.
inline std::vector<std::string> lockstep_args(const char* name, int domain, const std::vector<std::string>& extra = {}) {
  const std::string source = SKYARM_SOURCE_DIR;
  std::vector<std::string> a{std::string(SKYARM_BINARY_DIR) + "/bin/" + name,
                             "--mode", "lockstep", "--domain", std::to_string(domain),
                             "--profiles", source + "/deploy/qos/skyarm_profiles.xml",
                             "--scenario", source + "/deploy/scenarios/paper.yaml",
                             "--startup-timeout", "60", "--log-level", "info"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

inline void start_lockstep_loop(ProcessGroup& group, const LoopArgs& args, const std::string& dir, double duration,
                                double command_timeout_s = 60.0) {
  const std::string plant_cfg = dir + "/plant.yaml";
  std::ofstream(plant_cfg) << "plant:\n  min_state_readers: 3\nlockstep:\n  command_timeout: " << command_timeout_s
                           << "\n";
  group.start("observer", args("observer", {}), dir + "/observer.log");
  group.start("reference", args("reference", {}), dir + "/reference.log");
  group.start("controller", args("controller", {"--law", "pt-aftsmc"}), dir + "/controller.log");
  group.start("plant", args("plant", {"--config", plant_cfg, "--duration", std::to_string(duration)}),
              dir + "/plant.log");
}

/// start_lockstep_loop with lockstep_args on `domain`.
inline void start_lockstep_loop(ProcessGroup& group, int domain, const std::string& dir, double duration) {
  start_lockstep_loop(
      group, [domain](const char* name, const std::vector<std::string>& extra) { return lockstep_args(name, domain, extra); },
      dir, duration);
}

}  // namespace skyarm::testing
