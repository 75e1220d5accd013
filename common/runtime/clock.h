#pragma once
/// @file
/// Clocks and the absolute-deadline periodic timer.
///
/// Two clocks only: CLOCK_MONOTONIC for every interval a process measures on its own (loop
/// latency, command age, timer lateness) and CLOCK_REALTIME for header.publish_time_ns (the
/// only cross-process wall time; comparing it across hosts needs synchronized clocks).

#include <chrono>
#include <cstdint>

#include "common/config/duration.h"
#include "common/stats/latency_histogram.h"

namespace skyarm::runtime {

/// CLOCK_MONOTONIC in ns.
std::int64_t monotonic_ns();
/// CLOCK_REALTIME in ns since 1970 (header.publish_time_ns).
std::int64_t wall_ns();

/// Configured seconds <-> the clocks' nanoseconds (common/config/duration.h).
using config::from_seconds;
using config::to_seconds;

/// A periodic timer on absolute deadlines: tick i is due at start + i * period, slept to with
/// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), so lateness never accumulates into drift.
/// Every wake-up's lateness (actual - due) is recorded.
///
/// Overrun policy: if the loop falls behind, the next due ticks are returned back to back
/// (catch-up, so a simulated plant's time stays on the wall-clock time base) until it is
/// `max_catch_up` ticks behind; beyond that the timer skips ahead to the current time and
/// counts the skipped ticks (a stall is reported, not silently replayed).
class PeriodicTimer {
 public:
  /// `period_ns` > 0. `max_catch_up` >= 1 ticks.
  explicit PeriodicTimer(std::int64_t period_ns, std::int64_t max_catch_up = 100);

  /// Anchors tick 0 at now (or at `start_ns` on CLOCK_MONOTONIC).
  void start();
  void start_at(std::int64_t start_ns);

  /// Sleeps until the next tick is due, or until `stop_check()` would be pointless to delay:
  /// the sleep is cut into slices of at most 50 ms so a stop request is seen quickly.
  /// Returns the index of the tick (monotonic, gaps where ticks were skipped), or -1 if
  /// stop_requested() became true while sleeping.
  std::int64_t wait_next();

  std::int64_t period_ns() const { return period_ns_; }
  /// Monotonic due time of tick `index`.
  std::int64_t due_ns(std::int64_t index) const { return start_ns_ + index * period_ns_; }
  std::int64_t start_ns() const { return start_ns_; }

  /// Wake-up lateness (s) of every tick returned so far.
  const stats::LatencyHistogram& lateness() const { return lateness_; }
  /// Ticks dropped by the overrun policy.
  std::uint64_t skipped_ticks() const { return skipped_; }
  /// Ticks returned later than one period after their due time.
  std::uint64_t late_ticks() const { return late_; }

 private:
  std::int64_t period_ns_;
  std::int64_t max_catch_up_;
  std::int64_t start_ns_ = 0;
  std::int64_t next_ = 0;
  std::uint64_t skipped_ = 0;
  std::uint64_t late_ = 0;
  stats::LatencyHistogram lateness_;
};

}  // namespace skyarm::runtime
