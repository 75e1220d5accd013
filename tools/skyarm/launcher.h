#pragma once
/// @file
/// The process supervisor behind `skyarm launch`.
///
/// Contract:
/// - Children start in file order (after their start_delay), each in its own process group,
///   with PR_SET_PDEATHSIG(SIGKILL) so they die with the launcher even if it is SIGKILLed, and
///   with default signal dispositions and an empty signal mask.
/// - Every line a child writes is re-emitted as `[name] line`, stdout to the launcher's stdout
///   and stderr to its stderr (one write per line, so lines never interleave). A line longer
///   than 16 KiB is emitted in pieces; a last line without a newline is emitted at EOF.
///   Children's stdout is a pipe: a child that wants its lines to appear promptly flushes them
///   (spdlog does; plain stdio block-buffers).
/// - SIGINT, SIGTERM or SIGHUP to the launcher, `duration_s` elapsing, or the exit with status
///   0 of an `exit_ends_launch` process stop the launch: SIGTERM to every child's process group,
///   SIGKILL to what remains after the grace period (at once on a second signal). Exit code 0.
/// - A child that exits non-zero, dies of a signal, or cannot be executed, while the launch is
///   running, is a failure: the others are stopped the same way and the exit code is 1, with
///   a message naming the process and how it died.
/// - No orphans: the launcher is a child subreaper (PR_SET_CHILD_SUBREAPER), so descendants
///   whose parent died are reparented to it; when every child is gone it kills each child's
///   process group and then any remaining reparented descendant, and reaps them all.
/// The launcher's own messages go to stderr prefixed `[launch]`.

#include <string>

#include "tools/skyarm/launch_file.h"

namespace skyarm::tools {

struct LauncherOptions {
  double duration_s = 0.0;  ///< > 0: stop everything after this long (as on Ctrl-C)
  bool verbose = true;      ///< print the launcher's start/exit messages; false also sets SKYARM_QUIET=1 for the children
};

/// Runs the launch to completion and returns the process exit code (0 or 1). Must be called
/// from the process's main thread with no other threads running (fork safety, PDEATHSIG).
int run_launch(const LaunchSpec& spec, const LauncherOptions& options);

}  // namespace skyarm::tools
