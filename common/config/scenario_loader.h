#pragma once
/// @file
/// Scenario YAML <-> sim::Scenario, strict: validated as it is read, and every error names
/// the file, the dotted key and the value (docs/algorithm.md §5).
///
/// The file mirrors the struct, section for section:
///
///     scenario: <name>            duration: <s>            control_period: <s>
///     model:        gravity, airframe_mass, airframe_inertia[3], link_mass[2], link_length[2],
///                   link_inertia[2][3]
///     model_error:  mass_scale, inertia_scale, external_force (signal)
///     plant:        substeps, actuator_limit (none | [8])
///     disturbance:  signal          reference: signal
///     initial_state: eta[8], eta_dot[8], delta_hat[8]
///     observer:     control::ObserverParams      } the keys each Serialize() declares, in
///     controller:   control::ControllerParams    } its order (adaptive: a nested section):
///     metrics:      sim::MetricTolerances        } read and written from that one list
///
/// A signal is a sequence of 8 coordinates (x y z phi theta psi q1 q2); each is a number (a
/// constant) or a map {constant: c, terms: [{amplitude, omega, phase, decay}, ..]} meaning
/// c + sum a cos(omega t + phase) exp(-decay t); amplitude and omega are required in a term,
/// phase and decay default to 0, constant to 0.
///
/// Rules (config::YamlReader's, as for every configuration file): an omitted key takes the
/// paper's default (sim::paper_scenario()); an unknown key, a key given twice, a wrong type, a
/// vector of the wrong length, a non-finite number (.nan, .inf) or a value the params' validate()
/// rejects is a ConfigError(file, dotted.key, problem). A present but empty (null) number or list
/// is a type error, not "use the default"; an empty section (`observer:` alone) is its defaults.

#include <string>

#include "common/config/config_error.h"
#include "common/sim/scenario.h"

namespace skyarm::config {

/// Reads and validates `path`. Throws ConfigError, also when the path is missing, a directory,
/// empty or cut off mid-line (config_file.h): a file never silently means "the defaults".
sim::Scenario load_scenario(const std::string& path);

/// Same, from text; `origin_name` stands for the file in errors. Empty text is the paper's
/// scenario (the file rules of config_file.h do not apply to text).
sim::Scenario load_scenario_from_string(const std::string& text, const std::string& origin_name);

/// Every key of the scenario, in the layout above, with numbers printed to round-trip exactly
/// (the shortest text that round-trips, at most 17 significant digits): load_scenario_from_string(
/// emit_scenario_yaml(s)) reproduces s exactly.
std::string emit_scenario_yaml(const sim::Scenario& scenario);

}  // namespace skyarm::config
