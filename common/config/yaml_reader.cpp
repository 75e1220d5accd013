#include "common/config/yaml_reader.h"

#include "common/config/config_file.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

namespace skyarm::config {

namespace {
std::string fmt(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::string join(const std::set<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}
}  // namespace

std::optional<double> parse_number(const std::string& text) {
  // YAML 1.2's spellings of infinity and NaN: numbers, refused later as not finite.
  static const char* const kInf[] = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
  static const char* const kNegInf[] = {"-.inf", "-.Inf", "-.INF"};
  static const char* const kNan[] = {".nan", ".NaN", ".NAN"};
  for (const char* s : kInf) {
    if (text == s) return std::numeric_limits<double>::infinity();
  }
  for (const char* s : kNegInf) {
    if (text == s) return -std::numeric_limits<double>::infinity();
  }
  for (const char* s : kNan) {
    if (text == s) return std::numeric_limits<double>::quiet_NaN();
  }
  // strtod also reads hexadecimal, "inf", "nan" and leading space: none is a YAML number.
  bool digit = false;
  for (char c : text) {
    const bool is_digit = c >= '0' && c <= '9';
    digit = digit || is_digit;
    if (!is_digit && c != '.' && c != 'e' && c != 'E' && c != '+' && c != '-') return std::nullopt;
  }
  if (!digit) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return std::nullopt;
  return v;  // out of range: +-inf, refused as not finite
}

std::optional<long long> parse_integer(const std::string& text) {
  std::size_t i = (!text.empty() && (text[0] == '+' || text[0] == '-')) ? 1 : 0;
  if (i == text.size()) return std::nullopt;
  for (std::size_t k = i; k < text.size(); ++k) {
    if (text[k] < '0' || text[k] > '9') return std::nullopt;
  }
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);  // base 10: "010" is ten, not eight
  if (errno == ERANGE || end != text.c_str() + text.size()) return std::nullopt;
  return v;
}

std::optional<std::uint64_t> parse_unsigned(const std::string& text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (errno == ERANGE || end != text.c_str() + text.size()) return std::nullopt;
  return static_cast<std::uint64_t>(v);
}

std::string shortest_number(double value) {
  char buf[40];
  if (value == std::floor(value) && std::abs(value) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", value);
    return buf;
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

std::optional<bool> parse_boolean(const std::string& text) {
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  return std::nullopt;
}

std::string boolean_problem(const std::string& text) {
  return "expected true or false, got '" + text + "' (a boolean is true, True, TRUE, false, False or FALSE)";
}

std::string node_kind(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "null";
    case YAML::NodeType::Scalar: return "a scalar";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a map";
    default: return "undefined";
  }
}

namespace {

[[noreturn]] void fail_at(const std::string& file, const std::string& key, const std::string& problem) {
  throw ConfigError(file, key.empty() ? "(file)" : key, problem);
}

std::string child(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

/// Every key of `map` (at dotted `prefix`) is a plain name given once.
void check_keys(const std::string& file, const std::string& prefix, const YAML::Node& map) {
  std::set<std::string> seen;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) fail_at(file, prefix, "a key must be a plain name, got " + node_kind(kv.first));
    const std::string name = kv.first.Scalar();
    if (!seen.insert(name).second) fail_at(file, child(prefix, name), "duplicate key");
  }
}

/// The text of a plain scalar, for a number or a boolean; a quoted one is a string.
std::string unquoted(const std::string& file, const std::string& key, const YAML::Node& n,
                     const std::string& expected) {
  if (!n.IsScalar()) fail_at(file, key, "expected " + expected + ", got " + node_kind(n));
  // "!" is the tag of a quoted scalar: "0.5" in quotes is the string 0.5.
  if (n.Tag() == "!") fail_at(file, key, "expected " + expected + ", got the quoted string \"" + n.Scalar() + "\"");
  return n.Scalar();
}

double read_number(const std::string& file, const std::string& key, const YAML::Node& n,
                   const YamlReader::NumberRule& rule) {
  const std::string text = unquoted(file, key, n, "a number");
  const std::optional<double> v = parse_number(text);
  if (!v) fail_at(file, key, "expected a number, got '" + text + "'");
  if (!std::isfinite(*v)) fail_at(file, key, "= " + text + ": must be finite");
  if (rule) {
    const std::string broken = rule(*v);
    if (!broken.empty()) fail_at(file, key, "= " + fmt(*v) + ": " + broken);
  }
  return *v;
}

std::vector<double> read_numbers(const std::string& file, const std::string& key, const YAML::Node& n,
                                 std::size_t size, const YamlReader::NumberRule& rule) {
  if (!n.IsSequence()) fail_at(file, key, "expected a list of " + std::to_string(size) + " numbers, got " + node_kind(n));
  if (n.size() != size) {
    fail_at(file, key, "expected " + std::to_string(size) + " numbers, got " + std::to_string(n.size()));
  }
  std::vector<double> v(size);
  for (std::size_t i = 0; i < size; ++i) v[i] = read_number(file, key + "[" + std::to_string(i) + "]", n[i], rule);
  return v;
}

}  // namespace

YamlReader::YamlReader(const std::string& path, const std::string& what)
    : file_(path), consumed_(std::make_shared<std::set<std::string>>()) {
  // config_file.h: missing, directory, empty, cut-off and unparsable files are ConfigErrors
  // naming the file.
  node_ = config::load_yaml_file(path, what);
  if (!node_.IsMap()) throw ConfigError(path, "(file)", "the document must be a map of keys");
  check_keys(file_, prefix_, node_);
}

YamlReader::YamlReader(std::string origin, std::string prefix, YAML::Node map)
    : file_(std::move(origin)), prefix_(std::move(prefix)), node_(std::move(map)),
      consumed_(std::make_shared<std::set<std::string>>()) {
  if (!node_.IsMap()) fail_at(file_, prefix_, "expected a mapping, got " + node_kind(node_));
  check_keys(file_, prefix_, node_);
}

void YamlReader::fail(const std::string& key, const std::string& problem) const {
  fail_at(file_, path_of(key), problem);
}

bool YamlReader::has(const std::string& key) const { return static_cast<bool>(node_[key]); }

std::vector<std::string> YamlReader::keys() const {
  std::vector<std::string> names;
  for (const auto& kv : node_) names.push_back(kv.first.Scalar());
  return names;
}

YAML::Node YamlReader::get(const std::string& key) {
  consumed_->insert(key);
  return node_[key];
}

YAML::Node YamlReader::raw(const std::string& key) { return get(key); }

YamlReader YamlReader::section(const std::string& key) {
  YAML::Node n = get(key);
  if (!n || n.IsNull()) return YamlReader(file_, path_of(key), YAML::Node(YAML::NodeType::Map));
  if (!n.IsMap()) fail(key, "expected a mapping, got " + node_kind(n));
  return YamlReader(file_, path_of(key), n);
}

void YamlReader::number(const std::string& key, double* out, const NumberRule& rule) {
  YAML::Node n = get(key);
  if (!n) return;
  *out = read_number(file_, path_of(key), n, rule);
}

void YamlReader::integer(const std::string& key, long long* out, long long min, long long max) {
  YAML::Node n = get(key);
  if (!n) return;
  const std::string text = unquoted(file_, path_of(key), n, "an integer");
  const std::optional<long long> v = parse_integer(text);
  if (!v) fail(key, "expected an integer, got '" + text + "'");
  if (*v < min || *v > max) {
    fail(key, "= " + std::to_string(*v) + ": must be in [" + std::to_string(min) + ", " +
                  std::to_string(max) + "]");
  }
  *out = *v;
}

void YamlReader::integer(const std::string& key, int* out, int min, int max) {
  long long v = *out;
  integer(key, &v, min, max);
  *out = static_cast<int>(v);
}

void YamlReader::unsigned_integer(const std::string& key, std::uint64_t* out) {
  YAML::Node n = get(key);
  if (!n) return;
  const std::string text = unquoted(file_, path_of(key), n, "a whole number >= 0");
  const std::optional<std::uint64_t> v = parse_unsigned(text);
  if (!v) fail(key, "expected a whole number in [0, 2^64 - 1], got '" + text + "'");
  *out = *v;
}

void YamlReader::boolean(const std::string& key, bool* out) {
  YAML::Node n = get(key);
  if (!n) return;
  const std::string text = unquoted(file_, path_of(key), n, "true or false");
  const std::optional<bool> v = parse_boolean(text);
  if (!v) fail(key, boolean_problem(text));
  *out = *v;
}

void YamlReader::string(const std::string& key, std::string* out,
                        const std::vector<std::string>& choices) {
  YAML::Node n = get(key);
  if (!n) return;
  if (!n.IsScalar()) fail(key, "expected a string, got " + node_kind(n));
  const std::string v = n.Scalar();
  if (!choices.empty()) {
    bool ok = false;
    std::string list;
    for (const auto& c : choices) {
      ok = ok || c == v;
      list += (list.empty() ? "" : "|") + c;
    }
    if (!ok) fail(key, "= '" + v + "': must be one of " + list);
  }
  *out = v;
}

void YamlReader::vector(const std::string& key, std::vector<double>* out, std::size_t size,
                        const NumberRule& rule) {
  YAML::Node n = get(key);
  if (!n) return;
  *out = read_numbers(file_, path_of(key), n, size, rule);
}

void YamlReader::integers(const std::string& key, std::vector<int>* out, int min, int max) {
  YAML::Node n = get(key);
  if (!n) return;
  if (!n.IsSequence()) fail(key, "must be a list of whole numbers");
  std::vector<int> v;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    std::optional<long long> x;
    if (n[i].IsScalar() && n[i].Tag() != "!") x = parse_integer(n[i].Scalar());
    if (!x) fail(k, "must be a whole number");
    if (*x < min || *x > max) fail(k, "= " + std::to_string(*x) + ": must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    v.push_back(static_cast<int>(*x));
  }
  *out = std::move(v);
}

std::vector<YamlValue> YamlReader::list(const std::string& key, std::size_t size, const std::string& what) {
  YAML::Node n = get(key);
  if (!n) return {};
  const std::string sized = size > 0 ? std::to_string(size) + " " + what : what;
  if (!n.IsSequence()) fail(key, "expected a list of " + sized + ", got " + node_kind(n));
  if (size > 0 && n.size() != size) fail(key, "expected " + sized + ", got " + std::to_string(n.size()));
  std::vector<YamlValue> entries;
  entries.reserve(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    entries.emplace_back(file_, path_of(key) + "[" + std::to_string(i) + "]", n[i]);
  }
  return entries;
}

YamlValue::YamlValue(std::string file, std::string key, YAML::Node node)
    : file_(std::move(file)), key_(std::move(key)), node_(std::move(node)) {}

double YamlValue::number(const YamlReader::NumberRule& rule) const { return read_number(file_, key_, node_, rule); }

std::string YamlValue::kind() const { return node_kind(node_); }

std::string YamlValue::string() const {
  if (!node_.IsScalar()) fail("expected a string, got " + node_kind(node_));
  return node_.Scalar();
}

std::vector<double> YamlValue::numbers(std::size_t size, const YamlReader::NumberRule& rule) const {
  return read_numbers(file_, key_, node_, size, rule);
}

YamlReader YamlValue::map(const std::vector<std::string>& allowed) const {
  YamlReader r(file_, key_, node_);
  r.allow_only(allowed);
  return r;
}

void YamlValue::fail(const std::string& problem) const { fail_at(file_, key_, problem); }

const std::vector<std::string>& YamlReader::common_sections() {
  static const std::vector<std::string> sections{"scheduling"};
  return sections;
}

void YamlReader::allow_only(const std::vector<std::string>& keys) const {
  const std::set<std::string> allowed(keys.begin(), keys.end());
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (!allowed.count(key)) fail(key, "unknown key (allowed: " + join(allowed) + ")");
  }
}

void YamlReader::finish() const {
  const auto& common = common_sections();
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (consumed_->count(key)) continue;
    if (prefix_.empty() && std::find(common.begin(), common.end(), key) != common.end()) continue;
    fail(key, "unknown key");
  }
}

YamlReader::NumberRule YamlReader::positive() {
  return [](double v) { return v > 0 ? std::string() : std::string("must be > 0"); };
}
YamlReader::NumberRule YamlReader::non_negative() {
  return [](double v) { return v >= 0 ? std::string() : std::string("must be >= 0"); };
}
YamlReader::NumberRule YamlReader::at_least(double min) {
  return [min](double v) { return v >= min ? std::string() : "must be >= " + fmt(min); };
}
YamlReader::NumberRule YamlReader::in_range(double min, double max) {
  return [min, max](double v) {
    return (v >= min && v <= max) ? std::string()
                                  : "must be in [" + fmt(min) + ", " + fmt(max) + "]";
  };
}

}  // namespace skyarm::config
