#include "common/sim/output.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <type_traits>

namespace skyarm::sim {

namespace {

using nlohmann::json;

const char* const kVectorColumns[] = {"eta", "eta_d", "eta_dot", "eta_dot_d",
                                      "delta", "delta_hat", "S", "u"};

json optional_number(const std::optional<double>& value) {
  return value ? json(*value) : json(nullptr);
}

/// JSON has no infinity: a non-finite number is written as a string ("inf", "-inf", "nan").
json number(double value) {
  if (std::isfinite(value)) return value;
  if (std::isnan(value)) return "nan";
  return value > 0 ? "inf" : "-inf";
}

json vector_json(const VectorN& v) {
  json out = json::array();
  for (int i = 0; i < kDof; ++i) out.push_back(number(v[i]));
  return out;
}

/// A parameter set (its Serialize, control/params.h) as a JSON object.
class JsonParams {
 public:
  explicit JsonParams(json* out) : out_(out) {}
  void Visit(const char* name, double* value) { (*out_)[name] = *value; }
  template <class T>
  void Visit(const char* name, T* value) {
    if constexpr (std::is_enum_v<T>) {
      (*out_)[name] = control::enum_name(*value);
    } else {
      JsonParams nested(&(*out_)[name]);
      value->Serialize(&nested);
    }
  }

 private:
  json* out_;
};

template <class P>
json params_json(P params) {
  json out = json::object();
  JsonParams archive(&out);
  params.Serialize(&archive);
  return out;
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

std::string csv_header() {
  std::string header = "t";
  for (const char* column : kVectorColumns) {
    for (int i = 0; i < kDof; ++i) {
      header += ',';
      header += column;
      header += '_';
      header += dynamics::kCoordinateNames[i];
    }
  }
  header += ",rho,surface_norm,saturated";
  return header;
}

void write_csv(const std::string& path, const std::vector<StepRecord>& records, int stride, int digits) {
  if (stride < 1) throw std::invalid_argument("csv stride = " + std::to_string(stride) + ": must be >= 1");
  if (digits < 1 || digits > kExactCsvDigits) {
    throw std::invalid_argument("csv digits = " + std::to_string(digits) + ": must be in 1..17");
  }
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "w"));
  if (!file) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  std::FILE* f = file.get();
  std::fprintf(f, "%s\n", csv_header().c_str());
  for (std::size_t k = 0; k < records.size(); ++k) {
    if (k % static_cast<std::size_t>(stride) != 0 && k + 1 != records.size()) continue;
    const StepRecord& r = records[k];
    std::fprintf(f, "%.*g", digits, r.t);
    for (const VectorN* v : {&r.eta, &r.eta_d, &r.eta_dot, &r.eta_dot_d, &r.delta, &r.delta_hat,
                             &r.S, &r.u}) {
      for (int i = 0; i < kDof; ++i) std::fprintf(f, ",%.*g", digits, (*v)[i]);
    }
    std::fprintf(f, ",%.*g,%.*g,%d\n", digits, r.rho, digits, r.surface_norm, r.saturated ? 1 : 0);
  }
  if (std::ferror(f) || std::fflush(f) != 0) {
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  }
}

json to_json(const Guarantee& g) {
  json out;
  out["name"] = g.name;
  out["quantity"] = g.quantity;
  out["deadline"] = g.deadline;
  out["band"] = g.band;
  out["verdict"] = to_string(g.verdict);
  if (g.verdict != Verdict::kNotEvaluated) {
    out["worst_after_deadline"] = g.worst_after_deadline;
    out["margin"] = g.margin;
  } else {
    out["worst_after_deadline"] = nullptr;
    out["margin"] = nullptr;
  }
  out["settled_at"] = optional_number(g.settled_at);
  return out;
}

json to_json(const RunMetrics& m) {
  json out;
  out["law"] = control::to_string(m.law);
  out["t0"] = m.t0;
  out["duration"] = m.duration;
  json coords = json::object();
  for (int i = 0; i < kDof; ++i) {
    const CoordinateMetrics& c = m.coordinates[i];
    coords[dynamics::kCoordinateNames[i]] = {{"settling_time", optional_number(c.settling_time)},
                                             {"iae", c.iae},
                                             {"ise", c.ise},
                                             {"peak_abs_u", c.peak_abs_u}};
  }
  out["coordinates"] = coords;
  out["overall"] = {{"tracking_settling_time", optional_number(m.tracking_settling_time)},
                    {"iae", m.iae},
                    {"ise", m.ise},
                    {"peak_abs_u", m.peak_abs_u},
                    {"control_energy", m.control_energy},
                    {"chattering", m.chattering},
                    {"saturated_steps", m.saturated_steps},
                    {"final_tracking_error", m.final_tracking_error}};
  out["observer"] = {{"S_settling_time", optional_number(m.observer_S_settling_time)},
                     {"error_settling_time", optional_number(m.observer_error_settling_time)},
                     {"final_error", m.final_observer_error},
                     {"max_disturbance_rate", m.max_disturbance_rate}};
  json guarantees = json::array();
  guarantees.push_back(to_json(m.observer_guarantee));
  if (m.pt_guarantee) guarantees.push_back(to_json(*m.pt_guarantee));
  out["guarantees"] = guarantees;
  out["diverged"] = m.diverged_at.has_value();
  out["diverged_at"] = m.diverged_at ? json(*m.diverged_at) : json(nullptr);
  out["aftsmc_settling_bound"] =
      m.aftsmc_settling_bound ? number(*m.aftsmc_settling_bound) : json(nullptr);
  return out;
}

json to_json(const Signal& signal) {
  json out = json::array();
  for (int i = 0; i < kDof; ++i) {
    json terms = json::array();
    for (const SignalTerm& t : signal.terms()[i]) {
      terms.push_back({{"amplitude", t.amplitude}, {"omega", t.omega}, {"phase", t.phase},
                       {"decay", t.decay}});
    }
    out.push_back({{"constant", signal.constant_part()[i]}, {"terms", terms}});
  }
  return out;
}

json to_json(const Scenario& s) {
  json out;
  out["scenario"] = s.name;
  out["duration"] = s.duration;
  out["control_period"] = s.control_period;
  const dynamics::ModelParams& mp = s.model;
  out["model"] = {{"gravity", mp.gravity},
                  {"airframe_mass", mp.airframe_mass},
                  {"airframe_inertia", {mp.airframe_inertia[0], mp.airframe_inertia[1], mp.airframe_inertia[2]}},
                  {"link_mass", mp.link_mass},
                  {"link_length", mp.link_length}};
  json link_inertia = json::array();
  for (const Eigen::Vector3d& I : mp.link_inertia) link_inertia.push_back({I[0], I[1], I[2]});
  out["model"]["link_inertia"] = link_inertia;
  out["model_error"] = {{"mass_scale", s.model_error.mass_scale},
                        {"inertia_scale", s.model_error.inertia_scale},
                        {"external_force", to_json(s.model_error.external_force)}};
  bool limited = false;
  for (int i = 0; i < kDof; ++i) limited = limited || std::isfinite(s.plant.actuator_limit[i]);
  out["plant"] = {{"substeps", s.plant.substeps},
                  {"actuator_limit", limited ? vector_json(s.plant.actuator_limit) : json("none")}};
  out["disturbance"] = to_json(s.disturbance);
  out["reference"] = to_json(s.reference);
  out["initial_state"] = {{"eta", vector_json(s.initial.eta)},
                          {"eta_dot", vector_json(s.initial.eta_dot)},
                          {"delta_hat", vector_json(s.initial.delta_hat)}};
  out["observer"] = params_json(s.observer);
  out["controller"] = params_json(s.controller);
  out["metrics"] = params_json(s.metrics);
  out["disturbance_derivative_bound"] = s.disturbance.derivative_norm_bound();
  return out;
}

json summary_json(const Scenario& scenario, const std::string& scenario_yaml,
                  const std::vector<RunMetrics>& runs,
                  const std::vector<double>& real_time_factors) {
  json out;
  // Every number's unit (docs/metrics.md): keys by name, wherever they appear.
  out["schema"] = "docs/metrics.md";
  out["units"] = {{"t0", "s (sim time)"},
                  {"duration", "s"},
                  {"deadline", "s (sim time)"},
                  {"settling_time", "s (sim time)"},
                  {"settled_at", "s (sim time)"},
                  {"diverged_at", "s (sim time)"},
                  {"tracking_settling_time", "s (sim time)"},
                  {"S_settling_time", "s (sim time)"},
                  {"error_settling_time", "s (sim time)"},
                  {"iae", "m*s (x, y, z) or rad*s (angles, joints); overall: their sum"},
                  {"ise", "m^2*s or rad^2*s; overall: their sum"},
                  {"peak_abs_u", "N (forces) or N*m (torques)"},
                  {"control_energy", "N^2*s (forces and torques mixed)"},
                  {"chattering", "N (total variation of the command, mixed)"},
                  {"final_tracking_error", "m or rad (max_i |w_i|)"},
                  {"final_error", "m/s^2, rad/s^2 (||delta - delta_hat||)"},
                  {"max_disturbance_rate", "m/s^3, rad/s^3"},
                  {"band, worst_after_deadline, margin", "the unit of the guarantee's quantity"},
                  {"real_time_factor", "sim s per wall s"},
                  {"saturated_steps", "count"}};
  out["scenario"] = to_json(scenario);
  out["scenario_yaml"] = scenario_yaml;
  json laws = json::object();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    json m = to_json(runs[i]);
    if (i < real_time_factors.size()) m["real_time_factor"] = number(real_time_factors[i]);
    laws[control::to_string(runs[i].law)] = m;
  }
  out["runs"] = laws;
  out["warnings"] = scenario.warnings();
  return out;
}

void write_json(const std::string& path, const json& value) {
  std::ofstream file(path);
  if (!file) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  file << value.dump(2) << "\n";
  file.flush();
  if (!file) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
}

}  // namespace skyarm::sim
