#pragma once
/// @file
/// A vector-valued function of time, the seam between the plant and the scenario's signals.

#include "common/dynamics/types.h"

namespace skyarm::dynamics {

class TimeFunction {
 public:
  virtual ~TimeFunction() = default;
  /// Value at time t (s). Must not allocate or throw.
  virtual VectorN value(double t) const = 0;
};

}  // namespace skyarm::dynamics
