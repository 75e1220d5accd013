#pragma once
/// @file
/// The paper's figures from a run's CSVs: tools/plot/plot_run.py run by Debian's python3
/// (numpy, matplotlib), as `skyarm sim`, the logger and `skyarm export` do; and run_process(),
/// the one place that starts a helper program (no shell).

#include <string>
#include <vector>

namespace skyarm::sim {

/// Debian's interpreter: the `python3` first on PATH may lack numpy/matplotlib.
inline constexpr const char* kPlotPython = "/usr/bin/python3";
/// tools/plot/plot_run.py, absolute (compiled in).
const char* plot_run_script();

/// Runs argv (argv[0] an absolute path, no shell) and waits; returns its exit status, or 128 +
/// the signal that killed it. Throws std::runtime_error if it cannot be started.
int run_process(const std::vector<std::string>& args);

struct RunPlots {
  std::string dir;                ///< holds <law>.csv; the PNGs are written there
  double tc1 = 0.0, tc23 = 0.0;   ///< the observer's Tc1 and the controller's Tc2 + Tc3 (s)
  std::string title;
  std::vector<std::string> laws;  ///< control::to_string names
};

enum class PlotStatus { kWritten, kNoMatplotlib, kFailed };

/// Runs plot_run.py. On anything but kWritten, `*why` says what went wrong in one sentence
/// (python3 or matplotlib missing, the script's exit status).
PlotStatus plot_run(const RunPlots& request, std::string* why);

}  // namespace skyarm::sim
