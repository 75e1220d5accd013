#include "common/sim/scenario.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/dynamics/validation_error.h"

namespace skyarm::sim {

namespace {

[[noreturn]] void fail(const std::string& key, double value, const std::string& rule,
                       const std::string& label = "") {
  std::ostringstream text;
  text.precision(17);
  text << value;
  throw dynamics::ValidationError(key, text.str(), rule, label);
}

void require_finite(const std::string& key, const VectorN& v) {
  for (int i = 0; i < kDof; ++i) {
    if (!std::isfinite(v[i])) {
      fail(key + "[" + std::to_string(i) + "]", v[i], "must be finite", dynamics::kCoordinateNames[i]);
    }
  }
}

}  // namespace

long Scenario::num_periods() const { return std::lround(duration / control_period); }

dynamics::ModelParams Scenario::true_model_params() const {
  return model.scaled(model_error.mass_scale, model_error.inertia_scale);
}

void Scenario::validate() const {
  if (!std::isfinite(duration) || duration <= 0.0) fail("duration", duration, "must be finite and > 0");
  if (!std::isfinite(control_period) || control_period <= 0.0) {
    fail("control_period", control_period, "must be finite and > 0");
  }
  if (duration < control_period) fail("duration", duration, "must be >= control_period");
  const double periods = duration / control_period;
  if (std::abs(periods - std::round(periods)) > 1e-9 * std::max(1.0, periods)) {
    fail("duration", duration, "must be an integer multiple of control_period");
  }
  model.validate();
  if (!std::isfinite(model_error.mass_scale) || model_error.mass_scale <= 0.0) {
    fail("model_error.mass_scale", model_error.mass_scale, "must be finite and > 0");
  }
  if (!std::isfinite(model_error.inertia_scale) || model_error.inertia_scale <= 0.0) {
    fail("model_error.inertia_scale", model_error.inertia_scale, "must be finite and > 0");
  }
  true_model_params().validate();
  model_error.external_force.validate("model_error.external_force");
  plant.validate();
  disturbance.validate("disturbance");
  reference.validate("reference");
  require_finite("initial_state.eta", initial.eta);
  require_finite("initial_state.eta_dot", initial.eta_dot);
  require_finite("initial_state.delta_hat", initial.delta_hat);
  observer.validate("observer");
  controller.validate("controller");
  if (!std::isfinite(metrics.tracking_band) || metrics.tracking_band <= 0.0) {
    fail("metrics.tracking_band", metrics.tracking_band, "must be finite and > 0");
  }
  if (!std::isfinite(metrics.observer_band) || metrics.observer_band <= 0.0) {
    fail("metrics.observer_band", metrics.observer_band, "must be finite and > 0");
  }
}

std::vector<std::string> Scenario::warnings() const {
  std::vector<std::string> out = observer.warnings("observer", disturbance.derivative_norm_bound());
  for (std::string& w : controller.warnings("controller")) out.push_back(std::move(w));
  if (!model_error.is_none()) {
    out.push_back(
        "model_error is set: the total disturbance also holds (I - M0 M^-1) terms and f(t); "
        "observer.sigma is only checked against the injected disturbance's derivative bound, "
        "so the observer's predefined-time guarantee is not assured");
  }
  if (observer.phi != controller.phi) {
    std::ostringstream msg;
    msg << "observer.phi = " << observer.phi << " differs from controller.phi = "
        << controller.phi << " (docs/algorithm.md §3: the Sat boundary layer is shared)";
    out.push_back(msg.str());
  }
  return out;
}

Scenario paper_scenario() { return Scenario{}; }

}  // namespace skyarm::sim
