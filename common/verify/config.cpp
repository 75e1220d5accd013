#include "common/verify/config.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "common/config/config_error.h"
#include "common/config/config_file.h"
#include "common/config/scenario_loader.h"
#include "common/config/yaml_reader.h"
#include "common/dynamics/validation_error.h"

namespace skyarm::verify {

using dynamics::ValidationError;

namespace {

constexpr const char* kCoord[kDof] = {"x", "y", "z", "phi", "theta", "psi", "q1", "q2"};

std::string shortest(double value) {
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

std::string join(std::initializer_list<const char*> keys) {
  std::string out;
  for (const char* k : keys) out += (out.empty() ? "" : ", ") + std::string(k);
  return out;
}

/// Strict reading of one document; every failure is a ConfigError naming file and key.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw config::ConfigError(file_, key.empty() ? "<document>" : key, problem);
  }
  void expect_map(const YAML::Node& node, const std::string& key,
                  std::initializer_list<const char*> allowed) const {
    if (!node.IsMap()) fail(key, "expected a mapping with keys {" + join(allowed) + "}");
    std::set<std::string> seen;
    for (const auto& entry : node) {
      const std::string name = entry.first.Scalar();
      if (std::find_if(allowed.begin(), allowed.end(), [&](const char* a) { return name == a; }) ==
          allowed.end()) {
        fail(key.empty() ? name : key + "." + name, "unknown key; valid keys here: " + join(allowed));
      }
      if (!seen.insert(name).second) fail(key.empty() ? name : key + "." + name, "duplicate key");
    }
  }
  double number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Tag() == "!") fail(key, "expected a number");
    const std::string& text = node.Scalar();
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size()) fail(key, "expected a number, got '" + text + "'");
    if (!std::isfinite(v) || errno == ERANGE) fail(key, "'" + text + "' is not a finite number");
    return v;
  }
  long long integer(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Tag() == "!") fail(key, "expected an integer");
    const std::string& text = node.Scalar();
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(text.c_str(), &end, 10);
    if (text.empty() || end != text.c_str() + text.size()) fail(key, "expected an integer, got '" + text + "'");
    if (errno == ERANGE) fail(key, "integer '" + text + "' out of range");
    return v;
  }
  std::uint64_t unsigned64(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Tag() == "!") fail(key, "expected a non-negative integer");
    const std::string& text = node.Scalar();
    if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) {
      fail(key, "expected a non-negative integer, got '" + text + "'");
    }
    errno = 0;
    const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
    if (errno == ERANGE) fail(key, "integer '" + text + "' out of range (max 2^64 - 1)");
    return v;
  }
  std::string string(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, "expected a string");
    return node.Scalar();
  }
  bool boolean(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Tag() == "!") fail(key, "expected true or false");
    const std::optional<bool> v = config::parse_boolean(node.Scalar());
    if (!v) fail(key, config::boolean_problem(node.Scalar()));
    return *v;
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

/// Name -> ids (a coordinate or a group).
std::vector<int> ids_of(const std::string& name) {
  auto range = [](int from, int to) {
    std::vector<int> v;
    for (int i = from; i < to; ++i) v.push_back(i);
    return v;
  };
  for (int i = 0; i < kDof; ++i) {
    if (name == std::string("eta.") + kCoord[i]) return {kEta0 + i};
    if (name == std::string("eta_dot.") + kCoord[i]) return {kEtaDot0 + i};
  }
  if (name == "eta.position") return range(kEta0, kEta0 + 3);
  if (name == "eta.angles") return range(kEta0 + 3, kEta0 + kDof);
  if (name == "eta_dot.all") return range(kEtaDot0, kEtaDot0 + kDof);
  if (name == "eta_dot.position") return range(kEtaDot0, kEtaDot0 + 3);
  if (name == "eta_dot.angles") return range(kEtaDot0 + 3, kEtaDot0 + kDof);
  for (int id = kAmplitudeScale; id < kLaw; ++id) {
    if (name == dimension_name(id)) return {id};
  }
  return {};
}

Dimension read_dimension(const Reader& r, const YAML::Node& node, const std::string& key) {
  Dimension d;
  if (!node.IsMap() || !node["distribution"].IsDefined()) {
    r.fail(key, "expected a mapping {distribution: fixed | uniform | normal | grid, ...}");
  }
  const std::string kind = r.string(node["distribution"], key + ".distribution");
  if (kind == "fixed") {
    r.expect_map(node, key, {"distribution", "value"});
    if (!node["value"].IsDefined()) r.fail(key + ".value", "required for a fixed distribution");
    d.distribution = Distribution::kFixed;
    d.value = r.number(node["value"], key + ".value");
  } else if (kind == "uniform" || kind == "grid") {
    if (kind == "uniform") {
      r.expect_map(node, key, {"distribution", "min", "max"});
    } else {
      r.expect_map(node, key, {"distribution", "min", "max", "points"});
    }
    d.distribution = kind == "uniform" ? Distribution::kUniform : Distribution::kGrid;
    for (const char* k : {"min", "max"}) {
      if (!node[k].IsDefined()) r.fail(key + "." + k, "required for a " + kind + " distribution");
    }
    d.min = r.number(node["min"], key + ".min");
    d.max = r.number(node["max"], key + ".max");
    if (kind == "grid") {
      if (!node["points"].IsDefined()) r.fail(key + ".points", "required for a grid");
      const long long p = r.integer(node["points"], key + ".points");
      if (p < 2 || p > 100000) r.fail(key + ".points", "must be in [2, 100000], got " + std::to_string(p));
      d.points = static_cast<int>(p);
    }
  } else if (kind == "normal") {
    r.expect_map(node, key, {"distribution", "mean", "stddev", "min", "max"});
    d.distribution = Distribution::kNormal;
    for (const char* k : {"mean", "stddev"}) {
      if (!node[k].IsDefined()) r.fail(key + "." + k, "required for a normal distribution");
    }
    d.mean = r.number(node["mean"], key + ".mean");
    d.stddev = r.number(node["stddev"], key + ".stddev");
    if (node["min"].IsDefined() != node["max"].IsDefined()) {
      r.fail(key, "a normal distribution takes both min and max (the clamp range) or neither");
    }
    if (node["min"].IsDefined()) {
      d.has_bounds = true;
      d.min = r.number(node["min"], key + ".min");
      d.max = r.number(node["max"], key + ".max");
    }
  } else {
    r.fail(key + ".distribution", "unknown distribution '" + kind + "'; valid: fixed, uniform, normal, grid");
  }
  return d;
}

}  // namespace

std::string dimension_name(int id) {
  if (id >= kEta0 && id < kEta0 + kDof) return std::string("eta.") + kCoord[id - kEta0];
  if (id >= kEtaDot0 && id < kEtaDot0 + kDof) return std::string("eta_dot.") + kCoord[id - kEtaDot0];
  switch (id) {
    case kAmplitudeScale: return "disturbance.amplitude_scale";
    case kRateScale: return "disturbance.rate_scale";
    case kMassScale: return "model.mass_scale";
    case kInertiaScale: return "model.inertia_scale";
    case kStateDelay: return "delay.state";
    case kCommandDelay: return "delay.command";
    case kActuatorLimitScale: return "actuator.limit_scale";
    case kLaw: return "law";
    default: return "?";
  }
}

const char* to_string(Distribution d) {
  switch (d) {
    case Distribution::kFixed: return "fixed";
    case Distribution::kUniform: return "uniform";
    case Distribution::kNormal: return "normal";
    case Distribution::kGrid: return "grid";
    case Distribution::kChoice: return "choice";
  }
  return "?";
}

const char* to_string(Objective o) {
  switch (o) {
    case Objective::kResidual: return "residual";
    case Objective::kSettlingTime: return "settling_time";
    case Objective::kObserver: return "observer";
  }
  return "?";
}

bool Dimension::varies() const {
  switch (distribution) {
    case Distribution::kFixed: return false;
    case Distribution::kUniform: case Distribution::kGrid: return max > min;
    case Distribution::kNormal: return stddev > 0.0 && (!has_bounds || max > min);
    case Distribution::kChoice: return laws.size() > 1;
  }
  return false;
}

double Dimension::range_lo() const {
  switch (distribution) {
    case Distribution::kFixed: return value;
    case Distribution::kNormal: return has_bounds ? min : mean - 3.0 * stddev;
    case Distribution::kChoice: return 0.0;
    default: return min;
  }
}

double Dimension::range_hi() const {
  switch (distribution) {
    case Distribution::kFixed: return value;
    case Distribution::kNormal: return has_bounds ? max : mean + 3.0 * stddev;
    case Distribution::kChoice: return static_cast<double>(laws.size()) - 1.0;
    default: return max;
  }
}

const Dimension* VerifyConfig::find(int id) const {
  for (const Dimension& d : dimensions) {
    if (d.id == id) return &d;
  }
  return nullptr;
}

void VerifyConfig::validate() const {
  if (runs < 1) throw ValidationError("runs", std::to_string(runs), "must be >= 1");
  if (runs > 1000000000L) throw ValidationError("runs", std::to_string(runs), "must be <= 1e9");
  if (worst < 0 || worst > 1000) throw ValidationError("worst", std::to_string(worst), "must be in [0, 1000]");
  if (histogram_bins < 1 || histogram_bins > 100000) {
    throw ValidationError("histogram_bins", std::to_string(histogram_bins), "must be in [1, 100000]");
  }
  if (search.restarts < 0 || search.restarts > 100000) {
    throw ValidationError("search.restarts", std::to_string(search.restarts), "must be in [0, 100000]");
  }
  if (search.iterations < 0 || search.iterations > 100000) {
    throw ValidationError("search.iterations", std::to_string(search.iterations), "must be in [0, 100000]");
  }
  if (!(search.initial_step > 0.0 && search.initial_step <= 1.0)) {
    throw ValidationError("search.initial_step", shortest(search.initial_step), "must be in (0, 1]");
  }
  int grid_cells_log = 0;
  for (const Dimension& d : dimensions) {
    const std::string key = "dimensions." + dimension_name(d.id);
    auto num = [](double v) { return shortest(v); };
    if ((d.distribution == Distribution::kUniform || d.distribution == Distribution::kGrid ||
         (d.distribution == Distribution::kNormal && d.has_bounds)) && d.min > d.max) {
      throw ValidationError(key, "[" + num(d.min) + ", " + num(d.max) + "]", "min > max");
    }
    if (d.distribution == Distribution::kNormal && !(d.stddev >= 0.0)) {
      throw ValidationError(key + ".stddev", num(d.stddev), "must be >= 0");
    }
    if (d.distribution == Distribution::kGrid) grid_cells_log += static_cast<int>(std::ceil(std::log2(d.points)));
    if (d.id == kLaw) continue;
    const double lo = d.distribution == Distribution::kNormal && !d.has_bounds ? -INFINITY : d.range_lo();
    if (d.id >= kAmplitudeScale && d.id <= kInertiaScale) {
      if (d.id != kAmplitudeScale && !(lo > 0.0)) {
        throw ValidationError(key, num(d.range_lo()) + " (lowest value)", "a scale must be > 0 (a normal one needs min, max)");
      }
      if (d.id == kAmplitudeScale && !(lo >= 0.0)) {
        throw ValidationError(key, num(d.range_lo()) + " (lowest value)", "must be >= 0 (a normal one needs min, max)");
      }
    }
    if ((d.id == kStateDelay || d.id == kCommandDelay) && !(lo >= 0.0)) {
      throw ValidationError(key, num(d.range_lo()) + " (lowest value)", "a delay must be >= 0 s (a normal one needs min, max)");
    }
    if ((d.id == kStateDelay || d.id == kCommandDelay) &&
        d.range_hi() > sim::LoopDelays::kMaxSteps * base.control_period) {
      throw ValidationError(key, num(d.range_hi()) + " s", "above the loop's largest delay");
    }
    if (d.id == kActuatorLimitScale) {
      if (!(lo > 0.0)) throw ValidationError(key, num(d.range_lo()) + " (lowest value)", "must be > 0 (a normal one needs min, max)");
      if (!actuator_limit_base.allFinite() || !(actuator_limit_base.array() > 0.0).all()) {
        throw ValidationError("actuator_limit_base", "",
                              "required (8 finite numbers > 0) when actuator.limit_scale is declared");
      }
    }
  }
  if (grid_cells_log > 62) throw ValidationError("dimensions", "", "the grid has more than 2^62 cells");
}

VerifyConfig load_verify_config_from_string(const std::string& text, const std::string& origin,
                                            const std::string& base_dir,
                                            std::optional<long> runs_override,
                                            std::optional<std::uint64_t> seed_override) {
  const Reader r(origin);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    r.fail("<document>", "YAML syntax error at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  r.expect_map(root, "", {"name", "scenario", "duration", "law", "runs", "seed", "dimensions",
                          "actuator_limit_base", "compensation", "observer_delayed", "objective",
                          "search", "worst", "histogram_bins"});
  VerifyConfig c;
  if (root["name"].IsDefined()) {
    c.name = r.string(root["name"], "name");
    if (c.name.empty()) r.fail("name", "must not be empty");
  }
  if (!root["scenario"].IsDefined()) r.fail("scenario", "required: the base scenario file");
  c.scenario_file = r.string(root["scenario"], "scenario");
  {
    std::filesystem::path p(c.scenario_file);
    if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
    c.base = config::load_scenario(p.string());  // its own ConfigError names that file
  }
  if (root["duration"].IsDefined()) {
    c.base.duration = r.number(root["duration"], "duration");
    try {
      c.base.validate();
    } catch (const std::invalid_argument& e) {
      r.fail("duration", e.what());
    }
  }
  if (root["runs"].IsDefined()) {
    const long long n = r.integer(root["runs"], "runs");
    if (n < 1) r.fail("runs", "must be >= 1, got " + std::to_string(n));
    c.runs = static_cast<long>(n);
  } else if (!runs_override) {
    r.fail("runs", "required: the number of runs (>= 1)");
  }
  if (root["seed"].IsDefined()) c.seed = r.unsigned64(root["seed"], "seed");
  if (const YAML::Node law = root["law"]; law.IsDefined()) {
    if (law.IsScalar()) {
      const auto l = control::parse_law(law.Scalar());
      if (!l) r.fail("law", "'" + law.Scalar() + "' is not one of: ftsmc, aftsmc, pt-aftsmc");
      c.law = *l;
    } else {
      r.expect_map(law, "law", {"distribution", "values"});
      const std::string kind = law["distribution"].IsDefined() ? r.string(law["distribution"], "law.distribution") : "";
      if (kind != "choice") r.fail("law.distribution", "unknown distribution '" + kind + "' for law; valid: choice (or a plain law name)");
      const YAML::Node values = law["values"];
      if (!values.IsSequence() || values.size() == 0) r.fail("law.values", "expected a non-empty list of laws");
      Dimension d;
      d.id = kLaw;
      d.distribution = Distribution::kChoice;
      for (std::size_t i = 0; i < values.size(); ++i) {
        const std::string key = "law.values[" + std::to_string(i) + "]";
        const auto l = control::parse_law(r.string(values[i], key));
        if (!l) r.fail(key, "'" + values[i].Scalar() + "' is not one of: ftsmc, aftsmc, pt-aftsmc");
        d.laws.push_back(*l);
      }
      c.law = d.laws.front();
      c.dimensions.push_back(d);
    }
  }
  if (const YAML::Node dims = root["dimensions"]; dims.IsDefined()) {
    if (!dims.IsMap()) r.fail("dimensions", "expected a mapping of dimension name -> distribution");
    std::set<int> seen;
    for (const auto& entry : dims) {
      const std::string name = entry.first.Scalar();
      const std::string key = "dimensions." + name;
      const std::vector<int> ids = ids_of(name);
      if (ids.empty()) {
        r.fail(key, "unknown dimension; valid: eta.<c>, eta_dot.<c> (c = x y z phi theta psi q1 q2), "
                    "eta.position, eta.angles, eta_dot.all, eta_dot.position, eta_dot.angles, "
                    "disturbance.amplitude_scale, disturbance.rate_scale, model.mass_scale, "
                    "model.inertia_scale, delay.state, delay.command, actuator.limit_scale");
      }
      const Dimension proto = read_dimension(r, entry.second, key);
      for (int id : ids) {
        if (!seen.insert(id).second) r.fail(key, dimension_name(id) + " is declared twice");
        Dimension d = proto;
        d.id = id;
        c.dimensions.push_back(d);
      }
    }
  }
  std::sort(c.dimensions.begin(), c.dimensions.end(),
            [](const Dimension& a, const Dimension& b) { return a.id < b.id; });
  if (const YAML::Node lim = root["actuator_limit_base"]; lim.IsDefined()) {
    if (!lim.IsSequence() || lim.size() != static_cast<std::size_t>(kDof)) {
      r.fail("actuator_limit_base", "expected 8 numbers (x y z phi theta psi q1 q2)");
    }
    for (int i = 0; i < kDof; ++i) {
      c.actuator_limit_base[i] = r.number(lim[static_cast<std::size_t>(i)], "actuator_limit_base[" + std::to_string(i) + "]");
    }
  }
  if (root["compensation"].IsDefined()) c.compensation = r.boolean(root["compensation"], "compensation");
  if (root["observer_delayed"].IsDefined()) c.observer_delayed = r.boolean(root["observer_delayed"], "observer_delayed");
  if (root["objective"].IsDefined()) {
    const std::string o = r.string(root["objective"], "objective");
    if (o == "residual") {
      c.objective = Objective::kResidual;
    } else if (o == "settling_time") {
      c.objective = Objective::kSettlingTime;
    } else if (o == "observer") {
      c.objective = Objective::kObserver;
    } else {
      r.fail("objective", "'" + o + "' is not one of: residual, settling_time, observer");
    }
  }
  if (const YAML::Node s = root["search"]; s.IsDefined()) {
    r.expect_map(s, "search", {"restarts", "iterations", "initial_step"});
    if (s["restarts"].IsDefined()) c.search.restarts = static_cast<int>(std::clamp<long long>(r.integer(s["restarts"], "search.restarts"), -1, 1000000));
    if (s["iterations"].IsDefined()) c.search.iterations = static_cast<int>(std::clamp<long long>(r.integer(s["iterations"], "search.iterations"), -1, 1000000));
    if (s["initial_step"].IsDefined()) c.search.initial_step = r.number(s["initial_step"], "search.initial_step");
  }
  if (root["worst"].IsDefined()) c.worst = static_cast<int>(std::clamp<long long>(r.integer(root["worst"], "worst"), -1, 1000000));
  if (root["histogram_bins"].IsDefined()) {
    c.histogram_bins = static_cast<int>(std::clamp<long long>(r.integer(root["histogram_bins"], "histogram_bins"), -1, 1000000));
  }
  if (runs_override) c.runs = *runs_override;
  if (seed_override) c.seed = *seed_override;
  try {
    c.validate();
  } catch (const ValidationError& e) {
    r.fail(e.key() == "runs" && runs_override ? "--runs" : e.key(), e.what());
  }
  return c;
}

VerifyConfig load_verify_config(const std::string& path, std::optional<long> runs_override,
                                std::optional<std::uint64_t> seed_override) {
  // config_file.h: missing, directory, empty and cut-off files name the file.
  const std::string text = config::read_config_text(path, "verify configuration");
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return load_verify_config_from_string(text, path, dir.empty() ? "." : dir, runs_override,
                                        seed_override);
}

std::string emit_verify_yaml(const VerifyConfig& c) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << c.name;
  out << YAML::Key << "scenario" << YAML::Value << "scenario.yaml";
  const Dimension* law_dim = c.find(kLaw);
  out << YAML::Key << "law" << YAML::Value;
  if (law_dim) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "distribution" << YAML::Value << "choice"
        << YAML::Key << "values" << YAML::Value << YAML::BeginSeq;
    for (control::Law l : law_dim->laws) out << control::to_string(l);
    out << YAML::EndSeq << YAML::EndMap;
  } else {
    out << control::to_string(c.law);
  }
  out << YAML::Key << "runs" << YAML::Value << c.runs;
  out << YAML::Key << "seed" << YAML::Value << std::to_string(c.seed);
  out << YAML::Key << "dimensions" << YAML::Value << YAML::BeginMap;
  for (const Dimension& d : c.dimensions) {
    if (d.id == kLaw) continue;
    out << YAML::Key << dimension_name(d.id) << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "distribution" << YAML::Value << to_string(d.distribution);
    switch (d.distribution) {
      case Distribution::kFixed:
        out << YAML::Key << "value" << YAML::Value << shortest(d.value);
        break;
      case Distribution::kUniform:
        out << YAML::Key << "min" << YAML::Value << shortest(d.min) << YAML::Key << "max" << YAML::Value << shortest(d.max);
        break;
      case Distribution::kGrid:
        out << YAML::Key << "min" << YAML::Value << shortest(d.min) << YAML::Key << "max" << YAML::Value
            << shortest(d.max) << YAML::Key << "points" << YAML::Value << d.points;
        break;
      case Distribution::kNormal:
        out << YAML::Key << "mean" << YAML::Value << shortest(d.mean) << YAML::Key << "stddev" << YAML::Value << shortest(d.stddev);
        if (d.has_bounds) {
          out << YAML::Key << "min" << YAML::Value << shortest(d.min) << YAML::Key << "max" << YAML::Value << shortest(d.max);
        }
        break;
      case Distribution::kChoice: break;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  if (c.actuator_limit_base.allFinite()) {
    out << YAML::Key << "actuator_limit_base" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < kDof; ++i) out << shortest(c.actuator_limit_base[i]);
    out << YAML::EndSeq;
  }
  out << YAML::Key << "compensation" << YAML::Value << (c.compensation ? "true" : "false");
  out << YAML::Key << "observer_delayed" << YAML::Value << (c.observer_delayed ? "true" : "false");
  out << YAML::Key << "objective" << YAML::Value << to_string(c.objective);
  out << YAML::Key << "search" << YAML::Value << YAML::Flow << YAML::BeginMap
      << YAML::Key << "restarts" << YAML::Value << c.search.restarts
      << YAML::Key << "iterations" << YAML::Value << c.search.iterations
      << YAML::Key << "initial_step" << YAML::Value << shortest(c.search.initial_step) << YAML::EndMap;
  out << YAML::Key << "worst" << YAML::Value << c.worst;
  out << YAML::Key << "histogram_bins" << YAML::Value << c.histogram_bins;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string config_hash(const VerifyConfig& c) {
  std::uint64_t h = 1469598103934665603ULL;
  auto feed = [&h](const std::string& s) {
    for (unsigned char ch : s) {
      h ^= ch;
      h *= 1099511628211ULL;
    }
  };
  feed(emit_verify_yaml(c));
  feed("\n---\n");
  feed(config::emit_scenario_yaml(c.base));
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::uint64_t run_seed(std::uint64_t master, std::uint64_t index) {
  return splitmix64(splitmix64(master) ^ index);
}

double uniform01(std::uint64_t stream_seed, int d, int k) {
  const std::uint64_t key = (static_cast<std::uint64_t>(d + 1) << 32) + static_cast<std::uint64_t>(k);
  return static_cast<double>(splitmix64(stream_seed ^ splitmix64(key)) >> 11) * 0x1.0p-53;
}

RunParams base_params(const VerifyConfig& c) {
  RunParams p;
  // Neutral values for what is not declared.
  for (int id : {kAmplitudeScale, kRateScale, kMassScale, kInertiaScale, kActuatorLimitScale}) p.value[id] = 1.0;
  for (int i = 0; i < kDof; ++i) {
    p.value[kEta0 + i] = c.base.initial.eta[i];
    p.value[kEtaDot0 + i] = c.base.initial.eta_dot[i];
  }
  p.value[kStateDelay] = 0.0;
  p.value[kCommandDelay] = 0.0;
  p.law = c.law;
  p.value[kLaw] = 0.0;
  return p;
}

RunParams sample_stream(const VerifyConfig& c, std::uint64_t stream, long grid_cell) {
  RunParams p = base_params(c);
  long cell = grid_cell;
  for (const Dimension& d : c.dimensions) {
    double v = 0.0;
    switch (d.distribution) {
      case Distribution::kFixed: v = d.value; break;
      case Distribution::kUniform: v = d.min + (d.max - d.min) * uniform01(stream, d.id, 0); break;
      case Distribution::kNormal: {
        const double u1 = uniform01(stream, d.id, 0), u2 = uniform01(stream, d.id, 1);
        const double z = std::sqrt(-2.0 * std::log1p(-u1)) * std::cos(2.0 * M_PI * u2);
        v = d.mean + d.stddev * z;
        if (d.has_bounds) v = std::clamp(v, d.min, d.max);
        break;
      }
      case Distribution::kGrid:
        if (cell < 0) {  // a search start: anywhere in the range
          v = d.min + (d.max - d.min) * uniform01(stream, d.id, 0);
        } else {
          const long j = cell % d.points;
          cell /= d.points;
          v = d.min + (d.max - d.min) * static_cast<double>(j) / static_cast<double>(d.points - 1);
        }
        break;
      case Distribution::kChoice: {
        const std::size_t n = d.laws.size();
        const std::size_t j = std::min(n - 1, static_cast<std::size_t>(uniform01(stream, d.id, 0) * static_cast<double>(n)));
        v = static_cast<double>(j);
        p.law = d.laws[j];
        break;
      }
    }
    p.value[d.id] = v;
  }
  return p;
}

RunParams sample(const VerifyConfig& c, long index) {
  return sample_stream(c, run_seed(c.seed, static_cast<std::uint64_t>(index)), index);
}

sim::Scenario apply(const VerifyConfig& c, const RunParams& p) {
  sim::Scenario s = c.base;
  for (int i = 0; i < kDof; ++i) {
    s.initial.eta[i] = p.value[kEta0 + i];
    s.initial.eta_dot[i] = p.value[kEtaDot0 + i];
  }
  if (c.find(kAmplitudeScale) || c.find(kRateScale)) {
    const double a = p.value[kAmplitudeScale], r = p.value[kRateScale];
    sim::Signal::Terms terms = s.disturbance.terms();
    for (auto& list : terms) {
      for (sim::SignalTerm& t : list) {
        t.amplitude *= a;
        t.omega *= r;
        t.decay *= r;
      }
    }
    s.disturbance = sim::Signal(s.disturbance.constant_part() * a, std::move(terms));
  }
  if (c.find(kMassScale)) s.model_error.mass_scale = c.base.model_error.mass_scale * p.value[kMassScale];
  if (c.find(kInertiaScale)) s.model_error.inertia_scale = c.base.model_error.inertia_scale * p.value[kInertiaScale];
  if (c.find(kActuatorLimitScale)) s.plant.actuator_limit = c.actuator_limit_base * p.value[kActuatorLimitScale];
  return s;
}

sim::LoopDelays delays_of(const VerifyConfig& c, const RunParams& p) {
  sim::LoopDelays d;
  const double h = c.base.control_period;
  d.state_steps = static_cast<int>(std::llround(p.value[kStateDelay] / h));
  d.command_steps = static_cast<int>(std::llround(p.value[kCommandDelay] / h));
  d.observer_delayed = c.observer_delayed;
  d.compensation = c.compensation;
  return d;
}

}  // namespace skyarm::verify
