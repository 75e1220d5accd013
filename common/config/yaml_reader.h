#pragma once
/// @file
/// Strict YAML reading for every configuration file SkyArm reads (scenarios, component configs,
/// the monitor's config, launch files, verify configs): every key must be known, every value
/// typed and checked, and every problem throws config::ConfigError(file, key, problem) (exit
/// code 2).
///
///     YamlReader r(path);                 // throws ConfigError if unreadable / not a map
///     auto plant = r.section("plant");    // optional section (absent = defaults)
///     plant.number("period", &cfg.period, YamlReader::positive());
///     plant.finish();                     // unknown keys in "plant" -> ConfigError
///     r.finish();
///
/// Keys are reported with their full dotted path ("plant.stale.hold_after", "reference[3].terms[0]").
/// A quoted value is a string: `period: "0.001"` is not a number. A key given twice in one map is
/// an error, wherever the map is.
///
/// Lists whose entries are more than numbers (a list of maps, or of "a number or a map") are read
/// entry by entry through list(), each entry a YamlValue under its own key:
///
///     for (const YamlValue& c : r.list("reference", 8, "coordinates")) {
///       if (c.is_scalar()) { x = c.number(); continue; }
///       YamlReader m = c.map({"constant", "terms"});
///       ...
///     }
///
/// The value rules are also free functions (parse_number, ...), for readers whose values are not
/// YAML scalars as written (a launch file substitutes `${var}` into its strings first).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "common/config/config_error.h"

namespace skyarm::config {

class YamlValue;

class YamlReader {
 public:
  /// A rule on a number: returns an empty string if fine, else the rule it broke ("must be > 0").
  using NumberRule = std::function<std::string(double)>;

  /// Loads `path` through config::load_yaml_file (a missing, directory, empty or cut-off file is
  /// a ConfigError naming it, `what` the kind of file); the document must be a map.
  explicit YamlReader(const std::string& path, const std::string& what = "configuration file");

  /// A reader over an already parsed map (text that is not a file of its own, or a file its
  /// caller had to read itself): `origin` names it in errors, `prefix` is the dotted key of `map`
  /// ("" for a document's root). `map` not a map: ConfigError(origin, prefix, ...).
  YamlReader(std::string origin, std::string prefix, YAML::Node map);

  /// Optional sub-map. Absent or empty (`plant:` alone): a reader over an empty map. Present but
  /// not a map: ConfigError.
  YamlReader section(const std::string& key);

  /// Each reads `key` if present (leaving `*out` at its default otherwise), checks type and rule.
  void number(const std::string& key, double* out, const NumberRule& rule = {});
  void integer(const std::string& key, long long* out, long long min, long long max);
  void integer(const std::string& key, int* out, int min, int max);
  /// A whole number in [0, 2^64 - 1] (a seed).
  void unsigned_integer(const std::string& key, std::uint64_t* out);
  void boolean(const std::string& key, bool* out);
  /// Any scalar, as written (a number is taken as its text).
  void string(const std::string& key, std::string* out,
              const std::vector<std::string>& choices = {});
  /// A list of numbers of exactly `size` entries.
  void vector(const std::string& key, std::vector<double>* out, std::size_t size,
              const NumberRule& rule = {});

  /// A list of whole numbers in [min, max], of any length.
  void integers(const std::string& key, std::vector<int>* out, int min, int max);

  /// The entries of the list at `key`, each read under "key[i]"; absent: none. `size` > 0: exactly
  /// that many entries. `what` names the entries in messages ("coordinates (x y z ...)").
  std::vector<YamlValue> list(const std::string& key, std::size_t size = 0, const std::string& what = "entries");

  /// The node of `key` as it is (undefined when absent), for what the accessors do not decide
  /// (a value that may be a word or a list: `actuator_limit: none`); `key` counts as consumed.
  YAML::Node raw(const std::string& key);

  bool has(const std::string& key) const;
  /// The keys of this map, in file order: for a map of free names (a sweep's dimensions).
  std::vector<std::string> keys() const;

  /// Throws ConfigError for the first key of this map not in `keys`, before anything is read:
  /// for a reader whose later errors would otherwise hide a misspelt key.
  void allow_only(const std::vector<std::string>& keys) const;

  /// Throws ConfigError for the first key of this map that no accessor consumed. At the root,
  /// the sections in common_sections() count as consumed: the common code reads them.
  void finish() const;

  /// Root-level sections every component config may have, read by runtime::run_component
  /// (common/runtime/scheduling.h: "scheduling"), not by the component's own reader.
  static const std::vector<std::string>& common_sections();

  const std::string& file() const { return file_; }
  std::string path_of(const std::string& key) const {
    return prefix_.empty() ? key : key.empty() ? prefix_ : prefix_ + "." + key;
  }

  /// ConfigError(file, the dotted path of `key`, problem): for rules the accessors do not state
  /// (a required key, a rule between two keys).
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

  /// Rules.
  static NumberRule positive();
  static NumberRule non_negative();
  static NumberRule at_least(double min);
  static NumberRule in_range(double min, double max);  ///< inclusive

 private:
  YAML::Node get(const std::string& key);

  std::string file_;
  std::string prefix_;
  YAML::Node node_;
  std::shared_ptr<std::set<std::string>> consumed_;
};

/// One entry of a list (YamlReader::list), read under its own dotted key ("reference[3]"): a
/// number, a list of numbers or a map, by the same rules as a key of a map.
class YamlValue {
 public:
  YamlValue(std::string file, std::string key, YAML::Node node);

  const std::string& key() const { return key_; }
  /// A plain or quoted scalar (a number is a plain one).
  bool is_scalar() const { return node_.IsScalar(); }
  bool is_map() const { return node_.IsMap(); }
  /// "null", "a scalar", "a list", "a map" (node_kind).
  std::string kind() const;

  double number(const YamlReader::NumberRule& rule = {}) const;
  /// A scalar, as written.
  std::string string() const;
  /// This entry as a list of exactly `size` numbers.
  std::vector<double> numbers(std::size_t size, const YamlReader::NumberRule& rule = {}) const;
  /// This entry as a map whose keys are all in `allowed`.
  YamlReader map(const std::vector<std::string>& allowed) const;

  [[noreturn]] void fail(const std::string& problem) const;

 private:
  std::string file_;
  std::string key_;
  YAML::Node node_;
};

/// The value rules, shared by every reader.

/// A decimal number, the whole text ("0.5", "-3", "1e-3"; YAML's ".inf", ".nan" and their
/// spellings, which the readers then reject as not finite). No hexadecimal, no C "inf"/"nan",
/// no surrounding space. nullopt otherwise.
std::optional<double> parse_number(const std::string& text);

/// A decimal whole number in the range of long long, the whole text ("42", "-1", "+7"); no
/// leading-zero octal or hexadecimal. nullopt otherwise.
std::optional<long long> parse_integer(const std::string& text);

/// A decimal whole number in [0, 2^64 - 1], the whole text, no sign. nullopt otherwise.
std::optional<std::uint64_t> parse_unsigned(const std::string& text);

/// The shortest decimal text that parses back to exactly `value` ("9.81", not
/// "9.8100000000000005"; "20", not "2e+01"): how SkyArm writes a number it will read again.
std::string shortest_number(double value);

/// The one boolean rule of every configuration file, launch file and latency-injection spec
/// (docs/architecture.md, "Configuration and deployment"): YAML 1.2's core schema, `true`,
/// `True`, `TRUE` and `false`, `False`, `FALSE`, the whole text. Nothing else: not YAML 1.1's
/// yes/no, on/off, y/n (a country code `NO` or an answer `n` that turns into false), not 1/0.
/// nullopt otherwise.
std::optional<bool> parse_boolean(const std::string& text);

/// The problem text for `text` refused by parse_boolean: "expected true or false, got 'yes'
/// (...)", naming the accepted spellings.
std::string boolean_problem(const std::string& text);

/// "null", "a scalar", "a list", "a map": what a node is, for messages.
std::string node_kind(const YAML::Node& node);

}  // namespace skyarm::config
