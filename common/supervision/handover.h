#pragma once
/// @file
/// What the plant measures of who flies it (docs/failover.md "What the plant measures"): every
/// fresh command (a newly taken good command, at the step that first applies it) extends the
/// gaps and step changes of the stream; one from another controller than the last is an owner
/// change, timed against the switch request that asked for it (a hot swap) or against the
/// previous owner's last command (a failover), and smoothed by the CommandBlend
/// (command_blend.h) whose largest applied step it records.
///
/// The plant node feeds it per step, in this order:
///
///     fresh(...)   if a new good command is applied at this step
///     apply(...)   always, with the owner's command: returns the command to integrate
///     close(t)     after integrating: ends the open change once its blend is over
///
/// A change in the loop's first blend_time is not blended (start-up commands of two controllers
/// differ by 1e6 N: the loop closed on whichever arrived first, and that bias would be flown for
/// the whole blend). No DDS, no logging, no clocks: every time is passed in.

#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/dynamics/types.h"
#include "common/stats/latency_histogram.h"
#include "common/supervision/command_blend.h"

namespace skyarm::supervision {

inline constexpr std::uint64_t kNoRequest = std::numeric_limits<std::uint64_t>::max();

/// One owner change as the plant applied it. Times in seconds (sim time for `t`).
struct OwnerChange {
  std::string from, to;
  double t = 0.0;                        ///< sim time of the first applied command of `to`
  std::uint64_t request_id = kNoRequest;  ///< the switch request it answered (kNoRequest: a failover)
  double switch_time = 0.0;  ///< request published -> applied (wall), or the old owner's last command received -> applied
  double gap = 0.0;          ///< between the old owner's last and the new owner's first applied command
  long gap_steps = 0;
  double jump = 0.0;          ///< ||new first - old last||: the step without a blend
  double applied_jump = 0.0;  ///< largest applied step from the change to the blend's end
  double own_step = 0.0;      ///< largest step of the new owner's own command meanwhile
  double bound = 0.0;         ///< CommandBlend::step_bound(own_step, h), or jump + own_step unblended
  bool requested() const { return request_id != kNoRequest; }
};

class Handover {
 public:
  using Duration = std::chrono::nanoseconds;
  using VectorN = dynamics::VectorN;

  struct Options {
    Duration request_window{0};  ///< a change this soon after a request for its new owner answers it
    Duration blend_time{0};      ///< CommandBlend's T (0: off)
    Duration period{0};          ///< the control period h, for the blend's step bound
  };
  /// Throws std::invalid_argument for a negative blend time.
  explicit Handover(const Options& options);

  /// A switch request: make `controller` the owner (published at wall time `published_wall`,
  /// received at monotonic `received`). The newest one counts.
  void request(std::uint64_t id, std::string controller, Duration published_wall, Duration received);

  struct Fresh {
    std::optional<OwnerChange> opened;  ///< the change this command started
    std::optional<OwnerChange> closed;  ///< a change still blending that it ended
  };
  /// `controller`'s command `u`, received at monotonic `received`, is first applied at step `k`
  /// (sim time `t`, tick time `now`, wall time `wall_now`); `last_applied` is the command
  /// integrated at the step before.
  Fresh fresh(const std::string& controller, const VectorN& u, Duration received, long k, Duration t, Duration now,
              Duration wall_now, const VectorN& last_applied);

  /// The command to integrate at step `k` (sim time `t`) when the owner's is `u_new`;
  /// `leaving_safe`: the step before applied the safe action (blended back from it).
  VectorN apply(const VectorN& u_new, long k, Duration t, const VectorN& last_applied, bool leaving_safe);

  /// Ends the open change once its blend is over at `t` (or at once with `force`: a run's end);
  /// returns it, with its bound.
  std::optional<OwnerChange> close(Duration t, bool force = false);

  /// A reset of the plant: no previous command, no blend, no open change (counts stay).
  void reset();

  const std::vector<OwnerChange>& changes() const { return changes_; }  ///< the first 1000 closed
  std::uint64_t count() const { return count_; }                          ///< changes opened
  Duration max_gap() const { return max_gap_; }
  long max_gap_steps() const { return max_gap_steps_; }
  Duration max_owner_gap() const { return max_owner_gap_; }  ///< between one owner's commands
  long max_owner_gap_steps() const { return max_owner_gap_steps_; }
  /// ||u - u_previous|| between one owner's consecutive fresh commands (units of u).
  const stats::LatencyHistogram& step_change() const { return step_change_; }

 private:
  Options options_;
  CommandBlend blend_;
  struct Request {
    std::uint64_t id = kNoRequest;
    std::string controller;
    Duration published_wall{0};
    Duration received{0};
  } request_;
  // The last fresh command.
  std::string fresh_controller_;
  VectorN fresh_u_ = VectorN::Zero();
  Duration fresh_at_{0};
  Duration fresh_received_{0};
  long fresh_k_ = -1;
  // The open change.
  bool open_ = false;
  bool open_blended_ = false;
  long open_k_ = -1;
  OwnerChange open_change_;
  VectorN last_u_new_ = VectorN::Zero();

  std::vector<OwnerChange> changes_;
  std::uint64_t count_ = 0;
  Duration max_gap_{0}, max_owner_gap_{0};
  long max_gap_steps_ = 0, max_owner_gap_steps_ = 0;
  stats::LatencyHistogram step_change_;
};

}  // namespace skyarm::supervision
