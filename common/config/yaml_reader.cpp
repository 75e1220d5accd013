#include "common/config/yaml_reader.h"

#include "common/config/config_file.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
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

YamlReader::YamlReader(const std::string& path, const std::string& what)
    : file_(path), consumed_(std::make_shared<std::set<std::string>>()) {
  // config_file.h: missing, directory, empty, cut-off and unparsable files are ConfigErrors
  // naming the file.
  node_ = config::load_yaml_file(path, what);
  if (!node_.IsMap()) throw ConfigError(path, "(file)", "the document must be a map of keys");
}

YamlReader::YamlReader(std::string origin, std::string prefix, YAML::Node map)
    : file_(std::move(origin)), prefix_(std::move(prefix)), node_(std::move(map)),
      consumed_(std::make_shared<std::set<std::string>>()) {
  if (!node_.IsMap()) {
    throw ConfigError(file_, prefix_.empty() ? "(file)" : prefix_, "expected a mapping, got " + node_kind(node_));
  }
}

void YamlReader::fail(const std::string& key, const std::string& problem) const {
  throw ConfigError(file_, path_of(key), problem);
}

bool YamlReader::has(const std::string& key) const { return static_cast<bool>(node_[key]); }

YAML::Node YamlReader::get(const std::string& key) {
  consumed_->insert(key);
  return node_[key];
}

YAML::Node YamlReader::raw(const std::string& key) { return get(key); }

std::string YamlReader::unquoted(const std::string& key, const YAML::Node& n,
                                 const std::string& expected) const {
  if (!n.IsScalar()) fail(key, "expected " + expected + ", got " + node_kind(n));
  // "!" is the tag of a quoted scalar: "0.5" in quotes is the string 0.5.
  if (n.Tag() == "!") fail(key, "expected " + expected + ", got the quoted string \"" + n.Scalar() + "\"");
  return n.Scalar();
}

YamlReader YamlReader::section(const std::string& key) {
  YAML::Node n = get(key);
  if (!n || n.IsNull()) return YamlReader(file_, path_of(key), YAML::Node(YAML::NodeType::Map));
  if (!n.IsMap()) fail(key, "expected a mapping, got " + node_kind(n));
  return YamlReader(file_, path_of(key), n);
}

double YamlReader::checked_number(const std::string& key, const YAML::Node& n, const NumberRule& rule) const {
  const std::string text = unquoted(key, n, "a number");
  const std::optional<double> v = parse_number(text);
  if (!v) fail(key, "'" + text + "' is not a number");
  if (!std::isfinite(*v)) fail(key, "= " + text + ": must be finite");
  if (rule) {
    const std::string broken = rule(*v);
    if (!broken.empty()) fail(key, "= " + fmt(*v) + ": " + broken);
  }
  return *v;
}

void YamlReader::number(const std::string& key, double* out, const NumberRule& rule) {
  YAML::Node n = get(key);
  if (!n) return;
  *out = checked_number(key, n, rule);
}

void YamlReader::integer(const std::string& key, long long* out, long long min, long long max) {
  YAML::Node n = get(key);
  if (!n) return;
  const std::string text = unquoted(key, n, "an integer");
  const std::optional<long long> v = parse_integer(text);
  if (!v) fail(key, "'" + text + "' is not an integer");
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

void YamlReader::boolean(const std::string& key, bool* out) {
  YAML::Node n = get(key);
  if (!n) return;
  const std::string text = unquoted(key, n, "true or false");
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
  if (!n.IsSequence()) fail(key, "must be a list of " + std::to_string(size) + " numbers");
  if (n.size() != size) {
    fail(key, "has " + std::to_string(n.size()) + " entries: must have " + std::to_string(size));
  }
  std::vector<double> v(size);
  for (std::size_t i = 0; i < size; ++i) v[i] = checked_number(key + "[" + std::to_string(i) + "]", n[i], rule);
  *out = std::move(v);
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

const std::vector<std::string>& YamlReader::common_sections() {
  static const std::vector<std::string> sections{"scheduling"};
  return sections;
}

void YamlReader::allow_only(const std::vector<std::string>& keys) const {
  const std::set<std::string> allowed(keys.begin(), keys.end());
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (!allowed.count(key)) fail(key, "unknown key (allowed: " + join(allowed) + ")");
  }
}

void YamlReader::finish() const {
  const auto& common = common_sections();
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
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
