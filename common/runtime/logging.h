#pragma once
/// @file
/// spdlog set-up shared by every component: one logger named after the component, to stderr,
/// pattern `[HH:MM:SS.mmm] [component] [level] message`.

#include <string>

#include <spdlog/spdlog.h>

namespace skyarm::runtime {

/// Log level names accepted by --log-level.
inline constexpr const char* kLogLevels = "trace|debug|info|warn|error|critical|off";

/// Parses a level name; throws std::invalid_argument naming the value and the choices.
spdlog::level::level_enum parse_log_level(const std::string& name);

/// Makes a stderr logger named `component` the default logger, at `level`.
void init_logging(const std::string& component, const std::string& level);

}  // namespace skyarm::runtime
