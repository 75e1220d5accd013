#pragma once
/// @file
/// Waker: how DDS listeners wake a component's loop without doing work on the listener thread.
///
/// A generation counter under a mutex plus a condition variable. Listeners call notify(); the
/// loop reads generation(), checks its inputs and, if it cannot act yet, waits for the
/// generation to move on. No wake-up is lost between the check and the wait:
///
///     for (;;) {
///       const auto g = waker.generation();
///       if (inputs_ready()) break;
///       if (!waker.wait_for_change(g, deadline)) { /* timed out */ }
///     }

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace skyarm::runtime {

class Waker {
 public:
  using Clock = std::chrono::steady_clock;

  /// Bumps the generation and wakes every waiter. Safe from any thread (not from a signal
  /// handler: runtime/shutdown.h uses a signal thread for that).
  void notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++generation_;
    }
    cv_.notify_all();
  }

  std::uint64_t generation() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return generation_;
  }

  /// Waits until the generation differs from `seen` or `deadline` passes. Returns true when the
  /// generation changed.
  bool wait_for_change(std::uint64_t seen, Clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_until(lock, deadline, [&] { return generation_ != seen; });
  }

  bool wait_for_change(std::uint64_t seen, std::chrono::nanoseconds timeout) {
    return wait_for_change(seen, Clock::now() + timeout);
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
};

}  // namespace skyarm::runtime
