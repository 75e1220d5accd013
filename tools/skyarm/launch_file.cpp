/// @file
/// Launch-file loading and validation (format in launch_file.h).

#include "tools/skyarm/launch_file.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "common/config/config_error.h"
#include "common/config/config_file.h"
#include "common/config/yaml_reader.h"

namespace skyarm::tools {
namespace {

using config::ConfigError;
using config::node_kind;
using config::YamlReader;
namespace fs = std::filesystem;

bool is_executable_file(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec) && ::access(path.c_str(), X_OK) == 0;
}

/// Resolves an executable per launch_file.h; empty string when not found.
std::string resolve_executable(const std::string& exe, const std::string& bin_dir) {
  if (exe.find('/') != std::string::npos) {
    return is_executable_file(exe) ? exe : std::string{};
  }
  if (!bin_dir.empty() && is_executable_file(fs::path(bin_dir) / exe)) {
    return (fs::path(bin_dir) / exe).string();
  }
  const char* path_env = std::getenv("PATH");
  std::stringstream path_list(path_env != nullptr ? path_env : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(path_list, dir, ':')) {
    if (dir.empty()) continue;
    if (is_executable_file(fs::path(dir) / exe)) return (fs::path(dir) / exe).string();
  }
  return {};
}

std::string scalar(const YAML::Node& node, const std::string& file, const std::string& key) {
  if (!node.IsScalar()) {
    throw ConfigError(file, key, "expected a string or number, got " + node_kind(node));
  }
  return node.Scalar();
}

/// grace_period, start_delay, stop_grace, others_exit_within: seconds >= 0.
YamlReader::NumberRule seconds() {
  return [](double v) { return v >= 0.0 ? std::string() : std::string("must be >= 0 s"); };
}

bool valid_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

std::string substitute_variables(const std::string& text, const LaunchVariables& vars,
                                 const std::string& file, const std::string& key) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c != '$') {
      out += c;
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '$') {
      out += '$';
      ++i;
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '{') {
      const std::size_t close = text.find('}', i + 2);
      if (close == std::string::npos) {
        throw ConfigError(file, key, "unterminated '${' in '" + text + "'");
      }
      const std::string name = text.substr(i + 2, close - i - 2);
      const auto it = vars.find(name);
      if (it == vars.end()) {
        std::string known;
        for (const auto& kv : vars) known += (known.empty() ? "" : ", ") + kv.first;
        std::string hint;
        if (name == "out") hint = "; pass --out DIR";
        throw ConfigError(file, key,
                          "undefined variable ${" + name + "} (defined: " + known + ")" + hint);
      }
      out += it->second;
      i = close;
      continue;
    }
    out += c;  // a lone '$' is literal
  }
  return out;
}

namespace {

/// Options of every component (common/runtime/app.cpp) whose value is a file the process reads
/// as it starts. A launch file copied elsewhere resolves `${launch_dir}/../config` to a
/// directory that is not there: checked here, so `skyarm launch FILE --print` and the start
/// itself fail before any process runs, naming the path, instead of each process failing later.
constexpr const char* kInputFileOptions[] = {"--scenario", "--profiles", "--config"};

void check_input_files(const LaunchProcess& process, const std::string& file, const std::string& where,
                       const std::string& launch_dir) {
  for (std::size_t a = 0; a < process.args.size(); ++a) {
    const std::string& arg = process.args[a];
    for (const char* option : kInputFileOptions) {
      const std::string opt(option);
      std::string value;
      std::size_t value_index = a;
      if (arg == opt && a + 1 < process.args.size()) {
        value = process.args[a + 1];
        value_index = a + 1;
      } else if (arg.rfind(opt + "=", 0) == 0) {
        value = arg.substr(opt.size() + 1);
      } else {
        continue;
      }
      std::error_code ec;
      if (fs::is_regular_file(value, ec)) continue;
      const std::string problem = !fs::exists(value, ec)       ? "does not exist"
                                  : fs::is_directory(value, ec) ? "is a directory, not a file"
                                                                : "is not a regular file";
      throw ConfigError(file, where + ".args[" + std::to_string(value_index) + "]",
                        opt + " " + value + ": " + problem + " (${launch_dir} is " + launch_dir +
                            "; a launch file used from another directory needs --set for the "
                            "variables that point outside it)");
    }
  }
}

}  // namespace

LaunchSpec load_launch_file(const std::string& path, const LaunchVariables& command_line_vars) {
  // config_file.h: a missing, directory, empty or cut-off file, or bad YAML, names the file.
  const std::string text = config::read_config_text(path, "launch file");
  const YAML::Node root = config::parse_yaml_text(text, path);
  if (!root.IsMap()) {
    throw ConfigError(path, "(root)", "expected a map with a 'processes' list, got " +
                                          node_kind(root));
  }
  YamlReader r(path, "", root);
  r.allow_only({"name", "description", "grace_period", "vars", "processes"});

  LaunchSpec spec;
  spec.file = path;
  spec.name = fs::path(path).stem().string();
  r.string("name", &spec.name);
  std::string description;
  r.string("description", &description);
  r.number("grace_period", &spec.grace_period_s, seconds());

  // Variables: built-ins, then command-line values, then the file's defaults in order.
  LaunchVariables vars;
  vars["domain"] = "0";
  vars["launch_dir"] = fs::absolute(path).parent_path().lexically_normal().string();
  for (const auto& kv : command_line_vars) vars[kv.first] = kv.second;
  if (r.has("vars") && !r.raw("vars").IsMap() && !r.raw("vars").IsNull()) {
    r.fail("vars", "expected a map of name: value, got " + node_kind(r.raw("vars")));
  }
  YamlReader file_vars = r.section("vars");
  for (const std::string& name : file_vars.keys()) {
    const std::string key = "vars." + name;
    if (!valid_name(name)) throw ConfigError(path, key, "invalid variable name");
    if (name == "bin" || name == "launch_dir") {
      throw ConfigError(path, key, "'" + name + "' is built in and cannot be redefined");
    }
    const std::string raw = scalar(file_vars.raw(name), path, key);
    if (command_line_vars.count(name) != 0) continue;  // the command line wins
    vars[name] = substitute_variables(raw, vars, path, key);
  }
  // A value given for a variable the file neither declares nor uses would be silently unused
  // (a typo).
  for (const auto& kv : command_line_vars) {
    const std::string& name = kv.first;
    if (name == "bin" || name == "launch_dir" || name == "domain" || name == "out") continue;
    if (file_vars.has(name) || text.find("${" + name + "}") != std::string::npos) continue;
    std::string declared;
    for (const std::string& d : file_vars.keys()) declared += (declared.empty() ? "" : ", ") + d;
    throw ConfigError("(command line)", "--set " + name,
                      "the launch file " + path + " neither declares nor uses a variable '" + name + "' (its variables: " +
                          (declared.empty() ? "none" : declared) + ")");
  }

  if (!r.has("processes")) throw ConfigError(path, "processes", "missing (a list of processes to start)");
  if (!r.raw("processes").IsSequence() || r.raw("processes").size() == 0) {
    throw ConfigError(path, "processes", "expected a non-empty list, got " + node_kind(r.raw("processes")));
  }
  const std::string bin_dir = vars.count("bin") != 0 ? vars.at("bin") : std::string{};
  std::set<std::string> names;
  for (const config::YamlValue& entry : r.list("processes")) {
    const std::string& where = entry.key();
    if (!entry.is_map()) entry.fail("expected a map, got " + entry.kind());
    YamlReader p = entry.map({"name", "executable", "args", "env", "exit_ends_launch", "start_delay", "enabled",
                              "stop_grace", "others_exit_within"});
    LaunchProcess process;
    if (!p.has("name")) throw ConfigError(path, where + ".name", "missing");
    p.string("name", &process.name);
    if (!valid_name(process.name)) {
      throw ConfigError(path, where + ".name",
                        "'" + process.name + "' must be 1-64 characters of [A-Za-z0-9_.-]");
    }
    if (!names.insert(process.name).second) {
      throw ConfigError(path, where + ".name", "duplicate process name '" + process.name + "'");
    }
    if (p.has("enabled")) {
      // An optional process: `enabled: "${bridge}"` with `--set bridge=true` starts it. The value
      // is text after substitution, so it takes config::parse_boolean's spellings whether it was
      // written in the file or came from the command line.
      const std::string key = where + ".enabled";
      std::string enabled;
      p.string("enabled", &enabled);
      const std::string text = substitute_variables(enabled, vars, path, key);
      const std::optional<bool> on = config::parse_boolean(text);
      if (!on) throw ConfigError(path, key, config::boolean_problem(text));
      if (!*on) continue;
    }
    if (!p.has("executable")) throw ConfigError(path, where + ".executable", "missing");
    std::string executable;
    p.string("executable", &executable);
    const std::string exe = substitute_variables(executable, vars, path, where + ".executable");
    process.executable = resolve_executable(exe, bin_dir);
    if (process.executable.empty()) {
      throw ConfigError(path, where + ".executable",
                        "'" + exe + "' is not an executable file" +
                            (exe.find('/') == std::string::npos
                                 ? " in " + (bin_dir.empty() ? std::string("(no bin dir)") : bin_dir) +
                                       " or PATH"
                                 : std::string{}));
    }
    for (const config::YamlValue& arg : p.list("args", 0, "arguments")) {
      process.args.push_back(substitute_variables(arg.string(), vars, path, arg.key()));
    }
    if (p.has("env") && !p.raw("env").IsMap() && !p.raw("env").IsNull()) {
      p.fail("env", "expected a map NAME: value, got " + node_kind(p.raw("env")));
    }
    YamlReader env = p.section("env");
    for (const std::string& name : env.keys()) {
      const std::string key = where + ".env." + name;
      if (name.empty() || name.find('=') != std::string::npos) {
        throw ConfigError(path, key, "invalid environment variable name");
      }
      process.env.emplace_back(name, substitute_variables(scalar(env.raw(name), path, key), vars, path, key));
    }
    check_input_files(process, path, where, vars.at("launch_dir"));
    p.boolean("exit_ends_launch", &process.exit_ends_launch);
    p.number("start_delay", &process.start_delay_s, seconds());
    p.number("stop_grace", &process.stop_grace_s, seconds());
    p.number("others_exit_within", &process.others_exit_within_s, seconds());
    spec.processes.push_back(std::move(process));
  }
  return spec;
}

}  // namespace skyarm::tools
