#pragma once
/// @file
/// When a controller runs its law, and over which interval (docs/failover.md "Shadow"). For
/// each plant state it acts on, the controller asks on_state() what to do:
///
///   kIdle    no-shadow standby: the law does not run while a stronger controller is live;
///   kArm     the first state, another epoch (a reset), or a no-shadow standby that became the
///            strongest: reset the law at this state's time (t0) and step it by one period;
///   kStep    step the law over `h`: one period, or the states skipped since the last one
///            (the adaptation covers the time that passed), or one period after a stall (the
///            gap was this process's own silence: resync());
///   kResend  a state it already acted on (the plant republishes while paused or before the
///            loop closed): nothing new to compute; the last command may be sent again when the
///            state is the very last one (`same`).
///
/// No DDS, no logging, no clocks.

#include <cstdint>

namespace skyarm::supervision {

class LawSchedule {
 public:
  enum class Action { kIdle, kArm, kStep, kResend };
  struct Step {
    Action action = Action::kIdle;
    double h = 0.0;        ///< kArm, kStep: the interval to step the law over (s)
    bool same = false;     ///< kResend: the state is the last one acted on
    bool started = false;  ///< no-shadow: the law starts at this state
    bool stopped = false;  ///< no-shadow: the law stopped at this state
  };

  /// `shadow`: the law runs always (a standby computes alongside the owner); otherwise only
  /// while the controller is the strongest live one. `period`: the control period h (s).
  LawSchedule(bool shadow, double period) : shadow_(shadow), period_(period), running_(shadow) {}

  /// The plant's state `k` of `epoch`; `strongest`: no stronger controller is live (only
  /// read without shadow).
  Step on_state(std::uint64_t k, std::uint32_t epoch, bool strongest);

  /// The controller's loop stalled: the next step advances the law by one period, not the gap.
  void resync() { resync_ = true; }

  /// A state worth acting on: another epoch, not older than the last one acted on, or any
  /// before the law is armed.
  bool acts_on(std::uint64_t k, std::uint32_t epoch) const { return epoch != epoch_ || k >= last_k_ || !armed_; }

  bool armed() const { return armed_; }
  bool running() const { return running_; }
  std::uint32_t epoch() const { return epoch_; }

 private:
  bool shadow_;
  double period_;
  bool running_;
  bool armed_ = false;
  bool resync_ = false;
  std::uint32_t epoch_ = 0;
  std::uint64_t last_k_ = 0;
};

}  // namespace skyarm::supervision
