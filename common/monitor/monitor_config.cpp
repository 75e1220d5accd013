// MonitorConfig::load: the `monitor` section of deploy/config/monitor.yaml, strictly (every key
// known, typed, in range; problems are config::ConfigError(file, dotted key, problem)). Other
// top-level sections (the process's `node` section) are left to their reader.
#include <cmath>
#include <cstdlib>
#include <set>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "common/config/config_error.h"
#include "common/config/config_file.h"
#include "common/monitor/monitor.h"

namespace skyarm::monitor {

namespace {

struct Section {
  std::string file;
  YAML::Node node;
  std::set<std::string> consumed;

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw config::ConfigError(file, "monitor." + key, problem);
  }

  YAML::Node get(const std::string& key) {
    consumed.insert(key);
    return node[key];
  }

  void number(const std::string& key, double* out, double min, bool strict_min) {
    const YAML::Node n = get(key);
    if (!n) return;
    if (!n.IsScalar() || n.Tag() == "!") fail(key, "expected a number");
    const std::string text = n.Scalar();
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(v)) fail(key, "expected a finite number, got '" + text + "'");
    if (strict_min ? !(v > min) : !(v >= min)) {
      fail(key, "value " + text + " must be " + (strict_min ? "> " : ">= ") + std::to_string(min));
    }
    *out = v;
  }

  void integer(const std::string& key, int* out, int min) {
    double v = *out;
    number(key, &v, min, false);
    if (v != std::floor(v)) fail(key, "expected an integer");
    *out = static_cast<int>(v);
  }

  void boolean(const std::string& key, bool* out) {
    const YAML::Node n = get(key);
    if (!n) return;
    if (!n.IsScalar()) fail(key, "expected true or false");
    const std::string t = n.Scalar();
    if (t == "true") {
      *out = true;
    } else if (t == "false") {
      *out = false;
    } else {
      fail(key, "expected true or false, got '" + t + "'");
    }
  }

  void finish() const {
    for (const auto& entry : node) {
      const std::string k = entry.first.Scalar();
      if (!consumed.count(k)) fail(k, "unknown key");
    }
  }
};

/// "state" or "skyarm/plant/state" -> the topic name.
std::string topic_of(const std::string& name) {
  static const std::pair<const char*, const char*> kShort[] = {
      {"state", kStateTopic},         {"truth", kTruthTopic},     {"estimate", kEstimateTopic},
      {"reference", kReferenceTopic}, {"command", kCommandTopic}};
  for (const auto& [s, t] : kShort) {
    if (name == s || name == t) return t;
  }
  return {};
}

}  // namespace

namespace {

/// The `monitor` mapping, strictly; `where` names the source in errors.
MonitorConfig parse_section(const YAML::Node& m, const std::string& where) {
  MonitorConfig c;
  if (!m || m.IsNull()) return c;
  if (!m.IsMap()) throw config::ConfigError(where, "monitor", "expected a mapping");
  Section s{where, m, {}};
  s.number("observer_band", &c.observer_band, 0.0, true);
  s.number("tracking_band", &c.tracking_band, 0.0, true);
  s.number("observer_operational_tolerance", &c.observer_operational_tolerance, 0.0, true);
  s.number("tracking_operational_tolerance", &c.tracking_operational_tolerance, 0.0, true);
  s.number("observer_persistence_s", &c.observer_persistence_s, 0.0, false);
  s.number("tracking_persistence_s", &c.tracking_persistence_s, 0.0, false);
  s.number("latency_budget_s", &c.latency_budget_s, 0.0, true);
  s.number("latency_quantile", &c.latency_quantile, 0.0, false);
  if (c.latency_quantile > 1.0) s.fail("latency_quantile", "must be in [0, 1]");
  s.number("window_s", &c.window_s, 0.0, true);
  s.integer("window_misses", &c.window_misses, 1);
  s.number("start_timeout_s", &c.start_timeout_s, 0.0, true);
  s.number("deadline_period_s", &c.deadline_period_s, 0.0, true);
  s.number("clear_after_s", &c.clear_after_s, 0.0, false);
  s.boolean("check_deadlines", &c.check_deadlines);
  s.number("max_reference_gap_s", &c.max_reference_gap_s, 0.0, true);
  s.number("max_rate_dt_s", &c.max_rate_dt_s, 0.0, true);
  if (const YAML::Node r = s.get("required_topics")) {
    if (!r.IsSequence()) s.fail("required_topics", "expected a list of topics (state, truth, estimate, reference, command)");
    c.required_topics.clear();
    for (std::size_t i = 0; i < r.size(); ++i) {
      const std::string key = "required_topics[" + std::to_string(i) + "]";
      if (!r[i].IsScalar()) s.fail(key, "expected a topic name");
      const std::string t = topic_of(r[i].Scalar());
      if (t.empty()) {
        s.fail(key, "'" + r[i].Scalar() + "' is not one of state, truth, estimate, reference, command");
      }
      c.required_topics.push_back(t);
    }
  }
  s.finish();
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(where, "monitor", e.what());
  }
  return c;
}

}  // namespace

MonitorConfig MonitorConfig::load(const std::string& path) {
  // config_file.h: missing, directory, empty, cut-off and unparsable files name the file.
  const YAML::Node root = config::load_yaml_file(path, "monitor configuration");
  if (!root.IsMap()) throw config::ConfigError(path, "<document>", "expected a mapping");
  return parse_section(root["monitor"], path);
}

nlohmann::json MonitorConfig::to_json() const {
  return nlohmann::json{{"observer_band", observer_band},
                        {"tracking_band", tracking_band},
                        {"observer_operational_tolerance", observer_operational_tolerance},
                        {"tracking_operational_tolerance", tracking_operational_tolerance},
                        {"observer_persistence_s", observer_persistence_s},
                        {"tracking_persistence_s", tracking_persistence_s},
                        {"latency_budget_s", latency_budget_s},
                        {"latency_quantile", latency_quantile},
                        {"window_s", window_s},
                        {"window_misses", window_misses},
                        {"start_timeout_s", start_timeout_s},
                        {"required_topics", required_topics},
                        {"deadline_period_s", deadline_period_s},
                        {"clear_after_s", clear_after_s},
                        {"check_deadlines", check_deadlines},
                        {"max_reference_gap_s", max_reference_gap_s},
                        {"max_rate_dt_s", max_rate_dt_s}};
}

MonitorConfig MonitorConfig::from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw config::ConfigError(where, "monitor", "expected an object");
  YAML::Node node;
  try {
    node = YAML::Load(j.dump());  // JSON is YAML: the same strict rules as the file
  } catch (const YAML::Exception& e) {
    throw config::ConfigError(where, "monitor", std::string("not readable: ") + e.what());
  }
  return parse_section(node, where);
}

}  // namespace skyarm::monitor
