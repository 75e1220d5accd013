#pragma once
/// @file
/// The reference as trajectory segments (docs/architecture.md, "The reference"): the reference
/// generator sends eta_d(t) once, in closed form, as a segment that holds from its start time
/// until a later segment's start, and every consumer (the controllers, the monitor, the
/// recorder's assembly, the bridge) evaluates it at the time it needs. This replaces one sample
/// per control period on the wire with one sample per change of plan, and gives every consumer
/// the exact eta_d at its own time instead of the nearest sample.
///
/// - ReferenceTrack: the segments received, and the one in force at t.
/// - PlantTimeBase: "now" in sim time on the plant's time base, from the states' publish wall
///   times and sim times (realtime consumers evaluate the reference at their own current time:
///   docs/algorithm.md, "Timing inputs").
///
/// Both are DDS-free; at() and now() neither allocate nor throw.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "common/sim/signal.h"

namespace skyarm::sim {

/// eta_d and its first two derivatives at one time.
struct ReferencePoint {
  VectorN eta_d = VectorN::Zero();
  VectorN eta_dot_d = VectorN::Zero();
  VectorN eta_ddot_d = VectorN::Zero();
};

/// One segment: `signal` is eta_d(t) for t >= t_start (in the signal's own time: the segment
/// carries absolute sim time, not time since its start).
struct ReferenceSegment {
  double t_start = 0.0;
  Signal signal;
  std::uint64_t seq = 0;  ///< the sample that carried it (header.seq)
};

/// The segments a consumer holds, by start time. A segment with the start time of one already
/// held replaces it (a re-sent or corrected plan); at most kMaxSegments are kept, the earliest
/// start dropped first.
class ReferenceTrack {
 public:
  static constexpr std::size_t kMaxSegments = 16;

  /// Adds `segment`; false (nothing changed) when its t_start is not finite and >= 0.
  bool add(ReferenceSegment segment);
  /// The segment in force at t: the one with the latest t_start <= t; null if none (no
  /// segment yet, or t before the first start).
  const ReferenceSegment* at(double t) const;
  /// eta_d, eta_dot_d, eta_ddot_d at t from the segment in force; false if none is.
  bool evaluate(double t, ReferencePoint* out) const;
  bool empty() const { return segments_.empty(); }
  std::size_t size() const { return segments_.size(); }
  void clear() { segments_.clear(); }

 private:
  std::vector<ReferenceSegment> segments_;  ///< by t_start, ascending
};

/// The plant's time base in realtime: wall time minus sim time, the minimum over the states of
/// an epoch of (publish_time_ns - sim_time) (the least delayed state shows it best), so that
/// now() = wall time - offset is the sim time the plant's clock reads now. State 0 is republished
/// while the plant waits for its first command: until a later state arrives, the newest copy of
/// state 0 stands in (no copy says when the plant's timer really started). A new epoch (reset)
/// starts over.
class PlantTimeBase {
 public:
  void on_state(std::uint32_t epoch, std::uint64_t seq, std::int64_t publish_time_ns, double sim_time);
  bool known() const { return offset_ns_ != kUnknown; }
  /// Sim time at wall time `wall_ns` (CLOCK_REALTIME ns), clamped at 0; NaN before the first state.
  double now(std::int64_t wall_ns) const;
  void reset() { *this = PlantTimeBase{}; }

 private:
  static constexpr std::int64_t kUnknown = std::numeric_limits<std::int64_t>::max();
  std::int64_t offset_ns_ = kUnknown;
  bool running_ = false;  ///< offset_ns_ comes from states k >= 1 (the plant's timer runs)
  bool have_epoch_ = false;
  std::uint32_t epoch_ = 0;
};

}  // namespace skyarm::sim
