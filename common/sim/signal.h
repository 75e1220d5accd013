#pragma once
/// @file
/// The scenario's signals (disturbance, reference, external force) in one closed form:
/// per coordinate i, a constant plus a sum of damped cosines,
///
///     s_i(t) = c_i + sum_j a_ij cos(w_ij t + phase_ij) exp(-l_ij t)
///
/// with value, first and second derivative analytic (docs/algorithm.md §2: the paper's disturbance
/// is a sum of `a cos(w t) exp(-l t)` terms and its reference is 20 cos t, 20 sin t =
/// 20 cos(t - pi/2) and constants). A constant set-point is the zero-term case.
///
/// Evaluation walks fixed storage and neither allocates nor throws, so a Signal can sit in the
/// periodic step (it implements dynamics::TimeFunction for the plant).
///
/// Performance (the plant evaluates the disturbance 9 times per 1 ms period): the constructor
/// indexes the distinct (omega, phase) pairs and the distinct non-zero decays over all
/// coordinates, and an evaluation computes each cosine (sine) and each exponential once, on the
/// stack, then sums the terms per coordinate in their original order. A zero decay contributes
/// the factor exp(-0 t) = 1 exactly, so it is skipped. sin, cos and exp are libm's. The results are bit-identical to the term-by-term formula with those functions (same
/// calls on the same arguments, same products and sums in the same order); signals with more
/// distinct waves or decays than the stack buffers hold take that term-by-term loop.

#include <array>
#include <string>
#include <vector>

#include "common/dynamics/time_function.h"
#include "common/dynamics/types.h"

namespace skyarm::sim {

using dynamics::kDof;
using dynamics::VectorN;

/// One term a cos(omega t + phase) exp(-decay t).
struct SignalTerm {
  double amplitude = 0.0;  ///< a, in the signal's unit
  double omega = 0.0;      ///< w, rad/s
  double phase = 0.0;      ///< rad
  double decay = 0.0;      ///< l, 1/s; >= 0 so that the signal stays bounded on t >= 0
};

class Signal : public dynamics::TimeFunction {
 public:
  using Terms = std::array<std::vector<SignalTerm>, kDof>;

  /// The zero signal.
  Signal() = default;
  Signal(const VectorN& constant, Terms terms);
  /// A constant (set-point) signal.
  static Signal constant(const VectorN& value);

  VectorN value(double t) const override;
  VectorN first_derivative(double t) const;
  VectorN second_derivative(double t) const;

  /// An upper bound on ||d/dt s(t)|| over t >= 0 (Euclidean norm over the coordinates):
  ///     | d/dt a cos(w t + ph) e^(-l t) | = |a| e^(-l t) |w sin(.) + l cos(.)| <= |a| sqrt(w^2 + l^2)
  /// summed over the terms of a coordinate, then the norm over coordinates. Conservative (it
  /// ignores phase relations between terms), exact for a single undamped cosine. This is the
  /// `Delta` that docs/algorithm.md §3 asks the observer's sigma to dominate.
  double derivative_norm_bound() const;

  /// Throws dynamics::ValidationError naming `prefix[i].terms[j].field`, the value and the rule:
  /// every number finite, decay >= 0.
  void validate(const std::string& prefix) const;

  const VectorN& constant_part() const { return constant_; }
  const Terms& terms() const { return terms_; }
  /// Number of distinct (omega, phase) pairs and of distinct non-zero decays (performance
  /// bookkeeping, exposed for the tests).
  int distinct_waves() const { return static_cast<int>(waves_.size()); }
  int distinct_decays() const { return static_cast<int>(decays_.size()); }
  bool is_constant() const;

  bool operator==(const Signal& other) const;
  bool operator!=(const Signal& other) const { return !(*this == other); }

 private:
  /// Largest number of distinct waves / decays evaluated through the stack buffers.
  static constexpr int kMaxShared = 32;
  struct Wave {
    double omega;
    double phase;
  };
  /// One term by reference into waves_ and decays_ (decay -1: zero decay, factor 1).
  struct TermRef {
    double amplitude;
    double omega;
    double decay;
    int coordinate;
    int wave;
    int decay_index;
  };
  void index_terms();
  /// The shared tables at t (shared() only): c[w] = cos(omega_w t + phase_w), and s[w] its sine
  /// when `s` is not null (one sincos for both); e[d] = exp(-decay_d t).
  void fill_tables(double t, double* s, double* c, double* e) const;
  bool shared() const {
    return static_cast<int>(waves_.size()) <= kMaxShared && static_cast<int>(decays_.size()) <= kMaxShared;
  }

  VectorN constant_ = VectorN::Zero();
  Terms terms_;
  std::vector<Wave> waves_;        ///< distinct (omega, phase)
  std::vector<double> decays_;     ///< distinct non-zero decays
  std::vector<TermRef> refs_;      ///< every term, coordinate by coordinate, in term order
};

inline bool operator==(const SignalTerm& a, const SignalTerm& b) {
  return a.amplitude == b.amplitude && a.omega == b.omega && a.phase == b.phase &&
         a.decay == b.decay;
}

/// The paper's §5 disturbance delta(t) (docs/algorithm.md §2; the 8th coordinate repeats the 7th).
Signal paper_disturbance();
/// The paper's §5 reference eta_d(t) = [20 cos t, 20 sin t, 25, pi/3, pi/6, pi/12, pi/2, pi/3].
Signal paper_reference();

}  // namespace skyarm::sim
