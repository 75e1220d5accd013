#include "common/runtime/yaml_config.h"

#include "common/config/config_file.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace skyarm::runtime {

using config::ConfigError;

namespace {
std::string fmt(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}
}  // namespace

YamlReader::YamlReader(const std::string& path) : file_(path), consumed_(std::make_shared<std::set<std::string>>()) {
  // config_file.h: missing, directory, empty, cut-off and unparsable files are ConfigErrors
  // naming the file.
  node_ = config::load_yaml_file(path, "configuration file");
  if (!node_.IsMap()) throw ConfigError(path, "(file)", "the document must be a map of keys");
}

YamlReader::YamlReader(std::string file, std::string prefix, YAML::Node node)
    : file_(std::move(file)), prefix_(std::move(prefix)), node_(std::move(node)),
      consumed_(std::make_shared<std::set<std::string>>()) {}

void YamlReader::fail(const std::string& key, const std::string& problem) const {
  throw ConfigError(file_, path_of(key), problem);
}

bool YamlReader::has(const std::string& key) const { return static_cast<bool>(node_[key]); }

YAML::Node YamlReader::get(const std::string& key) {
  consumed_->insert(key);
  return node_[key];
}

YamlReader YamlReader::section(const std::string& key) {
  YAML::Node n = get(key);
  if (!n) return YamlReader(file_, path_of(key), YAML::Node(YAML::NodeType::Map));
  if (!n.IsMap()) fail(key, "must be a map of keys");
  return YamlReader(file_, path_of(key), n);
}

void YamlReader::number(const std::string& key, double* out, const NumberRule& rule) {
  YAML::Node n = get(key);
  if (!n) return;
  double v = 0.0;
  if (!n.IsScalar()) fail(key, "must be a number");
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(key, "'" + n.Scalar() + "' is not a number");
  }
  if (!std::isfinite(v)) fail(key, "= " + n.Scalar() + ": must be finite");
  if (rule) {
    const std::string broken = rule(v);
    if (!broken.empty()) fail(key, "= " + fmt(v) + ": " + broken);
  }
  *out = v;
}

void YamlReader::integer(const std::string& key, long long* out, long long min, long long max) {
  YAML::Node n = get(key);
  if (!n) return;
  if (!n.IsScalar()) fail(key, "must be an integer");
  long long v = 0;
  try {
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    fail(key, "'" + n.Scalar() + "' is not an integer");
  }
  if (v < min || v > max) {
    fail(key, "= " + std::to_string(v) + ": must be in [" + std::to_string(min) + ", " +
                  std::to_string(max) + "]");
  }
  *out = v;
}

void YamlReader::integer(const std::string& key, int* out, int min, int max) {
  long long v = *out;
  integer(key, &v, min, max);
  *out = static_cast<int>(v);
}

void YamlReader::boolean(const std::string& key, bool* out) {
  YAML::Node n = get(key);
  if (!n) return;
  if (!n.IsScalar()) fail(key, "must be true or false");
  try {
    *out = n.as<bool>();
  } catch (const YAML::Exception&) {
    fail(key, "'" + n.Scalar() + "' is not a boolean (true/false)");
  }
}

void YamlReader::string(const std::string& key, std::string* out,
                        const std::vector<std::string>& choices) {
  YAML::Node n = get(key);
  if (!n) return;
  if (!n.IsScalar()) fail(key, "must be a string");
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
  for (std::size_t i = 0; i < size; ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    if (!n[i].IsScalar()) fail(k, "must be a number");
    try {
      v[i] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      fail(k, "'" + n[i].Scalar() + "' is not a number");
    }
    if (!std::isfinite(v[i])) fail(k, "= " + n[i].Scalar() + ": must be finite");
    if (rule) {
      const std::string broken = rule(v[i]);
      if (!broken.empty()) fail(k, "= " + fmt(v[i]) + ": " + broken);
    }
  }
  *out = std::move(v);
}

void YamlReader::integers(const std::string& key, std::vector<int>* out, int min, int max) {
  YAML::Node n = get(key);
  if (!n) return;
  if (!n.IsSequence()) fail(key, "must be a list of whole numbers");
  std::vector<int> v;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    long long x = 0;
    bool ok = n[i].IsScalar();
    if (ok) {
      try {
        x = n[i].as<long long>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
    }
    if (!ok) fail(k, "must be a whole number");
    if (x < min || x > max) fail(k, "= " + std::to_string(x) + ": must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    v.push_back(static_cast<int>(x));
  }
  *out = std::move(v);
}

const std::vector<std::string>& YamlReader::common_sections() {
  static const std::vector<std::string> sections{"scheduling"};
  return sections;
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

}  // namespace skyarm::runtime
