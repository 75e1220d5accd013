#pragma once
/// @file
/// The one way SkyArm reads a configuration file from disk (scenarios, component configs,
/// launch files, monitor and verify configs), so that every reader rejects the same bad input
/// with the same kind of message: ConfigError(path, "<file>", problem), which names the file.
///
/// Rejected, each with its own problem text:
/// - a path that does not exist, or is a directory, or is not a regular file;
/// - a file that cannot be read (permissions);
/// - an empty file, or one with nothing but blank lines and comments: a scenario or config
///   that says nothing is almost always a mistake (a wrong path, a failed copy), and taking
///   every default silently would run the paper's scenario in its place;
/// - a file whose last line does not end with a newline: that is what a file cut off mid-write
///   or mid-copy looks like (`head -c`, a full disk, an interrupted transfer), and YAML often
///   parses the remainder without complaint, losing the rest of the file or, worse, keeping a
///   cut number ("duration: 2" from "duration: 20"). Every file SkyArm writes ends with a
///   newline, as do POSIX text files; a complete file missing it gets a message saying how to
///   fix it;
/// - text that is not YAML (load_yaml_file): the message carries line and column.
///
/// Parsing text that did not come from a file (load_scenario_from_string, an MCAP attachment)
/// is not subject to the file rules.

#include <string>

#include <yaml-cpp/yaml.h>

#include "common/config/config_error.h"

namespace skyarm::config {

/// The whole text of `path`, after the checks above (everything but the YAML syntax). `what`
/// names the kind of file in messages ("scenario", "launch file"); it may be empty.
std::string read_config_text(const std::string& path, const std::string& what = "");

/// read_config_text, then YAML parsing. The result is never null (an empty document is
/// rejected as empty). Syntax errors are ConfigError(path, "<file>", "not valid YAML at line L,
/// column C: ...").
YAML::Node load_yaml_file(const std::string& path, const std::string& what = "");

/// Parses `text` as YAML; a syntax error is ConfigError(origin, "<file>", "not valid YAML at
/// line L, column C: ...").
YAML::Node parse_yaml_text(const std::string& text, const std::string& origin);

}  // namespace skyarm::config
