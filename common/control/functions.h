#pragma once
/// @file
/// Elementwise functions of the notation in docs/algorithm.md, inline and allocation-free.
///
///     sig^a(x)_i = |x_i|^a sign(x_i)
///     Sat_phi(x)_i = sign(x_i) if |x_i| > phi, else x_i / phi
///     sign(0) = 0 everywhere.

#include <cmath>

#include <Eigen/Core>

namespace skyarm::control {

inline double sign(double x) { return (x > 0.0) - (x < 0.0); }

/// |x|^a sign(x) (0 at x = 0 for a > 0).
inline double sig(double x, double a) { return std::pow(std::abs(x), a) * sign(x); }

inline double sat(double x, double phi) { return std::abs(x) > phi ? sign(x) : x / phi; }

template <typename Derived>
auto sig(const Eigen::MatrixBase<Derived>& x, double a) {
  return x.unaryExpr([a](double v) { return sig(v, a); });
}

template <typename Derived>
auto sat(const Eigen::MatrixBase<Derived>& x, double phi) {
  return x.unaryExpr([phi](double v) { return sat(v, phi); });
}

template <typename Derived>
auto sign(const Eigen::MatrixBase<Derived>& x) {
  return x.unaryExpr([](double v) { return sign(v); });
}

/// x / ||x||, and 0 when ||x|| = 0.
template <typename Derived>
typename Derived::PlainObject unit_or_zero(const Eigen::MatrixBase<Derived>& x) {
  const double n = x.norm();
  if (n == 0.0) return Derived::PlainObject::Zero(x.rows(), x.cols());
  return x / n;
}

/// c_lo sig^(1-a)(x) + c_hi sig^(1+a)(x) with a single pow, |x|^(1+-a) = |x| |x|^(+-a);
/// 0 at x = 0. The observer's and PT-AFTSMC's paired power terms (hot path).
inline double sig_pair(double x, double a, double c_lo, double c_hi) {
  const double ax = std::abs(x);
  if (ax == 0.0) return 0.0;
  const double p = std::pow(ax, a);
  return sign(x) * ax * (c_lo / p + c_hi * p);
}

/// The nonsingular continuation of sig^(1-r) (docs/algorithm.md §4): outside |w| < eps_s it is
/// sig^(1-r)(w); inside it is the C1 odd continuation
///     (1+r) eps_s^-r w - r eps_s^(-r-1) sig^2(w)
/// with the same value and slope at |w| = eps_s, so its derivative is bounded by
/// (1+r) eps_s^-r instead of blowing up at w = 0.
inline double sig_continued(double w, double r, double eps_s) {
  const double a = std::abs(w);
  if (a >= eps_s) return sig(w, 1.0 - r);
  return (1.0 + r) * std::pow(eps_s, -r) * w - r * std::pow(eps_s, -r - 1.0) * w * a;
}

/// d/dw of sig_continued: (1-r)|w|^-r outside, (1+r) eps_s^-r - 2 r eps_s^(-r-1) |w| inside.
inline double sig_continued_derivative(double w, double r, double eps_s) {
  const double a = std::abs(w);
  if (a >= eps_s) return (1.0 - r) * std::pow(a, -r);
  return (1.0 + r) * std::pow(eps_s, -r) - 2.0 * r * std::pow(eps_s, -r - 1.0) * a;
}

}  // namespace skyarm::control
