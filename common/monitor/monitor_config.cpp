// MonitorConfig::load: the `monitor` section of deploy/config/monitor.yaml, strictly (every key
// known, typed, in range; problems are config::ConfigError(file, dotted key, problem)). Other
// top-level sections (the process's `node` section) are left to their reader.
#include <limits>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "common/config/config_error.h"
#include "common/config/yaml_reader.h"
#include "common/monitor/monitor.h"

namespace skyarm::monitor {

namespace {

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

/// The `monitor` mapping, strictly (`m` reads under the prefix "monitor").
MonitorConfig parse_section(config::YamlReader m) {
  using config::YamlReader;
  MonitorConfig c;
  m.number("observer_band", &c.observer_band, YamlReader::positive());
  m.number("tracking_band", &c.tracking_band, YamlReader::positive());
  m.number("observer_operational_tolerance", &c.observer_operational_tolerance, YamlReader::positive());
  m.number("tracking_operational_tolerance", &c.tracking_operational_tolerance, YamlReader::positive());
  m.number("observer_persistence_s", &c.observer_persistence_s, YamlReader::non_negative());
  m.number("tracking_persistence_s", &c.tracking_persistence_s, YamlReader::non_negative());
  m.number("latency_budget_s", &c.latency_budget_s, YamlReader::positive());
  m.number("latency_quantile", &c.latency_quantile, YamlReader::in_range(0.0, 1.0));
  m.number("window_s", &c.window_s, YamlReader::positive());
  m.integer("window_misses", &c.window_misses, 1, std::numeric_limits<int>::max());
  m.number("start_timeout_s", &c.start_timeout_s, YamlReader::positive());
  m.number("deadline_period_s", &c.deadline_period_s, YamlReader::positive());
  m.number("clear_after_s", &c.clear_after_s, YamlReader::non_negative());
  m.boolean("check_deadlines", &c.check_deadlines);
  m.number("max_rate_dt_s", &c.max_rate_dt_s, YamlReader::positive());
  if (m.has("required_topics")) {
    c.required_topics.clear();
    for (const config::YamlValue& entry :
         m.list("required_topics", 0, "topics (state, truth, estimate, reference, command)")) {
      const std::string name = entry.string();
      const std::string t = topic_of(name);
      if (t.empty()) entry.fail("'" + name + "' is not one of state, truth, estimate, reference, command");
      c.required_topics.push_back(t);
    }
  }
  m.finish();
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(m.file(), "monitor", e.what());
  }
  return c;
}

}  // namespace

MonitorConfig MonitorConfig::load(const std::string& path) {
  // config_file.h: missing, directory, empty, cut-off and unparsable files name the file. The
  // other sections (the process's `node`) are left to their reader.
  config::YamlReader root(path, "monitor configuration");
  return parse_section(root.section("monitor"));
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
  return parse_section(config::YamlReader(where, "monitor", node));
}

}  // namespace skyarm::monitor
