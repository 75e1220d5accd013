#pragma once
/// @file
/// When a command reader without a DEADLINE must be re-created to follow the owner the plant
/// follows: the guarantee monitor's and the logger's (docs/monitor.md, "The command reader").
///
/// The command topic is EXCLUSIVE: a reader delivers the samples of one writer, its owner. The
/// plant's command reader requests the 5 ms DEADLINE, and Fast DDS 2.9.1 hands its ownership to
/// the next writer when the owner misses it. The monitor's and the logger's readers request
/// none: a reader with a DEADLINE restarts a timer on Fast DDS's event thread for every sample
/// it receives, and that was 40 % of the monitor's CPU (bench/RESULTS.md, "Demo CPU"). Without
/// it, Fast DDS hands such a reader's ownership over only when the owner unmatches: a killed
/// owner's participant lease later (5 s), while the plant already flies on the standby's
/// commands.
///
/// The plant says whose command it applied in every state (applied_controller,
/// applied_command_seq). So: when the reader's owner has been silent for `silence` (the deadline
/// period) on the reader's clock, and a state received after the owner's last command shows the
/// plant applying a new command of another controller, the reader is re-created. A new reader
/// has no owner; the first writer that writes takes it, and a stronger one takes it from a
/// weaker one as on the plant. The reader then misses the new owner's commands from its first
/// one until a state naming it reaches the reader's process (the plant's failover plus one
/// hop), plus the new reader's matching time. Re-creating once more needs a command in between,
/// or `retry` without one (a re-created reader that matched nothing yet), doubled after each
/// re-creation that brought no command, up to 32 `retry` (a new owner whose commands never reach
/// this reader costs a re-creation every 8 s at most, not four a second).
///
/// Writers are told apart by their controller_id, the name the plant applies: a controller
/// restarted under the id of a dead one whose lease has not ended is not followed until then.
///
/// No DDS, no clock of its own: times are the reader's receive times (ns, one clock for both
/// topics). Lockstep does not use it: a lockstep step has no wall-clock period.

#include <cstdint>
#include <string>
#include <string_view>

namespace skyarm::supervision {

class OwnerFollow {
 public:
  /// A re-created reader that got no command is re-created again after this long (or ten
  /// silences, if longer): ample for a reader to match its writers on any host SkyArm runs on.
  static constexpr std::int64_t kRetryNs = 250'000'000;
  /// The retry doubles after each re-creation without a command, up to this many times retry.
  static constexpr int kMaxBackoff = 32;

  /// Retry after max(kRetryNs, 10 silence_ns). Throws std::invalid_argument unless silence_ns > 0.
  explicit OwnerFollow(std::int64_t silence_ns);
  /// Throws std::invalid_argument unless 0 < silence_ns < retry_ns.
  OwnerFollow(std::int64_t silence_ns, std::int64_t retry_ns);

  /// A command the reader delivered: its controller_id (the reader's owner). Views, so that the
  /// 1 kHz callers pass the message's own characters (no copy once the names are known).
  void on_command(std::string_view controller_id, std::int64_t receive_ns);
  /// A state: the controller whose command the plant applied ("" none yet; the safe action is
  /// nobody's) and that command's sequence number.
  void on_state(std::string_view applied_controller, std::uint64_t applied_command_seq, std::int64_t receive_ns);
  /// Whether the reader should be re-created now (see the file comment).
  bool reopen_due(std::int64_t now_ns) const;
  /// The reader was re-created at now_ns.
  void reopened(std::int64_t now_ns);

  const std::string& owner() const { return owner_; }
  /// The controller the plant applied last (other than the safe action).
  const std::string& plant_owner() const { return applied_; }
  std::uint64_t reopens() const { return reopens_; }

 private:
  std::int64_t silence_ns_, retry_ns_;
  std::string owner_;                 // the reader's owner ("" before its first command)
  std::int64_t last_command_ns_ = 0;  // receive time of its last command
  std::string applied_;               // the plant's last applied controller
  std::uint64_t applied_seq_ = 0;
  std::int64_t other_applied_ns_ = 0;  // receive time of the last state applying a new command of another
  std::int64_t reopened_ns_ = 0;       // 0: no re-creation waiting for its first command
  int backoff_ = 1;                    // retry multiplier after the current re-creation
  std::uint64_t reopens_ = 0;
};

}  // namespace skyarm::supervision
