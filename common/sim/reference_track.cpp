#include "common/sim/reference_track.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/config/duration.h"

namespace skyarm::sim {

bool ReferenceTrack::add(ReferenceSegment segment) {
  if (!std::isfinite(segment.t_start) || segment.t_start < 0.0) return false;
  auto it = std::lower_bound(segments_.begin(), segments_.end(), segment.t_start,
                             [](const ReferenceSegment& s, double t) { return s.t_start < t; });
  if (it != segments_.end() && it->t_start == segment.t_start) {
    *it = std::move(segment);
    return true;
  }
  segments_.insert(it, std::move(segment));
  if (segments_.size() > kMaxSegments) segments_.erase(segments_.begin());
  return true;
}

const ReferenceSegment* ReferenceTrack::at(double t) const {
  if (!(t >= 0.0)) return nullptr;  // NaN too
  auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                             [](double x, const ReferenceSegment& s) { return x < s.t_start; });
  if (it == segments_.begin()) return nullptr;
  return &*(it - 1);
}

bool ReferenceTrack::evaluate(double t, ReferencePoint* out) const {
  const ReferenceSegment* s = at(t);
  if (s == nullptr) return false;
  out->eta_d = s->signal.value(t);
  out->eta_dot_d = s->signal.first_derivative(t);
  out->eta_ddot_d = s->signal.second_derivative(t);
  return true;
}

void PlantTimeBase::on_state(std::uint32_t epoch, std::uint64_t seq, std::int64_t publish_time_ns, double sim_time) {
  if (!std::isfinite(sim_time)) return;
  if (!have_epoch_ || epoch != epoch_) {  // reset: a new time base
    offset_ns_ = kUnknown;
    running_ = false;
    have_epoch_ = true;
    epoch_ = epoch;
  }
  const std::int64_t off = publish_time_ns - config::from_seconds(sim_time).count();
  if (seq == 0) {
    if (!running_) offset_ns_ = off;  // the newest copy of state 0
    return;
  }
  if (!running_) offset_ns_ = off;  // the timer runs: forget the waiting phase
  running_ = true;
  offset_ns_ = std::min(offset_ns_, off);
}

double PlantTimeBase::now(std::int64_t wall_ns) const {
  if (!known()) return std::nan("");
  return std::max(0.0, config::to_seconds(wall_ns - offset_ns_));
}

}  // namespace skyarm::sim
