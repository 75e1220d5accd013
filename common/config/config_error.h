#pragma once
/// @file
/// The one error type for bad configuration: names the file, the key and the problem.
/// Tools map it to exit code 2.

#include <stdexcept>
#include <string>

namespace skyarm::config {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key, std::string problem)
      : std::runtime_error(file + ": " + key + ": " + problem),
        file_(std::move(file)),
        key_(std::move(key)),
        problem_(std::move(problem)) {}
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  std::string key_;
  std::string problem_;
};

}  // namespace skyarm::config
