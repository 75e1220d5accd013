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

inline void start_lockstep_loop(ProcessGroup& group, const LoopArgs& args, const std::string& dir, double duration,
                                double command_timeout_s = 60.0) {
  const std::string plant_cfg = dir + "/plant.yaml";
  std::ofstream(plant_cfg) << "plant:\n  min_state_readers: 4\nlockstep:\n  command_timeout: " << command_timeout_s
                           << "\n";
  group.start("observer", args("observer", {}), dir + "/observer.log");
  group.start("reference", args("reference", {}), dir + "/reference.log");
  group.start("controller", args("controller", {"--law", "pt-aftsmc"}), dir + "/controller.log");
  group.start("plant", args("plant", {"--config", plant_cfg, "--duration", std::to_string(duration)}),
              dir + "/plant.log");
}

}  // namespace skyarm::testing
