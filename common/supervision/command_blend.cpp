#include "common/supervision/command_blend.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace skyarm::supervision {

CommandBlend::CommandBlend(Duration blend_time) : blend_time_(blend_time) {
  if (blend_time_ < Duration{0}) {
    throw std::invalid_argument("blend time = " + std::to_string(blend_time_.count()) + " ns: must be >= 0");
  }
}

void CommandBlend::start(const VectorN& last_applied, const VectorN& first, Duration t) {
  offset_ = last_applied - first;
  jump_ = offset_.norm();
  start_ = t;
  started_ = true;
}

double CommandBlend::weight(Duration t) const {
  if (!started_ || blend_time_ == Duration{0}) return 0.0;
  if (t <= start_) return 1.0;
  const double f = std::chrono::duration<double>(t - start_) / std::chrono::duration<double>(blend_time_);
  return std::max(0.0, 1.0 - f);
}

CommandBlend::VectorN CommandBlend::apply(const VectorN& u_new, Duration t) const {
  const double w = weight(t);
  return w > 0.0 ? VectorN(u_new + w * offset_) : u_new;
}

double CommandBlend::step_bound(double new_step, Duration dt) const {
  if (blend_time_ == Duration{0}) return new_step + jump_;
  const double f = std::chrono::duration<double>(dt) / std::chrono::duration<double>(blend_time_);
  return new_step + std::min(1.0, f) * jump_;
}

}  // namespace skyarm::supervision
