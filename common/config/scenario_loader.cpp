#include "common/config/scenario_loader.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "common/config/config_file.h"
#include "common/config/yaml_reader.h"
#include "common/dynamics/validation_error.h"

namespace skyarm::config {

namespace {

using dynamics::kDof;
using dynamics::VectorN;

std::string join(const std::vector<std::string>& keys) {
  std::string out;
  for (const std::string& k : keys) {
    if (!out.empty()) out += ", ";
    out += k;
  }
  return out;
}

std::string kind_of(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "an empty value";
    case YAML::NodeType::Scalar: return "the scalar '" + node.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a sequence";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Undefined: return "nothing";
  }
  return "an unknown node";
}

std::string child_key(const std::string& parent, const std::string& name) {
  return parent.empty() ? name : parent + "." + name;
}

std::string index_key(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

/// Reads one document strictly; every failure is a ConfigError naming file and dotted key.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw ConfigError(file_, key.empty() ? "<document>" : key, problem);
  }

  /// `node` must be a mapping whose keys are all in `allowed` (no duplicates).
  void expect_map(const YAML::Node& node, const std::string& key, const std::vector<std::string>& allowed) const {
    if (!node.IsMap()) fail(key, "expected a mapping with keys {" + join(allowed) + "}, got " + kind_of(node));
    std::set<std::string> seen;
    for (const auto& entry : node) {
      if (!entry.first.IsScalar()) fail(key, "mapping keys must be plain names");
      const std::string name = entry.first.Scalar();
      bool known = false;
      for (const std::string& a : allowed) known = known || name == a;
      if (!known) fail(child_key(key, name), "unknown key; valid keys here: " + join(allowed));
      if (!seen.insert(name).second) fail(child_key(key, name), "duplicate key");
    }
  }

  /// A number by the value rules every SkyArm reader shares (config::parse_number).
  double number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, "expected a number, got " + kind_of(node));
    const std::string& text = node.Scalar();
    if (node.Tag() == "!") fail(key, "expected a number, got the quoted string \"" + text + "\"");
    const std::optional<double> value = parse_number(text);
    if (!value) fail(key, "expected a number, got '" + text + "'");
    if (!std::isfinite(*value)) fail(key, "'" + text + "' is not a finite number");
    return *value;
  }

  /// A whole number by config::parse_integer, in the range of int.
  int integer(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Tag() == "!") fail(key, "expected an integer, got " + kind_of(node));
    const std::string& text = node.Scalar();
    const std::optional<long long> value = parse_integer(text);
    if (!value) fail(key, "expected an integer, got '" + text + "'");
    if (*value > std::numeric_limits<int>::max() || *value < std::numeric_limits<int>::min()) {
      fail(key, "integer '" + text + "' out of range");
    }
    return static_cast<int>(*value);
  }

  std::string string(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, "expected a string, got " + kind_of(node));
    return node.Scalar();
  }

  /// A sequence of exactly `n` numbers into out[0..n).
  template <typename Out>
  void numbers(const YAML::Node& node, const std::string& key, std::size_t n, Out& out) const {
    if (!node.IsSequence()) {
      fail(key, "expected a sequence of " + std::to_string(n) + " numbers, got " + kind_of(node));
    }
    if (node.size() != n) {
      fail(key, "expected " + std::to_string(n) + " numbers" +
                    (n == static_cast<std::size_t>(kDof) ? " (x y z phi theta psi q1 q2)" : "") +
                    ", got " + std::to_string(node.size()));
    }
    for (std::size_t i = 0; i < n; ++i) out[static_cast<int>(i)] = number(node[i], index_key(key, i));
  }

  /// Assigns map[name] to *target when present.
  void opt_number(const YAML::Node& map, const std::string& section, const char* name,
                  double* target) const {
    const YAML::Node node = map[name];
    if (node.IsDefined()) *target = number(node, child_key(section, name));
  }

  sim::Signal signal(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence()) {
      fail(key, "expected a sequence of 8 coordinates (x y z phi theta psi q1 q2), each a number "
                "or {constant, terms}, got " + kind_of(node));
    }
    if (node.size() != static_cast<std::size_t>(kDof)) {
      fail(key, "expected 8 coordinates (x y z phi theta psi q1 q2), got " + std::to_string(node.size()));
    }
    VectorN constant = VectorN::Zero();
    sim::Signal::Terms terms;
    for (int i = 0; i < kDof; ++i) {
      const YAML::Node coord = node[static_cast<std::size_t>(i)];
      const std::string ckey = index_key(key, static_cast<std::size_t>(i));
      if (coord.IsScalar()) {
        constant[i] = number(coord, ckey);
        continue;
      }
      expect_map(coord, ckey, {"constant", "terms"});
      if (coord["constant"].IsDefined()) constant[i] = number(coord["constant"], ckey + ".constant");
      const YAML::Node list = coord["terms"];
      if (!list.IsDefined()) continue;
      if (!list.IsSequence()) fail(ckey + ".terms", "expected a sequence of terms, got " + kind_of(list));
      for (std::size_t j = 0; j < list.size(); ++j) {
        const std::string tkey = index_key(ckey + ".terms", j);
        const YAML::Node t = list[j];
        expect_map(t, tkey, {"amplitude", "omega", "phase", "decay"});
        if (!t["amplitude"].IsDefined()) fail(tkey + ".amplitude", "required");
        if (!t["omega"].IsDefined()) fail(tkey + ".omega", "required");
        sim::SignalTerm term;
        term.amplitude = number(t["amplitude"], tkey + ".amplitude");
        term.omega = number(t["omega"], tkey + ".omega");
        opt_number(t, tkey, "phase", &term.phase);
        opt_number(t, tkey, "decay", &term.decay);
        terms[i].push_back(term);
      }
    }
    return sim::Signal(constant, std::move(terms));
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

void read_model(const Reader& r, const YAML::Node& node, dynamics::ModelParams* m) {
  const std::string sec = "model";
  r.expect_map(node, sec, {"gravity", "airframe_mass", "airframe_inertia", "link_mass",
                           "link_length", "link_inertia"});
  r.opt_number(node, sec, "gravity", &m->gravity);
  r.opt_number(node, sec, "airframe_mass", &m->airframe_mass);
  if (node["airframe_inertia"].IsDefined()) {
    r.numbers(node["airframe_inertia"], "model.airframe_inertia", 3, m->airframe_inertia);
  }
  if (node["link_mass"].IsDefined()) {
    r.numbers(node["link_mass"], "model.link_mass", dynamics::kNumJoints, m->link_mass);
  }
  if (node["link_length"].IsDefined()) {
    r.numbers(node["link_length"], "model.link_length", dynamics::kNumJoints, m->link_length);
  }
  const YAML::Node li = node["link_inertia"];
  if (li.IsDefined()) {
    const std::string key = "model.link_inertia";
    if (!li.IsSequence() || li.size() != static_cast<std::size_t>(dynamics::kNumJoints)) {
      r.fail(key, "expected " + std::to_string(dynamics::kNumJoints) +
                      " entries, one [Ix Iy Iz] per link, got " +
                      (li.IsSequence() ? std::to_string(li.size()) + " entries" : kind_of(li)));
    }
    for (int j = 0; j < dynamics::kNumJoints; ++j) {
      r.numbers(li[static_cast<std::size_t>(j)], index_key(key, static_cast<std::size_t>(j)), 3,
                m->link_inertia[static_cast<std::size_t>(j)]);
    }
  }
}

/// A parameter set's keys, from its Serialize (control/params.h).
struct KeyNames {
  std::vector<std::string> names;
  template <class T>
  void Visit(const char* name, T*) {
    names.emplace_back(name);
  }
};

template <class P>
void read_params(const Reader& r, const YAML::Node& node, const std::string& section, P* params);

/// Reads the keys a parameter set declares from its mapping; an absent key keeps its default.
class ParamReader {
 public:
  ParamReader(const Reader& r, const YAML::Node& node, std::string section)
      : r_(r), node_(node), section_(std::move(section)) {}
  void Visit(const char* name, double* value) { r_.opt_number(node_, section_, name, value); }
  template <class T>
  void Visit(const char* name, T* value) {
    const YAML::Node n = node_[name];
    if (!n.IsDefined()) return;
    const std::string key = child_key(section_, name);
    if constexpr (std::is_enum_v<T>) {
      const std::string text = r_.string(n, key);
      if (!control::parse_enum(text, value)) {
        r_.fail(key, "'" + text + "' is not one of: " + control::enum_choices<T>());
      }
    } else {
      static_assert(control::HasSerialize<T>::value, "a nested parameter set needs Serialize");
      read_params(r_, n, key, value);
    }
  }

 private:
  const Reader& r_;
  const YAML::Node& node_;
  std::string section_;
};

template <class P>
void read_params(const Reader& r, const YAML::Node& node, const std::string& section, P* params) {
  KeyNames keys;
  params->Serialize(&keys);
  r.expect_map(node, section, keys.names);
  ParamReader in(r, node, section);
  params->Serialize(&in);
}

sim::Scenario read_scenario(const Reader& r, const YAML::Node& root) {
  sim::Scenario s = sim::paper_scenario();
  if (root.IsNull()) return s;  // an empty document: the paper's scenario
  r.expect_map(root, "", {"scenario", "duration", "control_period", "model", "model_error",
                          "plant", "disturbance", "reference", "initial_state", "observer",
                          "controller", "metrics"});
  if (root["scenario"].IsDefined()) {
    s.name = r.string(root["scenario"], "scenario");
    if (s.name.empty()) r.fail("scenario", "the name must not be empty");
  }
  r.opt_number(root, "", "duration", &s.duration);
  r.opt_number(root, "", "control_period", &s.control_period);
  if (root["model"].IsDefined()) read_model(r, root["model"], &s.model);

  if (const YAML::Node me = root["model_error"]; me.IsDefined()) {
    r.expect_map(me, "model_error", {"mass_scale", "inertia_scale", "external_force"});
    r.opt_number(me, "model_error", "mass_scale", &s.model_error.mass_scale);
    r.opt_number(me, "model_error", "inertia_scale", &s.model_error.inertia_scale);
    if (me["external_force"].IsDefined()) {
      s.model_error.external_force = r.signal(me["external_force"], "model_error.external_force");
    }
  }
  if (const YAML::Node pl = root["plant"]; pl.IsDefined()) {
    r.expect_map(pl, "plant", {"substeps", "actuator_limit"});
    if (pl["substeps"].IsDefined()) s.plant.substeps = r.integer(pl["substeps"], "plant.substeps");
    const YAML::Node lim = pl["actuator_limit"];
    if (lim.IsDefined()) {
      if (lim.IsScalar() && lim.Scalar() == "none" && lim.Tag() != "!") {
        s.plant.actuator_limit = VectorN::Constant(std::numeric_limits<double>::infinity());
      } else if (lim.IsSequence()) {
        r.numbers(lim, "plant.actuator_limit", kDof, s.plant.actuator_limit);
      } else {
        r.fail("plant.actuator_limit", "expected 'none' or a sequence of 8 positive numbers, got " + kind_of(lim));
      }
    }
  }
  if (root["disturbance"].IsDefined()) s.disturbance = r.signal(root["disturbance"], "disturbance");
  if (root["reference"].IsDefined()) s.reference = r.signal(root["reference"], "reference");
  if (const YAML::Node is = root["initial_state"]; is.IsDefined()) {
    r.expect_map(is, "initial_state", {"eta", "eta_dot", "delta_hat"});
    if (is["eta"].IsDefined()) r.numbers(is["eta"], "initial_state.eta", kDof, s.initial.eta);
    if (is["eta_dot"].IsDefined()) r.numbers(is["eta_dot"], "initial_state.eta_dot", kDof, s.initial.eta_dot);
    if (is["delta_hat"].IsDefined()) {
      r.numbers(is["delta_hat"], "initial_state.delta_hat", kDof, s.initial.delta_hat);
    }
  }
  if (root["observer"].IsDefined()) read_params(r, root["observer"], "observer", &s.observer);
  if (root["controller"].IsDefined()) read_params(r, root["controller"], "controller", &s.controller);
  if (root["metrics"].IsDefined()) read_params(r, root["metrics"], "metrics", &s.metrics);

  try {
    s.validate();
  } catch (const dynamics::ValidationError& e) {
    // The key a rule names is the file's key: "observer.Tc1", problem "value -1: must be > 0".
    r.fail(e.key(), e.value().empty() ? e.rule() : "value " + e.value() + ": " + e.rule());
  } catch (const std::invalid_argument& e) {
    r.fail("scenario", e.what());  // a rule that names no key
  }
  return s;
}

// ---- emitter ---------------------------------------------------------------------------

/// The shortest decimal text that parses back to exactly `value` ("9.81", not
/// "9.8100000000000005"): at most 17 significant digits always round-trip.
std::string shortest(double value) {
  char buf[40];
  if (value == std::floor(value) && std::abs(value) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", value);  // "20", not "2e+01"
    return buf;
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

void emit_vector(YAML::Emitter& out, const double* values, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << shortest(values[i]);
  out << YAML::EndSeq;
}

void emit_signal(YAML::Emitter& out, const sim::Signal& signal) {
  out << YAML::BeginSeq;
  for (int i = 0; i < kDof; ++i) {
    const auto& terms = signal.terms()[static_cast<std::size_t>(i)];
    if (terms.empty()) {
      out << shortest(signal.constant_part()[i]) << YAML::Comment(dynamics::kCoordinateNames[i]);
      continue;
    }
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "constant" << YAML::Value
        << shortest(signal.constant_part()[i]) << YAML::Key << "terms" << YAML::Value << YAML::BeginSeq;
    for (const sim::SignalTerm& t : terms) {
      out << YAML::BeginMap << YAML::Key << "amplitude" << YAML::Value << shortest(t.amplitude)
          << YAML::Key << "omega" << YAML::Value << shortest(t.omega) << YAML::Key << "phase"
          << YAML::Value << shortest(t.phase) << YAML::Key << "decay" << YAML::Value
          << shortest(t.decay) << YAML::EndMap;
    }
    out << YAML::EndSeq << YAML::EndMap << YAML::Comment(dynamics::kCoordinateNames[i]);
  }
  out << YAML::EndSeq;
}

template <typename T>
void kv(YAML::Emitter& out, const char* key, const T& value) {
  out << YAML::Key << key << YAML::Value << value;
}
void kv(YAML::Emitter& out, const char* key, double value) {
  out << YAML::Key << key << YAML::Value << shortest(value);
}

/// Writes the keys a parameter set declares, in its order.
class ParamEmitter {
 public:
  explicit ParamEmitter(YAML::Emitter& out) : out_(out) {}
  void Visit(const char* name, double* value) { kv(out_, name, *value); }
  template <class T>
  void Visit(const char* name, T* value) {
    if constexpr (std::is_enum_v<T>) {
      kv(out_, name, control::enum_name(*value));
    } else {
      out_ << YAML::Key << name << YAML::Value << YAML::BeginMap;
      value->Serialize(this);
      out_ << YAML::EndMap;
    }
  }

 private:
  YAML::Emitter& out_;
};

template <class P>
void emit_params(YAML::Emitter& out, const char* name, P params) {
  ParamEmitter emitter(out);
  emitter.Visit(name, &params);
}

}  // namespace

sim::Scenario load_scenario_from_string(const std::string& text, const std::string& origin_name) {
  const Reader reader(origin_name);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::ostringstream where;
    where << "line " << e.mark.line + 1 << ", column " << e.mark.column + 1;
    reader.fail("<document>", "YAML syntax error at " + where.str() + ": " + e.msg);
  }
  return read_scenario(reader, root);
}

sim::Scenario load_scenario(const std::string& path) {
  // config_file.h: a directory, an empty file or a file cut off mid-line is an error naming the
  // file, never the paper's defaults.
  return load_scenario_from_string(read_config_text(path, "scenario file"), path);
}

std::string emit_scenario_yaml(const sim::Scenario& s) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  kv(out, "scenario", s.name);
  kv(out, "duration", s.duration);
  kv(out, "control_period", s.control_period);

  out << YAML::Key << "model" << YAML::Value << YAML::BeginMap;
  kv(out, "gravity", s.model.gravity);
  kv(out, "airframe_mass", s.model.airframe_mass);
  out << YAML::Key << "airframe_inertia" << YAML::Value;
  emit_vector(out, s.model.airframe_inertia.data(), 3);
  out << YAML::Key << "link_mass" << YAML::Value;
  emit_vector(out, s.model.link_mass.data(), dynamics::kNumJoints);
  out << YAML::Key << "link_length" << YAML::Value;
  emit_vector(out, s.model.link_length.data(), dynamics::kNumJoints);
  out << YAML::Key << "link_inertia" << YAML::Value << YAML::BeginSeq;
  for (const Eigen::Vector3d& I : s.model.link_inertia) emit_vector(out, I.data(), 3);
  out << YAML::EndSeq << YAML::EndMap;

  out << YAML::Key << "model_error" << YAML::Value << YAML::BeginMap;
  kv(out, "mass_scale", s.model_error.mass_scale);
  kv(out, "inertia_scale", s.model_error.inertia_scale);
  out << YAML::Key << "external_force" << YAML::Value;
  emit_signal(out, s.model_error.external_force);
  out << YAML::EndMap;

  out << YAML::Key << "plant" << YAML::Value << YAML::BeginMap;
  kv(out, "substeps", s.plant.substeps);
  out << YAML::Key << "actuator_limit" << YAML::Value;
  if (s.plant.actuator_limit.allFinite()) {
    emit_vector(out, s.plant.actuator_limit.data(), kDof);
  } else if ((s.plant.actuator_limit.array() == std::numeric_limits<double>::infinity()).all()) {
    out << "none";
  } else {
    // Mixed finite and infinite limits: YAML's .inf spelling is not accepted by the strict
    // loader, so give unlimited coordinates the largest finite double (clips nothing).
    VectorN limits = s.plant.actuator_limit;
    for (int i = 0; i < kDof; ++i) {
      if (!std::isfinite(limits[i])) limits[i] = std::numeric_limits<double>::max();
    }
    emit_vector(out, limits.data(), kDof);
  }
  out << YAML::EndMap;

  out << YAML::Key << "disturbance" << YAML::Value;
  emit_signal(out, s.disturbance);
  out << YAML::Key << "reference" << YAML::Value;
  emit_signal(out, s.reference);

  out << YAML::Key << "initial_state" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "eta" << YAML::Value;
  emit_vector(out, s.initial.eta.data(), kDof);
  out << YAML::Key << "eta_dot" << YAML::Value;
  emit_vector(out, s.initial.eta_dot.data(), kDof);
  out << YAML::Key << "delta_hat" << YAML::Value;
  emit_vector(out, s.initial.delta_hat.data(), kDof);
  out << YAML::EndMap;

  emit_params(out, "observer", s.observer);
  emit_params(out, "controller", s.controller);
  emit_params(out, "metrics", s.metrics);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace skyarm::config
