/// @file
/// The distributed system's subcommands: `skyarm launch` (launch_file.h, launcher.h) and
/// `skyarm topic list|echo|hz` (topic_commands.h).

#include <unistd.h>

#include <climits>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "common/config/config_error.h"
#include "tools/skyarm/commands.h"
#include "tools/skyarm/launch_file.h"
#include "common/runtime/app.h"
#include "tools/skyarm/launcher.h"
#include "tools/skyarm/topic_commands.h"

namespace skyarm::tools {
namespace {

namespace fs = std::filesystem;

/// The directory holding the running `skyarm` executable (its sibling executables are the
/// components), from /proc/self/exe.
std::string own_bin_dir() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return {};
  buf[n] = '\0';
  return fs::path(buf).parent_path().string();
}

struct LaunchCommandOptions {
  std::string file;
  int domain = -1;  // -1: the file's vars.domain, else 0
  std::string out;
  std::vector<std::string> sets;
  double grace_s = -1.0;  // -1: the file's grace_period
  double duration_s = 0.0;
  bool print_only = false;
  bool quiet = false;
};

void register_launch_command(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<LaunchCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "launch",
      "Start the processes of a launch file (deploy/launch/*.yaml), prefix their output with "
      "their names, stop them all on Ctrl-C/SIGTERM (exit 0); if one dies unexpectedly, stop "
      "the others and exit 1 naming it. Bad launch file: exit 2.");
  cmd->add_option("FILE", o->file, "launch file, e.g. deploy/launch/demo.yaml")->required();
  cmd->add_option("--domain", o->domain, "DDS domain id, ${domain} in the file (default: env SKYARM_DOMAIN, else ROS_DOMAIN_ID, else its vars.domain, else 0)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--out", o->out, "output directory, ${out} in the file (created if missing)");
  cmd->add_option("--set", o->sets, "KEY=VALUE for ${KEY} in the file (repeatable)");
  cmd->add_option("--grace", o->grace_s, "s between SIGTERM and SIGKILL when stopping (default: the file's grace_period, else 5)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", o->duration_s, "stop everything after S s (0: run until done or Ctrl-C)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--print", o->print_only, "print the resolved command lines and exit");
  cmd->add_flag("-q,--quiet", o->quiet, "only the processes' output and failures");
  cmd->callback([o, exit_code] {
    LaunchVariables vars;
    vars["bin"] = own_bin_dir();
    if (o->domain >= 0) {
      vars["domain"] = std::to_string(o->domain);
    } else if (const auto d = runtime::domain_from_environment()) {
      vars["domain"] = std::to_string(*d);
    }
    for (const auto& kv : o->sets) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw config::ConfigError("(command line)", "--set", "expected KEY=VALUE (or KEY:=VALUE), got '" + kv + "'");
      }
      // ROS 2's launch arguments are spelled KEY:=VALUE; accept that spelling too.
      const std::string key = kv.substr(0, eq > 0 && kv[eq - 1] == ':' ? eq - 1 : eq);
      if (key.empty()) throw config::ConfigError("(command line)", "--set", "no KEY in '" + kv + "'");
      if (key == "bin" || key == "launch_dir" || key == "domain" || key == "out") {
        throw config::ConfigError("(command line)", "--set " + key,
                                  "built in; use --domain / --out or leave it to the launcher");
      }
      vars[key] = kv.substr(eq + 1);
    }
    if (!o->out.empty()) {
      std::error_code ec;
      fs::create_directories(o->out, ec);
      if (ec) throw config::ConfigError("(command line)", "--out", o->out + ": " + ec.message());
      vars["out"] = fs::absolute(o->out).lexically_normal().string();
    }
    LaunchSpec spec = load_launch_file(o->file, vars);
    if (o->grace_s >= 0) spec.grace_period_s = o->grace_s;
    if (o->print_only) {
      for (const auto& p : spec.processes) {
        std::cout << p.name << ":";
        for (const auto& kv : p.env) std::cout << " " << kv.first << "=" << kv.second;
        std::cout << " " << p.executable;
        for (const auto& a : p.args) std::cout << " " << a;
        std::cout << (p.exit_ends_launch ? "    # its exit ends the launch" : "") << "\n";
      }
      *exit_code = 0;
      return;
    }
    LauncherOptions options;
    options.duration_s = o->duration_s;
    options.verbose = !o->quiet;
    *exit_code = run_launch(spec, options);
  });
}

}  // namespace

void register_dds_commands(CLI::App& app, int* exit_code) {
  register_launch_command(app, exit_code);
  register_topic_commands(app, exit_code);
}

}  // namespace skyarm::tools
