#pragma once
/// @file
/// Everything one closed-loop run needs, as plain data (docs/algorithm.md §2 and §6). The defaults
/// are the paper's §5 scenario ("paper mode": true model = nominal model, no external force,
/// the paper's disturbance injected in acceleration space); `paper_scenario()` returns them.
/// common/config reads and writes this struct as YAML, key for key.

#include <string>
#include <vector>

#include "common/control/params.h"
#include "common/dynamics/model.h"
#include "common/dynamics/plant.h"
#include "common/sim/signal.h"

namespace skyarm::sim {

/// Model-error mode (docs/algorithm.md §1): the true plant differs from the nominal model the
/// observer and controllers use. The defaults are no error (paper mode).
struct ModelError {
  double mass_scale = 1.0;     ///< true masses = nominal * mass_scale
  double inertia_scale = 1.0;  ///< true inertias = nominal * inertia_scale
  Signal external_force;       ///< f(t), generalized force added on the true plant (N, N m)
  bool is_none() const {
    return mass_scale == 1.0 && inertia_scale == 1.0 && external_force == Signal();
  }
};

/// Initial condition at t0 = 0 (docs/algorithm.md §2 (reading): all zero).
struct InitialState {
  VectorN eta = VectorN::Zero();
  VectorN eta_dot = VectorN::Zero();
  VectorN delta_hat = VectorN::Zero();  ///< the observer's delta_hat(0); xi(0) = eta_dot(0)
};

/// Tolerance bands of docs/algorithm.md §7.
struct MetricTolerances {
  double tracking_band = 1e-2;  ///< on |w_i| (m or rad)
  double observer_band = 1e-2;  ///< on ||S|| and ||delta - delta_hat|| (m/s^2, rad/s^2)

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit("tracking_band", &tracking_band);
    a->Visit("observer_band", &observer_band);
  }
};

struct Scenario {
  std::string name = "paper";
  double duration = 20.0;         ///< s (the paper's figures)
  double control_period = 1e-3;   ///< h, s
  dynamics::ModelParams model;    ///< nominal model M0, C0, G0 (paper Table 1)
  ModelError model_error;
  dynamics::PlantOptions plant;   ///< RK4 sub-steps, actuator limits (off)
  Signal disturbance = paper_disturbance();  ///< delta_inj(t), acceleration units
  Signal reference = paper_reference();      ///< eta_d(t)
  InitialState initial;
  control::ObserverParams observer;
  control::ControllerParams controller;
  MetricTolerances metrics;

  /// Number of control periods: K = round(duration / h); the run records k = 0..K.
  long num_periods() const;
  /// The true plant's parameters: the nominal ones scaled by model_error.
  dynamics::ModelParams true_model_params() const;

  /// Throws dynamics::ValidationError naming the dotted key, the value and the rule: duration and
  /// control period finite and > 0 with duration >= control period and duration / h within
  /// 1e-9 of an integer; every part's own validate() (model, scaled model, plant options,
  /// signals, observer, controller); initial state finite; tolerance bands finite and > 0.
  void validate() const;

  /// Non-fatal findings: the params' parity warnings, sigma below the injected disturbance's
  /// derivative bound (under model error the total disturbance also holds model terms that
  /// no bound covers: said so), and observer.phi != controller.phi (docs/algorithm.md §3 says the
  /// boundary layer is shared).
  std::vector<std::string> warnings() const;
};

/// The paper's §5 scenario: the defaults above.
Scenario paper_scenario();

}  // namespace skyarm::sim
