#include "common/config/config_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

namespace skyarm::config {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, const std::string& problem) {
  throw ConfigError(path, "<file>", (what.empty() ? std::string() : what + " ") + problem);
}

/// True when every line of `text` is blank or a YAML comment (# ...): no document at all.
bool only_blank_or_comments(const std::string& text) {
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos && line[first] != '#') return false;
  }
  return true;
}

}  // namespace

std::string read_config_text(const std::string& path, const std::string& what) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    fail(path, what, "does not exist" + (ec && ec != std::errc::no_such_file_or_directory
                                              ? " (" + ec.message() + ")"
                                              : std::string()));
  }
  if (fs::is_directory(status)) fail(path, what, "is a directory, not a file");
  if (!fs::is_regular_file(status)) fail(path, what, "is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, what, std::string("cannot be opened: ") + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(path, what, "read error");
  if (text.empty()) fail(path, what, "is empty (0 bytes)");
  if (only_blank_or_comments(text)) fail(path, what, "is empty (only blank lines and comments)");
  if (text.back() != '\n') {
    const auto start = text.find_last_of('\n');
    const std::string last = text.substr(start == std::string::npos ? 0 : start + 1);
    fail(path, what,
         "ends in the middle of a line (\"" + (last.size() > 40 ? last.substr(last.size() - 40) : last) +
             "\" has no newline): the file looks cut off; if it is complete, end it with a newline");
  }
  return text;
}

YAML::Node parse_yaml_text(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin, "<file>",
                      "not valid YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
                          std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

YAML::Node load_yaml_file(const std::string& path, const std::string& what) {
  const YAML::Node root = parse_yaml_text(read_config_text(path, what), path);
  // Comment-only text is caught above; a document of only "---" or "~" is null here.
  if (!root || root.IsNull()) fail(path, what, "is empty (no YAML content)");
  return root;
}

}  // namespace skyarm::config
