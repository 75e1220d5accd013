#pragma once
/// @file
/// SIGINT/SIGTERM -> a clean stop.
///
/// install_signal_handling() must be the first thing main() does, before any thread exists
/// (Fast DDS starts threads when a participant is created): it blocks SIGINT and SIGTERM in
/// the calling thread (so every thread created later inherits the mask) and starts one thread
/// that sigwait()s for them. On a signal that thread calls request_stop(), which sets the stop
/// flag and notifies every attached Waker, so loops blocked on samples or timers return. No
/// work happens in signal context. A second signal while stopping exits immediately (code 1),
/// so a wedged process can still be interrupted.

#include <chrono>

#include "common/runtime/waker.h"

namespace skyarm::runtime {

/// Blocks SIGINT/SIGTERM process-wide and starts the signal thread. Idempotent.
void install_signal_handling();

/// True once a stop was requested (signal, SIM_SHUTDOWN, --duration elapsed, fatal error).
bool stop_requested();

/// Requests a stop and wakes every attached waker. Thread-safe.
void request_stop();

/// The signal that caused the stop (0 if none, e.g. --duration).
int stop_signal();

/// Bounds the process's teardown. Fast DDS 2.9.1 can spin for minutes inside
/// DataWriter deletion (the periodic heartbeat walking a large reliable history under the
/// writer lock while the deleting thread waits for it; seen with the lockstep KEEP_ALL
/// writers, most often secured, docs/decisions.md). Call it once the run's outcome is known
/// and its outputs are written, just before the node (and its DDS entities) is destroyed: if
/// the process has not ended within `timeout`, it prints one line to stderr and ends with
/// `exit_code` (std::_Exit: no further teardown). A normal exit is not delayed.
void arm_teardown_watchdog(int exit_code,
                           std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

/// Wakers to notify on stop. The waker must stay alive until detach_waker() (ScopedWakerAttach).
void attach_waker(Waker* waker);
void detach_waker(Waker* waker);

/// RAII attach/detach.
class ScopedWakerAttach {
 public:
  explicit ScopedWakerAttach(Waker* waker) : waker_(waker) { attach_waker(waker_); }
  ~ScopedWakerAttach() { detach_waker(waker_); }
  ScopedWakerAttach(const ScopedWakerAttach&) = delete;
  ScopedWakerAttach& operator=(const ScopedWakerAttach&) = delete;

 private:
  Waker* waker_;
};

}  // namespace skyarm::runtime
