#include "common/sim/signal.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "common/dynamics/validation_error.h"

namespace skyarm::sim {

Signal::Signal(const VectorN& constant, Terms terms)
    : constant_(constant), terms_(std::move(terms)) {
  index_terms();
}

Signal Signal::constant(const VectorN& value) { return Signal(value, Terms{}); }

void Signal::index_terms() {
  for (int i = 0; i < kDof; ++i) {
    for (const SignalTerm& term : terms_[i]) {
      TermRef ref{term.amplitude, term.omega, term.decay, i, -1, -1};
      for (std::size_t w = 0; w < waves_.size(); ++w) {
        if (waves_[w].omega == term.omega && waves_[w].phase == term.phase) ref.wave = static_cast<int>(w);
      }
      if (ref.wave < 0) {
        ref.wave = static_cast<int>(waves_.size());
        waves_.push_back({term.omega, term.phase});
      }
      if (term.decay != 0.0) {
        for (std::size_t d = 0; d < decays_.size(); ++d) {
          if (decays_[d] == term.decay) ref.decay_index = static_cast<int>(d);
        }
        if (ref.decay_index < 0) {
          ref.decay_index = static_cast<int>(decays_.size());
          decays_.push_back(term.decay);
        }
      }
      refs_.push_back(ref);
    }
  }
}

namespace {
/// exp(-l t), 1 for a zero decay (exp(-0 t) = 1 exactly for finite t).
inline double damping(double decay, double t) { return decay == 0.0 ? 1.0 : std::exp(-decay * t); }
/// sin and cos of one argument (libm; sincos: one glibc call for both).
inline double cosine(double x) { return std::cos(x); }
inline void sine_cosine(double x, double* s, double* c) { ::sincos(x, s, c); }
}  // namespace

void Signal::fill_tables(double t, double* s, double* c, double* e) const {
  const int nw = static_cast<int>(waves_.size());
  const int nd = static_cast<int>(decays_.size());
  for (int w = 0; w < nw; ++w) {
    const double x = waves_[w].omega * t + waves_[w].phase;
    if (s != nullptr) {
      sine_cosine(x, &s[w], &c[w]);
    } else {
      c[w] = cosine(x);
    }
  }
  for (int d = 0; d < nd; ++d) e[d] = std::exp(-decays_[d] * t);
}

VectorN Signal::value(double t) const {
  VectorN out = constant_;
  if (!shared()) {
    for (int i = 0; i < kDof; ++i) {
      for (const SignalTerm& term : terms_[i]) {
        out[i] += term.amplitude * cosine(term.omega * t + term.phase) * damping(term.decay, t);
      }
    }
    return out;
  }
  double c[kMaxShared];
  double e[kMaxShared];
  fill_tables(t, nullptr, c, e);
  for (const TermRef& r : refs_) {
    // a cos(.) exp(.), multiplied left to right as in the term-by-term formula.
    if (r.decay_index < 0) {
      out[r.coordinate] += r.amplitude * c[r.wave];
    } else {
      out[r.coordinate] += r.amplitude * c[r.wave] * e[r.decay_index];
    }
  }
  return out;
}

// d/dt [a cos(wt+ph) e^-lt] = a e^-lt (-w sin(wt+ph) - l cos(wt+ph))
VectorN Signal::first_derivative(double t) const {
  VectorN out = VectorN::Zero();
  if (!shared()) {
    for (int i = 0; i < kDof; ++i) {
      for (const SignalTerm& term : terms_[i]) {
        double sn, cs;
        sine_cosine(term.omega * t + term.phase, &sn, &cs);
        out[i] += term.amplitude * damping(term.decay, t) * (-term.omega * sn - term.decay * cs);
      }
    }
    return out;
  }
  double s[kMaxShared];
  double c[kMaxShared];
  double e[kMaxShared];
  fill_tables(t, s, c, e);
  for (const TermRef& r : refs_) {
    const double damp = r.decay_index < 0 ? 1.0 : e[r.decay_index];
    out[r.coordinate] += r.amplitude * damp * (-r.omega * s[r.wave] - r.decay * c[r.wave]);
  }
  return out;
}

// d2/dt2 [a cos(wt+ph) e^-lt] = a e^-lt ((l^2 - w^2) cos(wt+ph) + 2 l w sin(wt+ph))
VectorN Signal::second_derivative(double t) const {
  VectorN out = VectorN::Zero();
  if (!shared()) {
    for (int i = 0; i < kDof; ++i) {
      for (const SignalTerm& term : terms_[i]) {
        double sn, cs;
        sine_cosine(term.omega * t + term.phase, &sn, &cs);
        const double w = term.omega;
        const double l = term.decay;
        out[i] += term.amplitude * damping(l, t) * ((l * l - w * w) * cs + 2.0 * l * w * sn);
      }
    }
    return out;
  }
  double s[kMaxShared];
  double c[kMaxShared];
  double e[kMaxShared];
  fill_tables(t, s, c, e);
  for (const TermRef& r : refs_) {
    const double w = r.omega;
    const double l = r.decay;
    const double damp = r.decay_index < 0 ? 1.0 : e[r.decay_index];
    out[r.coordinate] += r.amplitude * damp * ((l * l - w * w) * c[r.wave] + 2.0 * l * w * s[r.wave]);
  }
  return out;
}

double Signal::derivative_norm_bound() const {
  double sum_sq = 0.0;
  for (int i = 0; i < kDof; ++i) {
    double bound_i = 0.0;
    for (const SignalTerm& term : terms_[i]) {
      bound_i += std::abs(term.amplitude) * std::hypot(term.omega, term.decay);
    }
    sum_sq += bound_i * bound_i;
  }
  return std::sqrt(sum_sq);
}

void Signal::validate(const std::string& prefix) const {
  auto fail = [&](const std::string& key, double value, const char* rule) {
    std::ostringstream text;
    text.precision(17);
    text << value;
    throw dynamics::ValidationError(key, text.str(), rule);
  };
  for (int i = 0; i < kDof; ++i) {
    const std::string coord = prefix + "[" + std::to_string(i) + "]";
    if (!std::isfinite(constant_[i])) fail(coord + ".constant", constant_[i], "must be finite");
    for (std::size_t j = 0; j < terms_[i].size(); ++j) {
      const SignalTerm& term = terms_[i][j];
      const std::string key = coord + ".terms[" + std::to_string(j) + "]";
      if (!std::isfinite(term.amplitude)) fail(key + ".amplitude", term.amplitude, "must be finite");
      if (!std::isfinite(term.omega)) fail(key + ".omega", term.omega, "must be finite");
      if (!std::isfinite(term.phase)) fail(key + ".phase", term.phase, "must be finite");
      if (!std::isfinite(term.decay) || term.decay < 0.0) {
        fail(key + ".decay", term.decay, "must be finite and >= 0 (bounded on t >= 0)");
      }
    }
  }
}

bool Signal::is_constant() const {
  for (const auto& coordinate_terms : terms_) {
    if (!coordinate_terms.empty()) return false;
  }
  return true;
}

bool Signal::operator==(const Signal& other) const {
  return constant_ == other.constant_ && terms_ == other.terms_;
}

Signal paper_disturbance() {
  // docs/algorithm.md §2: each coordinate a sum of a cos(w t) e^(-l t).
  Signal::Terms terms;
  terms[0] = {{0.8, 0.3, 0.0, 0.0}};
  terms[1] = {{0.8, 0.25, 0.0, 0.25}};
  terms[2] = {{1.2, 0.5, 0.0, 0.25}};
  terms[3] = {{1.1, 1.0, 0.0, 0.25}};
  terms[4] = {{0.2, 0.5, 0.0, 0.25}, {0.2, 1.0, 0.0, 0.25}};
  terms[5] = {{0.6, 1.0, 0.0, 0.15}};
  terms[6] = {{0.5, 1.0, 0.0, 0.1}};
  terms[7] = {{0.5, 1.0, 0.0, 0.1}};  // (reading) the 8th repeats the 7th
  return Signal(VectorN::Zero(), std::move(terms));
}

Signal paper_reference() {
  const double pi = 3.14159265358979323846;
  VectorN constant;
  constant << 0.0, 0.0, 25.0, pi / 3.0, pi / 6.0, pi / 12.0, pi / 2.0, pi / 3.0;
  Signal::Terms terms;
  terms[0] = {{20.0, 1.0, 0.0, 0.0}};        // 20 cos t
  terms[1] = {{20.0, 1.0, -pi / 2.0, 0.0}};  // 20 sin t = 20 cos(t - pi/2)
  return Signal(constant, std::move(terms));
}

}  // namespace skyarm::sim
