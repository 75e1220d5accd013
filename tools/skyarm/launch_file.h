#pragma once
/// @file
/// Launch files: the set of processes `skyarm launch` starts (deploy/launch/*.yaml).
///
/// Format (every key is checked; an unknown key is an error, so a typo never goes unnoticed):
///
///     name: demo                       # optional, for messages
///     description: ...                 # optional, free text
///     grace_period: 5                  # optional, s between SIGTERM and SIGKILL on stop (default 5)
///     vars:                            # optional defaults for ${...}; `--set k=v`, `--domain`
///       scenario: ${launch_dir}/../scenarios/paper.yaml   #   and `--out` override them
///     processes:                       # started in this order
///       - name: plant                  # required, unique, [A-Za-z0-9_.-]+ (the log prefix)
///         executable: plant            # required; see resolution below
///         args: [--domain, "${domain}"]# optional list of scalars
///         env: {SKYARM_LOG: info}      # optional map, added to the launcher's environment
///         exit_ends_launch: false      # optional; true: its exit with status 0 ends the launch
///                                      #   (the others are stopped, exit 0)
///         start_delay: 0.5             # optional, s after the launch starts (default 0)
///         enabled: "${bridge}"         # optional, substituted: true (default) starts it, false
///                                      #   leaves it out (its executable is not checked)
///         stop_grace: 30               # optional, s between SIGTERM and SIGKILL for this process
///                                      #   (default: grace_period; for a process that writes
///                                      #   outputs at exit, e.g. the logger's plots)
///         others_exit_within: 90       # optional, s: once it exited with status 0, every other
///                                      #   process must exit on its own within this; one that
///                                      #   does not is stopped (SIGTERM, then its grace) and the
///                                      #   launch fails naming it (a run's end that never
///                                      #   reached a process, or a hang at exit)
///
/// Substitutions `${name}` apply to `executable`, `args`, `env` values and `vars` values;
/// `$$` is a literal `$`. Built-in variables: `bin` (the directory holding `skyarm`),
/// `launch_dir` (the launch file's directory, absolute), `domain` (default 0) and `out`
/// (only when given by `--out` or `vars`). `vars` entries are evaluated in file order and may
/// use built-ins, command-line values and earlier entries. A command-line value always wins.
/// An undefined variable is an error naming the key where it was used.
///
/// Booleans (`exit_ends_launch`, `enabled` after substitution) are those of every configuration
/// file, config::parse_boolean: true, True, TRUE, false, False, FALSE; not 1/0, not yes/no.
///
/// Executable resolution: a name without '/' is looked up first in `bin` (the project's own
/// executables, so a launch never picks up a stale installed copy), then in PATH; a name with
/// '/' is used as given (relative to the current directory). It must exist and be executable
/// when the file is loaded, before any process starts.

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace skyarm::tools {

/// One process of a launch, fully resolved (no `${...}` left).
struct LaunchProcess {
  std::string name;
  std::string executable;  ///< absolute or cwd-relative path, checked executable
  std::vector<std::string> args;
  std::vector<std::pair<std::string, std::string>> env;
  bool exit_ends_launch = false;
  double start_delay_s = 0.0;
  double stop_grace_s = -1.0;  ///< < 0: the launch's grace_period
  double others_exit_within_s = -1.0;  ///< < 0: no bound on the others after its exit
};

struct LaunchSpec {
  std::string file;  ///< the file it was loaded from
  std::string name;
  double grace_period_s = 5.0;
  std::vector<LaunchProcess> processes;
};

/// Values that come from the command line (`--domain`, `--out`, `--set`) plus `bin`.
using LaunchVariables = std::map<std::string, std::string>;

/// Loads and validates a launch file. Throws skyarm::config::ConfigError naming the file, the
/// key (e.g. `processes[2].executable`) and the problem.
LaunchSpec load_launch_file(const std::string& path, const LaunchVariables& command_line_vars);

/// Expands `${name}` and `$$` in `text` from `vars`; `key` names the place for errors.
/// Throws ConfigError(file, key, ...) on an undefined variable or an unterminated `${`.
std::string substitute_variables(const std::string& text, const LaunchVariables& vars,
                                 const std::string& file, const std::string& key);

}  // namespace skyarm::tools
