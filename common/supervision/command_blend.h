#pragma once
/// @file
/// Bumpless transfer at the plant (docs/failover.md "Blend").
///
/// At an owner change at time t_s the plant holds u_a (the command it applied last) and receives
/// u_n(t_s), the new owner's first command. Instead of stepping from u_a to u_n it applies
///     u(t) = u_n(t) + w(t) (u_a - u_n(t_s)),   w(t) = max(0, 1 - (t - t_s) / T)
/// (T = blend time): the new owner's command, plus the offset at the switch decaying linearly
/// to zero over T. At t_s the plant applies u_a again (no step); from t_s + T on, u_n alone.
///
/// Bound. Between two applied steps dt apart inside the blend,
///     ||u(t) - u(t - dt)|| <= ||u_n(t) - u_n(t - dt)|| + (dt / T) ||u_a - u_n(t_s)||
/// (the offset's weight drops by at most dt / T per step), so the largest step at an owner
/// change is the new owner's own step change plus the jump J = ||u_a - u_n(t_s)|| divided by
/// the number of steps in the blend. A linear ramp is the profile with the smallest largest
/// slope over a given T. T = 0 turns the blend off (u = u_n: the full jump J in one step).
/// A new owner change inside a blend starts a new blend from the command applied last.

#include <chrono>

#include "common/dynamics/types.h"

namespace skyarm::supervision {

class CommandBlend {
 public:
  using Duration = std::chrono::nanoseconds;
  using VectorN = dynamics::VectorN;

  /// Throws std::invalid_argument for a negative blend time.
  explicit CommandBlend(Duration blend_time);

  /// An owner change at time t: the plant applied `last_applied`, the new owner sent `first`.
  void start(const VectorN& last_applied, const VectorN& first, Duration t);

  /// The command to apply at time t when the owner's newest command is `u_new`.
  VectorN apply(const VectorN& u_new, Duration t) const;

  /// The offset's weight at time t: 1 at the start, 0 from start + T on (0 without a blend).
  double weight(Duration t) const;
  /// A blend started and not yet over at time t.
  bool active(Duration t) const { return weight(t) > 0.0; }

  /// ||u_a - u_n(t_s)|| of the last start (the jump without the blend).
  double jump() const { return jump_; }
  /// The bound above for one step of length dt whose new-owner step change is `new_step`.
  double step_bound(double new_step, Duration dt) const;

  Duration blend_time() const { return blend_time_; }

 private:
  Duration blend_time_;
  bool started_ = false;
  Duration start_{0};
  VectorN offset_ = VectorN::Zero();
  double jump_ = 0.0;
};

}  // namespace skyarm::supervision
