#include "common/config/scenario_loader.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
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

constexpr const char* kCoordinates = "coordinates (x y z phi theta psi q1 q2)";

/// `n` numbers at `key` into out[0..n).
template <typename Out>
void read_numbers(YamlReader& r, const std::string& key, std::size_t n, Out& out) {
  if (!r.has(key)) return;
  std::vector<double> v;
  r.vector(key, &v, n);
  for (std::size_t i = 0; i < n; ++i) out[static_cast<int>(i)] = v[i];
}

/// A signal: 8 coordinates, each a number or {constant, terms: [{amplitude, omega, phase, decay}]}.
void read_signal(YamlReader& r, const std::string& key, sim::Signal* out) {
  if (!r.has(key)) return;
  VectorN constant = VectorN::Zero();
  sim::Signal::Terms terms;
  int i = 0;
  for (const YamlValue& coord : r.list(key, kDof, kCoordinates)) {
    if (coord.is_scalar()) {
      constant[i++] = coord.number();
      continue;
    }
    YamlReader c = coord.map({"constant", "terms"});
    c.number("constant", &constant[i]);
    for (const YamlValue& entry : c.list("terms", 0, "terms")) {
      YamlReader t = entry.map({"amplitude", "omega", "phase", "decay"});
      for (const char* required : {"amplitude", "omega"}) {
        if (!t.has(required)) t.fail(required, "required");
      }
      sim::SignalTerm term;
      t.number("amplitude", &term.amplitude);
      t.number("omega", &term.omega);
      t.number("phase", &term.phase);
      t.number("decay", &term.decay);
      terms[i].push_back(term);
    }
    ++i;
  }
  *out = sim::Signal(constant, std::move(terms));
}

void read_model(YamlReader m, dynamics::ModelParams* model) {
  m.allow_only({"gravity", "airframe_mass", "airframe_inertia", "link_mass", "link_length", "link_inertia"});
  m.number("gravity", &model->gravity);
  m.number("airframe_mass", &model->airframe_mass);
  read_numbers(m, "airframe_inertia", 3, model->airframe_inertia);
  read_numbers(m, "link_mass", dynamics::kNumJoints, model->link_mass);
  read_numbers(m, "link_length", dynamics::kNumJoints, model->link_length);
  int j = 0;
  for (const YamlValue& link : m.list("link_inertia", dynamics::kNumJoints, "entries, one [Ix Iy Iz] per link")) {
    const std::vector<double> v = link.numbers(3);
    model->link_inertia[static_cast<std::size_t>(j++)] = Eigen::Vector3d(v[0], v[1], v[2]);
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
void read_params(YamlReader r, P* params);

/// Reads the keys a parameter set declares from its section; an absent key keeps its default.
class ParamReader {
 public:
  explicit ParamReader(YamlReader& r) : r_(r) {}
  void Visit(const char* name, double* value) { r_.number(name, value); }
  template <class T>
  void Visit(const char* name, T* value) {
    if (!r_.has(name)) return;
    if constexpr (std::is_enum_v<T>) {
      std::string text;
      r_.string(name, &text);
      if (!control::parse_enum(text, value)) {
        r_.fail(name, "'" + text + "' is not one of: " + control::enum_choices<T>());
      }
    } else {
      static_assert(control::HasSerialize<T>::value, "a nested parameter set needs Serialize");
      read_params(r_.section(name), value);
    }
  }

 private:
  YamlReader& r_;
};

template <class P>
void read_params(YamlReader r, P* params) {
  KeyNames keys;
  params->Serialize(&keys);
  r.allow_only(keys.names);
  ParamReader in(r);
  params->Serialize(&in);
}

sim::Scenario read_scenario(const std::string& origin, const YAML::Node& root) {
  sim::Scenario s = sim::paper_scenario();
  if (root.IsNull()) return s;  // an empty document: the paper's scenario
  YamlReader r(origin, "", root);
  r.allow_only({"scenario", "duration", "control_period", "model", "model_error", "plant", "disturbance",
                "reference", "initial_state", "observer", "controller", "metrics"});
  if (r.has("scenario")) {
    r.string("scenario", &s.name);
    if (s.name.empty()) r.fail("scenario", "the name must not be empty");
  }
  r.number("duration", &s.duration);
  r.number("control_period", &s.control_period);
  if (r.has("model")) read_model(r.section("model"), &s.model);
  if (r.has("model_error")) {
    YamlReader me = r.section("model_error");
    me.allow_only({"mass_scale", "inertia_scale", "external_force"});
    me.number("mass_scale", &s.model_error.mass_scale);
    me.number("inertia_scale", &s.model_error.inertia_scale);
    read_signal(me, "external_force", &s.model_error.external_force);
  }
  if (r.has("plant")) {
    YamlReader pl = r.section("plant");
    pl.allow_only({"substeps", "actuator_limit"});
    pl.integer("substeps", &s.plant.substeps, std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
    if (pl.has("actuator_limit")) {
      const YAML::Node lim = pl.raw("actuator_limit");
      if (lim.IsScalar() && lim.Tag() != "!" && lim.Scalar() == "none") {
        s.plant.actuator_limit = VectorN::Constant(std::numeric_limits<double>::infinity());
      } else if (lim.IsSequence()) {
        read_numbers(pl, "actuator_limit", kDof, s.plant.actuator_limit);
      } else {
        pl.fail("actuator_limit", "expected 'none' or a list of 8 positive numbers, got " + node_kind(lim));
      }
    }
  }
  read_signal(r, "disturbance", &s.disturbance);
  read_signal(r, "reference", &s.reference);
  if (r.has("initial_state")) {
    YamlReader is = r.section("initial_state");
    is.allow_only({"eta", "eta_dot", "delta_hat"});
    read_numbers(is, "eta", kDof, s.initial.eta);
    read_numbers(is, "eta_dot", kDof, s.initial.eta_dot);
    read_numbers(is, "delta_hat", kDof, s.initial.delta_hat);
  }
  if (r.has("observer")) read_params(r.section("observer"), &s.observer);
  if (r.has("controller")) read_params(r.section("controller"), &s.controller);
  if (r.has("metrics")) read_params(r.section("metrics"), &s.metrics);
  r.finish();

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

void emit_vector(YAML::Emitter& out, const double* values, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << shortest_number(values[i]);
  out << YAML::EndSeq;
}

void emit_signal(YAML::Emitter& out, const sim::Signal& signal) {
  out << YAML::BeginSeq;
  for (int i = 0; i < kDof; ++i) {
    const auto& terms = signal.terms()[static_cast<std::size_t>(i)];
    if (terms.empty()) {
      out << shortest_number(signal.constant_part()[i]) << YAML::Comment(dynamics::kCoordinateNames[i]);
      continue;
    }
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "constant" << YAML::Value
        << shortest_number(signal.constant_part()[i]) << YAML::Key << "terms" << YAML::Value << YAML::BeginSeq;
    for (const sim::SignalTerm& t : terms) {
      out << YAML::BeginMap << YAML::Key << "amplitude" << YAML::Value << shortest_number(t.amplitude)
          << YAML::Key << "omega" << YAML::Value << shortest_number(t.omega) << YAML::Key << "phase"
          << YAML::Value << shortest_number(t.phase) << YAML::Key << "decay" << YAML::Value
          << shortest_number(t.decay) << YAML::EndMap;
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
  out << YAML::Key << key << YAML::Value << shortest_number(value);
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
  return read_scenario(origin_name, parse_yaml_text(text, origin_name));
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
