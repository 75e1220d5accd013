#pragma once
/// @file
/// What the plant does with the commands it receives (docs/failover.md, "What the plant takes"):
/// which one it takes, and what it applies when none is fresh.
///
/// CommandGate checks every received command, in this order, and names the first rule it
/// breaks:
///   config        its controller is fenced: its configuration differs from the plant's
///                 (docs/architecture.md, "Configuration consistency")
///   invalid       not a finite vector of the plant's size
///   epoch         computed in another run epoch (before a reset)
///   unknown state computed from no state, or from one the plant has not published
///   out of order  computed from an older state than the command already taken
///   stale         (realtime) received more than stale_after after its state was published
/// A command that passes becomes the good command: the one the plant applies from its next
/// tick on.
///
/// supervise() is the plant's mode for the silence since the good command was received:
/// NORMAL (apply it) up to hold_after, HOLDING (apply it again) up to safe_after, SAFE (the
/// safe action: gravity compensation and damping) beyond.
///
/// Time is the caller's monotonic clock as a duration since an arbitrary epoch. No DDS, no
/// logging, no clock of its own: the plant node feeds it, unit tests drive it directly.

#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace skyarm::supervision {

enum class Rejection { kNone, kConfig, kInvalid, kEpoch, kUnknownState, kOutOfOrder, kStale };

/// "none" | "configuration mismatch" | "invalid" | "wrong epoch" | "unknown state" |
/// "out of order" | "stale"
const char* to_string(Rejection r);

/// A received command as the gate sees it.
struct CommandCandidate {
  std::string controller;
  std::uint32_t epoch = 0;
  /// The state it was computed from (kNoState: none).
  std::uint64_t state_seq = std::numeric_limits<std::uint64_t>::max();
  /// Its payload converted: empty = valid, else why not (size, non-finite value).
  std::string invalid;
  std::chrono::nanoseconds received{0};
  /// When the plant published that state, if it still knows.
  std::optional<std::chrono::nanoseconds> state_published;
};

struct GateVerdict {
  Rejection rejection = Rejection::kNone;
  std::string detail;  ///< why, with the numbers ("" when taken)
  bool taken() const { return rejection == Rejection::kNone; }
};

class CommandGate {
 public:
  static constexpr std::uint64_t kNoState = std::numeric_limits<std::uint64_t>::max();

  /// `check_age`: the stale rule applies (realtime; a lockstep step has no wall-clock age).
  CommandGate(std::chrono::nanoseconds stale_after, bool check_age)
      : stale_after_(stale_after), check_age_(check_age) {}

  /// Checks `c` against the plant at `plant_epoch` that has published states up to
  /// `newest_state`; `fenced`: its controller's configuration differs. A command that passes
  /// is taken (good_state_seq() and good_received() are its).
  GateVerdict offer(const CommandCandidate& c, std::uint32_t plant_epoch, std::uint64_t newest_state, bool fenced);

  /// A reset (new epoch): no good command until the next one passes.
  void reset() { have_ = false; }
  bool have_command() const { return have_; }
  std::uint64_t good_state_seq() const { return good_state_seq_; }
  std::chrono::nanoseconds good_received() const { return good_received_; }

 private:
  std::chrono::nanoseconds stale_after_;
  bool check_age_;
  bool have_ = false;
  std::uint64_t good_state_seq_ = 0;
  std::chrono::nanoseconds good_received_{0};
};

enum class PlantHealth { kNormal, kHolding, kSafe };

/// The mode for `silence` since the good command arrived (see the file comment); the plant's
/// configuration holds hold_after < safe_after.
PlantHealth supervise(std::chrono::nanoseconds silence, std::chrono::nanoseconds hold_after,
                      std::chrono::nanoseconds safe_after);

}  // namespace skyarm::supervision
