#pragma once
/// @file
/// Strict YAML reading for component configs: every key must be known, every value typed and
/// checked, and every problem throws config::ConfigError(file, key, problem) (exit code 2).
///
///     YamlReader r(path);                 // throws ConfigError if unreadable / not a map
///     auto plant = r.section("plant");    // optional section (absent = defaults)
///     plant.number("period", &cfg.period, YamlReader::positive());
///     plant.finish();                     // unknown keys in "plant" -> ConfigError
///     r.finish();
///
/// Keys are reported with their full dotted path ("plant.stale.hold_after").

#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "common/config/config_error.h"

namespace skyarm::runtime {

class YamlReader {
 public:
  /// A rule on a number: returns an empty string if fine, else the rule it broke ("must be > 0").
  using NumberRule = std::function<std::string(double)>;

  /// Loads `path` through config::load_yaml_file (a missing, directory, empty or cut-off file is
  /// a ConfigError naming it); the document must be a map.
  explicit YamlReader(const std::string& path);

  /// Optional sub-map. Absent: a reader over an empty map. Present but not a map: ConfigError.
  YamlReader section(const std::string& key);

  /// Each reads `key` if present (leaving `*out` at its default otherwise), checks type and rule.
  void number(const std::string& key, double* out, const NumberRule& rule = {});
  void integer(const std::string& key, long long* out, long long min, long long max);
  void integer(const std::string& key, int* out, int min, int max);
  void boolean(const std::string& key, bool* out);
  void string(const std::string& key, std::string* out,
              const std::vector<std::string>& choices = {});
  /// A list of numbers of exactly `size` entries.
  void vector(const std::string& key, std::vector<double>* out, std::size_t size,
              const NumberRule& rule = {});

  /// A list of whole numbers in [min, max], of any length.
  void integers(const std::string& key, std::vector<int>* out, int min, int max);

  bool has(const std::string& key) const;

  /// Throws ConfigError for the first key of this map that no accessor consumed. At the root,
  /// the sections in common_sections() count as consumed: the common code reads them.
  void finish() const;

  /// Root-level sections every component config may have, read by runtime::run_component
  /// (scheduling.h: "scheduling"), not by the component's own reader.
  static const std::vector<std::string>& common_sections();

  const std::string& file() const { return file_; }
  std::string path_of(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

  /// Rules.
  static NumberRule positive();
  static NumberRule non_negative();
  static NumberRule at_least(double min);
  static NumberRule in_range(double min, double max);  ///< inclusive

 private:
  YamlReader(std::string file, std::string prefix, YAML::Node node);
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;
  YAML::Node get(const std::string& key);

  std::string file_;
  std::string prefix_;
  YAML::Node node_;
  std::shared_ptr<std::set<std::string>> consumed_;
};

}  // namespace skyarm::runtime
