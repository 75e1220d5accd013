#pragma once
/// @file
/// Whether a loop ran when it said it would (components/controller/node.h, "Stalls").
///
/// A realtime loop that asked to sleep `wait` and comes back much later than that was stopped
/// (SIGSTOP) or starved: everything it holds is stale. StallWatch measures, at each top of the
/// loop, how far the loop is past the wait it asked for; past `stall_after` that is a stall.
/// Between tops, a listener thread can ask whether the loop is already overdue (then it leaves
/// the decision to the loop). After a stall the caller stays silent for `recovery`.
///
/// Time is the caller's monotonic clock as a duration since an arbitrary epoch. No DDS, no
/// logging, no clock of its own.

#include <chrono>
#include <optional>

namespace skyarm::supervision {

class StallWatch {
 public:
  using Duration = std::chrono::nanoseconds;

  StallWatch(Duration stall_after, Duration recovery) : stall_after_(stall_after), recovery_(recovery) {}

  /// The loop's top at `now`. Returns how long the loop did not run beyond the wait it asked
  /// for after the previous top, when that exceeds stall_after (nullopt otherwise, and at the
  /// first top). The wait asked for is reset to none.
  std::optional<Duration> top(Duration now);
  /// The loop asks to wait `wait` before its next top.
  void waiting(Duration wait) { wait_ = wait; }
  /// From another thread's point of view at `now`: the loop is past its wait by more than
  /// stall_after (its next top will report a stall).
  bool overdue(Duration now) const { return have_top_ && now - top_ - wait_ > stall_after_; }
  /// A stall was acted on at `now`: recovering() until now + recovery.
  void recover_from(Duration now) { recover_until_ = now + recovery_; }
  bool recovering(Duration now) const { return now < recover_until_; }

 private:
  Duration stall_after_, recovery_;
  bool have_top_ = false;
  Duration top_{0}, wait_{0}, recover_until_{0};
};

}  // namespace skyarm::supervision
