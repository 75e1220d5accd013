#include "common/config/scenario_loader.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "common/config/config_file.h"
#include "common/dynamics/validation_error.h"

namespace skyarm::config {

namespace {

using dynamics::kDof;
using dynamics::VectorN;

std::string join(std::initializer_list<const char*> keys) {
  std::string out;
  for (const char* k : keys) {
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
  void expect_map(const YAML::Node& node, const std::string& key,
                  std::initializer_list<const char*> allowed) const {
    if (!node.IsMap()) fail(key, "expected a mapping with keys {" + join(allowed) + "}, got " + kind_of(node));
    std::set<std::string> seen;
    for (const auto& entry : node) {
      if (!entry.first.IsScalar()) fail(key, "mapping keys must be plain names");
      const std::string name = entry.first.Scalar();
      bool known = false;
      for (const char* a : allowed) known = known || name == a;
      if (!known) fail(child_key(key, name), "unknown key; valid keys here: " + join(allowed));
      if (!seen.insert(name).second) fail(child_key(key, name), "duplicate key");
    }
  }

  double number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, "expected a number, got " + kind_of(node));
    const std::string& text = node.Scalar();
    if (node.Tag() == "!") fail(key, "expected a number, got the quoted string \"" + text + "\"");
    static const char* const kNonFinite[] = {".nan", ".NaN", ".NAN", ".inf", ".Inf", ".INF",
                                             "+.inf", "+.Inf", "+.INF", "-.inf", "-.Inf", "-.INF"};
    for (const char* nf : kNonFinite) {
      if (text == nf) fail(key, "'" + text + "' is not a finite number");
    }
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size()) {
      fail(key, "expected a number, got '" + text + "'");
    }
    if (!std::isfinite(value) || errno == ERANGE) {
      fail(key, "'" + text + "' is not a finite double");
    }
    return value;
  }

  int integer(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Tag() == "!") fail(key, "expected an integer, got " + kind_of(node));
    const std::string& text = node.Scalar();
    errno = 0;
    char* end = nullptr;
    const long value = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || end != text.c_str() + text.size()) {
      fail(key, "expected an integer, got '" + text + "'");
    }
    if (errno == ERANGE || value > std::numeric_limits<int>::max() ||
        value < std::numeric_limits<int>::min()) {
      fail(key, "integer '" + text + "' out of range");
    }
    return static_cast<int>(value);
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

void read_observer(const Reader& r, const YAML::Node& node, control::ObserverParams* o) {
  const std::string sec = "observer";
  r.expect_map(node, sec, {"Tc1", "p1", "q1", "mu", "sigma", "k", "phi", "mode"});
  r.opt_number(node, sec, "Tc1", &o->Tc1);
  r.opt_number(node, sec, "p1", &o->p1);
  r.opt_number(node, sec, "q1", &o->q1);
  r.opt_number(node, sec, "mu", &o->mu);
  r.opt_number(node, sec, "sigma", &o->sigma);
  r.opt_number(node, sec, "k", &o->k);
  r.opt_number(node, sec, "phi", &o->phi);
  if (node["mode"].IsDefined()) {
    const std::string mode = r.string(node["mode"], "observer.mode");
    if (mode == "measured_acceleration") {
      o->mode = control::ObserverMode::kMeasuredAcceleration;
    } else if (mode == "differentiation") {
      o->mode = control::ObserverMode::kDifferentiation;
    } else {
      r.fail("observer.mode", "'" + mode + "' is not one of: measured_acceleration, differentiation");
    }
  }
}

void read_controller(const Reader& r, const YAML::Node& node, control::ControllerParams* c) {
  const std::string sec = "controller";
  r.expect_map(node, sec, {"lambda1", "lambda2", "m", "n", "p", "q", "c1", "c2", "c3", "Tc2",
                           "Tc3", "m2", "n2", "p2", "q2", "nu", "phi", "eps_s", "compensation",
                           "adaptive"});
  r.opt_number(node, sec, "lambda1", &c->lambda1);
  r.opt_number(node, sec, "lambda2", &c->lambda2);
  r.opt_number(node, sec, "m", &c->m);
  r.opt_number(node, sec, "n", &c->n);
  r.opt_number(node, sec, "p", &c->p);
  r.opt_number(node, sec, "q", &c->q);
  r.opt_number(node, sec, "c1", &c->c1);
  r.opt_number(node, sec, "c2", &c->c2);
  r.opt_number(node, sec, "c3", &c->c3);
  r.opt_number(node, sec, "Tc2", &c->Tc2);
  r.opt_number(node, sec, "Tc3", &c->Tc3);
  r.opt_number(node, sec, "m2", &c->m2);
  r.opt_number(node, sec, "n2", &c->n2);
  r.opt_number(node, sec, "p2", &c->p2);
  r.opt_number(node, sec, "q2", &c->q2);
  r.opt_number(node, sec, "nu", &c->nu);
  r.opt_number(node, sec, "phi", &c->phi);
  r.opt_number(node, sec, "eps_s", &c->eps_s);
  if (node["compensation"].IsDefined()) {
    const std::string comp = r.string(node["compensation"], "controller.compensation");
    if (comp == "estimate_plus_residual") {
      c->compensation = control::Compensation::kEstimatePlusResidual;
    } else if (comp == "estimate") {
      c->compensation = control::Compensation::kEstimate;
    } else {
      r.fail("controller.compensation", "'" + comp + "' is not one of: estimate_plus_residual, estimate");
    }
  }
  const YAML::Node a = node["adaptive"];
  if (a.IsDefined()) {
    const std::string asec = "controller.adaptive";
    r.expect_map(a, asec, {"rho0", "rho_a", "rho_b", "d", "k1", "k2", "epsilon"});
    r.opt_number(a, asec, "rho0", &c->adaptive.rho0);
    r.opt_number(a, asec, "rho_a", &c->adaptive.rho_a);
    r.opt_number(a, asec, "rho_b", &c->adaptive.rho_b);
    r.opt_number(a, asec, "d", &c->adaptive.d);
    r.opt_number(a, asec, "k1", &c->adaptive.k1);
    r.opt_number(a, asec, "k2", &c->adaptive.k2);
    r.opt_number(a, asec, "epsilon", &c->adaptive.epsilon);
  }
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
  if (root["observer"].IsDefined()) read_observer(r, root["observer"], &s.observer);
  if (root["controller"].IsDefined()) read_controller(r, root["controller"], &s.controller);
  if (const YAML::Node mt = root["metrics"]; mt.IsDefined()) {
    r.expect_map(mt, "metrics", {"tracking_band", "observer_band"});
    r.opt_number(mt, "metrics", "tracking_band", &s.metrics.tracking_band);
    r.opt_number(mt, "metrics", "observer_band", &s.metrics.observer_band);
  }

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

  const control::ObserverParams& o = s.observer;
  out << YAML::Key << "observer" << YAML::Value << YAML::BeginMap;
  kv(out, "Tc1", o.Tc1);
  kv(out, "p1", o.p1);
  kv(out, "q1", o.q1);
  kv(out, "mu", o.mu);
  kv(out, "sigma", o.sigma);
  kv(out, "k", o.k);
  kv(out, "phi", o.phi);
  kv(out, "mode", o.mode == control::ObserverMode::kMeasuredAcceleration ? "measured_acceleration"
                                                                         : "differentiation");
  out << YAML::EndMap;

  const control::ControllerParams& c = s.controller;
  out << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
  kv(out, "lambda1", c.lambda1);
  kv(out, "lambda2", c.lambda2);
  kv(out, "m", c.m);
  kv(out, "n", c.n);
  kv(out, "p", c.p);
  kv(out, "q", c.q);
  kv(out, "c1", c.c1);
  kv(out, "c2", c.c2);
  kv(out, "c3", c.c3);
  kv(out, "Tc2", c.Tc2);
  kv(out, "Tc3", c.Tc3);
  kv(out, "m2", c.m2);
  kv(out, "n2", c.n2);
  kv(out, "p2", c.p2);
  kv(out, "q2", c.q2);
  kv(out, "nu", c.nu);
  kv(out, "phi", c.phi);
  kv(out, "eps_s", c.eps_s);
  kv(out, "compensation", c.compensation == control::Compensation::kEstimatePlusResidual
                              ? "estimate_plus_residual"
                              : "estimate");
  out << YAML::Key << "adaptive" << YAML::Value << YAML::BeginMap;
  kv(out, "rho0", c.adaptive.rho0);
  kv(out, "rho_a", c.adaptive.rho_a);
  kv(out, "rho_b", c.adaptive.rho_b);
  kv(out, "d", c.adaptive.d);
  kv(out, "k1", c.adaptive.k1);
  kv(out, "k2", c.adaptive.k2);
  kv(out, "epsilon", c.adaptive.epsilon);
  out << YAML::EndMap << YAML::EndMap;

  out << YAML::Key << "metrics" << YAML::Value << YAML::BeginMap;
  kv(out, "tracking_band", s.metrics.tracking_band);
  kv(out, "observer_band", s.metrics.observer_band);
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace skyarm::config
