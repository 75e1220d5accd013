#include "common/verify/config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <optional>
#include <set>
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

Dimension read_dimension(config::YamlReader m) {
  Dimension d;
  if (!m.has("distribution")) m.fail("distribution", "required: fixed, uniform, normal or grid");
  std::string kind;
  m.string("distribution", &kind);
  auto require = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys) {
      if (!m.has(k)) m.fail(k, "required for a " + kind + " distribution");
    }
  };
  if (kind == "fixed") {
    m.allow_only({"distribution", "value"});
    require({"value"});
    d.distribution = Distribution::kFixed;
    m.number("value", &d.value);
  } else if (kind == "uniform" || kind == "grid") {
    if (kind == "uniform") {
      m.allow_only({"distribution", "min", "max"});
      require({"min", "max"});
    } else {
      m.allow_only({"distribution", "min", "max", "points"});
      require({"min", "max", "points"});
    }
    d.distribution = kind == "uniform" ? Distribution::kUniform : Distribution::kGrid;
    m.number("min", &d.min);
    m.number("max", &d.max);
    if (kind == "grid") m.integer("points", &d.points, 2, 100000);
  } else if (kind == "normal") {
    m.allow_only({"distribution", "mean", "stddev", "min", "max"});
    require({"mean", "stddev"});
    d.distribution = Distribution::kNormal;
    m.number("mean", &d.mean);
    m.number("stddev", &d.stddev);
    if (m.has("min") != m.has("max")) {
      m.fail("", "a normal distribution takes both min and max (the clamp range) or neither");
    }
    d.has_bounds = m.has("min");
    m.number("min", &d.min);
    m.number("max", &d.max);
  } else {
    m.fail("distribution", "unknown distribution '" + kind + "'; valid: fixed, uniform, normal, grid");
  }
  m.finish();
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
    throw ValidationError("search.initial_step", config::shortest_number(search.initial_step), "must be in (0, 1]");
  }
  int grid_cells_log = 0;
  for (const Dimension& d : dimensions) {
    const std::string key = "dimensions." + dimension_name(d.id);
    auto num = [](double v) { return config::shortest_number(v); };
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
  config::YamlReader r(origin, "", config::parse_yaml_text(text, origin));
  r.allow_only({"name", "scenario", "duration", "law", "runs", "seed", "dimensions", "actuator_limit_base",
                "compensation", "observer_delayed", "objective", "search", "worst", "histogram_bins"});
  VerifyConfig c;
  if (r.has("name")) {
    r.string("name", &c.name);
    if (c.name.empty()) r.fail("name", "must not be empty");
  }
  if (!r.has("scenario")) r.fail("scenario", "required: the base scenario file");
  r.string("scenario", &c.scenario_file);
  {
    std::filesystem::path p(c.scenario_file);
    if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
    c.base = config::load_scenario(p.string());  // its own ConfigError names that file
  }
  if (r.has("duration")) {
    r.number("duration", &c.base.duration);
    try {
      c.base.validate();
    } catch (const std::invalid_argument& e) {
      r.fail("duration", e.what());
    }
  }
  if (r.has("runs")) {
    long long n = 0;
    r.integer("runs", &n, std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max());
    if (n < 1) r.fail("runs", "must be >= 1, got " + std::to_string(n));
    c.runs = static_cast<long>(n);
  } else if (!runs_override) {
    r.fail("runs", "required: the number of runs (>= 1)");
  }
  r.unsigned_integer("seed", &c.seed);
  if (r.has("law")) {
    const auto law_of = [](config::YamlReader& where, const std::string& key, const std::string& text) {
      const auto l = control::parse_law(text);
      if (!l) where.fail(key, "'" + text + "' is not one of: ftsmc, aftsmc, pt-aftsmc");
      return *l;
    };
    if (r.raw("law").IsScalar()) {
      std::string text;
      r.string("law", &text);
      c.law = law_of(r, "law", text);
    } else {
      config::YamlReader law = r.section("law");
      law.allow_only({"distribution", "values"});
      std::string kind;
      law.string("distribution", &kind);
      if (kind != "choice") law.fail("distribution", "unknown distribution '" + kind + "' for law; valid: choice (or a plain law name)");
      const std::vector<config::YamlValue> values = law.list("values", 0, "laws");
      if (values.empty()) law.fail("values", "expected a non-empty list of laws");
      Dimension d;
      d.id = kLaw;
      d.distribution = Distribution::kChoice;
      for (const config::YamlValue& v : values) {
        const std::string text = v.string();
        const auto l = control::parse_law(text);
        if (!l) v.fail("'" + text + "' is not one of: ftsmc, aftsmc, pt-aftsmc");
        d.laws.push_back(*l);
      }
      c.law = d.laws.front();
      c.dimensions.push_back(d);
    }
  }
  if (r.has("dimensions")) {
    if (!r.raw("dimensions").IsMap()) r.fail("dimensions", "expected a mapping of dimension name -> distribution");
    config::YamlReader dims = r.section("dimensions");
    std::set<int> seen;
    for (const std::string& name : dims.keys()) {
      const std::vector<int> ids = ids_of(name);
      if (ids.empty()) {
        dims.fail(name, "unknown dimension; valid: eta.<c>, eta_dot.<c> (c = x y z phi theta psi q1 q2), "
                        "eta.position, eta.angles, eta_dot.all, eta_dot.position, eta_dot.angles, "
                        "disturbance.amplitude_scale, disturbance.rate_scale, model.mass_scale, "
                        "model.inertia_scale, delay.state, delay.command, actuator.limit_scale");
      }
      if (!dims.raw(name).IsMap()) {
        dims.fail(name, "expected a mapping {distribution: fixed | uniform | normal | grid, ...}");
      }
      const Dimension proto = read_dimension(dims.section(name));
      for (int id : ids) {
        if (!seen.insert(id).second) dims.fail(name, dimension_name(id) + " is declared twice");
        Dimension d = proto;
        d.id = id;
        c.dimensions.push_back(d);
      }
    }
  }
  std::sort(c.dimensions.begin(), c.dimensions.end(),
            [](const Dimension& a, const Dimension& b) { return a.id < b.id; });
  if (r.has("actuator_limit_base")) {
    std::vector<double> lim;
    r.vector("actuator_limit_base", &lim, kDof);
    for (int i = 0; i < kDof; ++i) c.actuator_limit_base[i] = lim[static_cast<std::size_t>(i)];
  }
  r.boolean("compensation", &c.compensation);
  r.boolean("observer_delayed", &c.observer_delayed);
  if (r.has("objective")) {
    std::string o;
    r.string("objective", &o);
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
  // Counts are read whole and clamped, so that validate() states their ranges.
  const auto count = [](config::YamlReader& where, const char* key, int* out) {
    long long v = *out;
    where.integer(key, &v, std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max());
    *out = static_cast<int>(std::clamp<long long>(v, -1, 1000000));
  };
  if (r.has("search")) {
    config::YamlReader s = r.section("search");
    s.allow_only({"restarts", "iterations", "initial_step"});
    count(s, "restarts", &c.search.restarts);
    count(s, "iterations", &c.search.iterations);
    s.number("initial_step", &c.search.initial_step);
  }
  count(r, "worst", &c.worst);
  count(r, "histogram_bins", &c.histogram_bins);
  r.finish();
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
        out << YAML::Key << "value" << YAML::Value << config::shortest_number(d.value);
        break;
      case Distribution::kUniform:
        out << YAML::Key << "min" << YAML::Value << config::shortest_number(d.min) << YAML::Key << "max" << YAML::Value << config::shortest_number(d.max);
        break;
      case Distribution::kGrid:
        out << YAML::Key << "min" << YAML::Value << config::shortest_number(d.min) << YAML::Key << "max" << YAML::Value
            << config::shortest_number(d.max) << YAML::Key << "points" << YAML::Value << d.points;
        break;
      case Distribution::kNormal:
        out << YAML::Key << "mean" << YAML::Value << config::shortest_number(d.mean) << YAML::Key << "stddev" << YAML::Value << config::shortest_number(d.stddev);
        if (d.has_bounds) {
          out << YAML::Key << "min" << YAML::Value << config::shortest_number(d.min) << YAML::Key << "max" << YAML::Value << config::shortest_number(d.max);
        }
        break;
      case Distribution::kChoice: break;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  if (c.actuator_limit_base.allFinite()) {
    out << YAML::Key << "actuator_limit_base" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < kDof; ++i) out << config::shortest_number(c.actuator_limit_base[i]);
    out << YAML::EndSeq;
  }
  out << YAML::Key << "compensation" << YAML::Value << (c.compensation ? "true" : "false");
  out << YAML::Key << "observer_delayed" << YAML::Value << (c.observer_delayed ? "true" : "false");
  out << YAML::Key << "objective" << YAML::Value << to_string(c.objective);
  out << YAML::Key << "search" << YAML::Value << YAML::Flow << YAML::BeginMap
      << YAML::Key << "restarts" << YAML::Value << c.search.restarts
      << YAML::Key << "iterations" << YAML::Value << c.search.iterations
      << YAML::Key << "initial_step" << YAML::Value << config::shortest_number(c.search.initial_step) << YAML::EndMap;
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
