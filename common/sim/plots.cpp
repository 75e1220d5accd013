#include "common/sim/plots.h"

#include <sched.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

extern char** environ;

#ifndef SKYARM_PLOT_SCRIPT
#error "SKYARM_PLOT_SCRIPT must be defined (absolute path of tools/plot/plot_run.py)"
#endif

namespace skyarm::sim {

const char* plot_run_script() { return SKYARM_PLOT_SCRIPT; }

int run_process(const std::vector<std::string>& args) {
  if (args.empty()) throw std::invalid_argument("run_process: no program");
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // The child runs SCHED_OTHER whatever this process runs at: a recorder on a realtime
  // policy (docs/realtime.md) must not hand its priority to a plotting script.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sched_param normal{};
  normal.sched_priority = 0;
  posix_spawnattr_setschedpolicy(&attr, SCHED_OTHER);
  posix_spawnattr_setschedparam(&attr, &normal);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSCHEDULER);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], nullptr, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

PlotStatus plot_run(const RunPlots& r, std::string* why) {
  if (!std::filesystem::exists(kPlotPython)) {
    *why = std::string("plots need ") + kPlotPython + " with matplotlib (apt-get install python3-matplotlib)";
    return PlotStatus::kNoMatplotlib;
  }
  if (!std::filesystem::exists(plot_run_script())) {
    *why = std::string("plot script not found: ") + plot_run_script();
    return PlotStatus::kFailed;
  }
  std::vector<std::string> args{kPlotPython, plot_run_script(), "--dir", r.dir,
                                "--tc1", std::to_string(r.tc1), "--tc23", std::to_string(r.tc23),
                                "--title", r.title, "--laws"};
  args.insert(args.end(), r.laws.begin(), r.laws.end());
  const int status = run_process(args);
  if (status == 3) {  // plot_run.py: numpy or matplotlib cannot be imported
    *why = std::string(kPlotPython) + " has no matplotlib (apt-get install python3-matplotlib)";
    return PlotStatus::kNoMatplotlib;
  }
  if (status != 0) {
    *why = std::string("plotting failed (") + plot_run_script() + " exited with " + std::to_string(status) + ")";
    return PlotStatus::kFailed;
  }
  return PlotStatus::kWritten;
}

}  // namespace skyarm::sim
