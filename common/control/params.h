#pragma once
/// @file
/// Parameters of the observer and the controllers, validated at construction against
/// docs/algorithm.md §5. A violated rule throws dynamics::ValidationError
/// (common/dynamics/validation_error.h, a std::invalid_argument) carrying the key, the value and
/// the rule; its message is `controller.Tc2 = -1: must be > 0`. The paper's parity
/// conditions on exponents are not needed with sig^a; they are returned as warnings.
///
/// Each parameter set declares its keys once, in `Serialize(Archive*)` (the scenario file's
/// names, in its order), in the manner of Drake's `Serialize`/`DRAKE_NVP`: the scenario loader,
/// the scenario emitter (and with it the effective configuration every process publishes), the
/// simulator's summary.json and the recorder's metadata all walk it. An archive offers
///     void Visit(const char* name, double* value);
///     template <class E> void Visit(const char* name, E* value);   // an enum: EnumNames<E>
///     template <class P> void Visit(const char* name, P* nested);  // a set with Serialize
/// and writing archives are given a copy.

#include <array>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace skyarm::control {

/// How the observer obtains the acceleration it needs for S (docs/algorithm.md §3).
enum class ObserverMode {
  kMeasuredAcceleration,  ///< (a) the state carries a measured eta_ddot
  kDifferentiation,       ///< (b) S is the backward difference of z over one period
};

/// The spelling of each value of an enum parameter (specialised below).
template <class E>
struct EnumNames;

/// `value`'s spelling; "?" for a value outside the list.
template <class E>
const char* enum_name(E value) {
  for (const auto& [v, name] : EnumNames<E>::kValues) {
    if (v == value) return name;
  }
  return "?";
}
/// The value spelled `text`; false (and `*out` untouched) if none is.
template <class E>
bool parse_enum(const std::string& text, E* out) {
  for (const auto& [v, name] : EnumNames<E>::kValues) {
    if (text == name) {
      *out = v;
      return true;
    }
  }
  return false;
}
/// "a, b": the spellings, for an error message.
template <class E>
std::string enum_choices() {
  std::string s;
  for (const auto& [v, name] : EnumNames<E>::kValues) s += (s.empty() ? "" : ", ") + std::string(name);
  return s;
}

template <>
struct EnumNames<ObserverMode> {
  static constexpr std::array<std::pair<ObserverMode, const char*>, 2> kValues{
      {{ObserverMode::kMeasuredAcceleration, "measured_acceleration"},
       {ObserverMode::kDifferentiation, "differentiation"}}};
};

/// A type with `template <class A> void Serialize(A*)`: visited as a nested section.
template <class T, class = void>
struct HasSerialize : std::false_type {};
template <class T>
struct HasSerialize<T, std::void_t<decltype(std::declval<T&>().Serialize(static_cast<int*>(nullptr)))>>
    : std::true_type {};

struct ObserverParams {
  double Tc1 = 8.0;    ///< predefined time, s
  double p1 = 2.0;     ///< l = p1 / q1 in (0, 1)
  double q1 = 3.0;
  double mu = 1.0;
  double sigma = 2.0;  ///< must bound ||delta_dot|| for the guarantee
  double k = 0.4;
  double phi = 0.1;    ///< Sat boundary layer (shared with the controllers)
  ObserverMode mode = ObserverMode::kMeasuredAcceleration;

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit("Tc1", &Tc1);
    a->Visit("p1", &p1);
    a->Visit("q1", &q1);
    a->Visit("mu", &mu);
    a->Visit("sigma", &sigma);
    a->Visit("k", &k);
    a->Visit("phi", &phi);
    a->Visit("mode", &mode);
  }

  double l() const { return p1 / q1; }
  /// Throws dynamics::ValidationError (prefix names the YAML section, e.g. "observer").
  void validate(const std::string& prefix = "observer") const;
  /// Parity warnings (p1 even, q1 odd) and, when `delta_dot_bound` >= 0 is known,
  /// `sigma` below it.
  std::vector<std::string> warnings(const std::string& prefix = "observer",
                                    double delta_dot_bound = -1.0) const;
};

/// Adaptive gain rho(t) of AFTSMC and PT-AFTSMC (docs/algorithm.md §4).
struct AdaptiveGainParams {
  double rho0 = 1.0;
  double rho_a = 0.5;
  double rho_b = 5.0;
  double d = 1.0;
  double k1 = 2.0;
  double k2 = 4.0;
  double epsilon = 2.5;

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit("rho0", &rho0);
    a->Visit("rho_a", &rho_a);
    a->Visit("rho_b", &rho_b);
    a->Visit("d", &d);
    a->Visit("k1", &k1);
    a->Visit("k2", &k2);
    a->Visit("epsilon", &epsilon);
  }
  void validate(const std::string& prefix = "controller.adaptive") const;
};

/// What the controller subtracts to cancel the disturbance (docs/algorithm.md §4).
enum class Compensation {
  kEstimatePlusResidual,  ///< delta_c = delta_hat + S (the paper's u1; default)
  kEstimate,              ///< delta_c = delta_hat (conventional)
};

template <>
struct EnumNames<Compensation> {
  static constexpr std::array<std::pair<Compensation, const char*>, 2> kValues{
      {{Compensation::kEstimatePlusResidual, "estimate_plus_residual"}, {Compensation::kEstimate, "estimate"}}};
};

/// Parameters of all three laws; each law reads the ones it uses.
struct ControllerParams {
  // FTSMC / AFTSMC surface S2 and reaching law.
  double lambda1 = 10.0;
  double lambda2 = 8.0;
  double m = 5.0;  ///< r1 = m / n in (1, 2)
  double n = 3.0;
  double p = 1.0;  ///< r0 = p / q in (0, 1)
  double q = 3.0;
  double c1 = 1.0;  ///< FTSMC switching gain
  double c2 = 0.2;
  double c3 = 0.2;
  // PT-AFTSMC.
  double Tc2 = 8.0;  ///< reaching time bound, s
  double Tc3 = 2.0;  ///< sliding time bound, s
  double m2 = 2.0;   ///< r = m2 / n2 in (0, 1)
  double n2 = 3.0;
  double p2 = 2.0;   ///< chi = p2 / q2 in (0, 1)
  double q2 = 3.0;
  double nu = 0.4;
  // Shared.
  double phi = 0.1;     ///< Sat boundary layer
  double eps_s = 1e-3;  ///< nonsingular continuation radius
  Compensation compensation = Compensation::kEstimatePlusResidual;
  AdaptiveGainParams adaptive;

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit("lambda1", &lambda1);
    a->Visit("lambda2", &lambda2);
    a->Visit("m", &m);
    a->Visit("n", &n);
    a->Visit("p", &p);
    a->Visit("q", &q);
    a->Visit("c1", &c1);
    a->Visit("c2", &c2);
    a->Visit("c3", &c3);
    a->Visit("Tc2", &Tc2);
    a->Visit("Tc3", &Tc3);
    a->Visit("m2", &m2);
    a->Visit("n2", &n2);
    a->Visit("p2", &p2);
    a->Visit("q2", &q2);
    a->Visit("nu", &nu);
    a->Visit("phi", &phi);
    a->Visit("eps_s", &eps_s);
    a->Visit("compensation", &compensation);
    a->Visit("adaptive", &adaptive);
  }

  /// PT-AFTSMC's settling bound Tc2 + Tc3 (s after its t0): the promise's deadline.
  double settling_bound() const { return Tc2 + Tc3; }
  double r1() const { return m / n; }
  double r0() const { return p / q; }
  double r() const { return m2 / n2; }
  double chi() const { return p2 / q2; }
  void validate(const std::string& prefix = "controller") const;
  /// Parity warnings: m, n, p, q odd; m2, p2 even; n2, q2 odd.
  std::vector<std::string> warnings(const std::string& prefix = "controller") const;
};

}  // namespace skyarm::control
