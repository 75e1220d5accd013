#include "common/runtime/clock.h"

#include <cerrno>
#include <ctime>
#include <stdexcept>
#include <string>

#include "common/runtime/shutdown.h"

namespace skyarm::runtime {

namespace {
std::int64_t now_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}
constexpr std::int64_t kStopSliceNs = 50'000'000;
}  // namespace

std::int64_t monotonic_ns() { return now_ns(CLOCK_MONOTONIC); }
std::int64_t wall_ns() { return now_ns(CLOCK_REALTIME); }

PeriodicTimer::PeriodicTimer(std::int64_t period_ns, std::int64_t max_catch_up)
    : period_ns_(period_ns), max_catch_up_(max_catch_up) {
  if (period_ns <= 0) {
    throw std::invalid_argument("timer period = " + std::to_string(period_ns) +
                                " ns: must be > 0");
  }
  if (max_catch_up < 1) {
    throw std::invalid_argument("timer max_catch_up = " + std::to_string(max_catch_up) +
                                ": must be >= 1");
  }
}

void PeriodicTimer::start() { start_at(monotonic_ns()); }

void PeriodicTimer::start_at(std::int64_t start_ns) {
  start_ns_ = start_ns;
  next_ = 0;
}

std::int64_t PeriodicTimer::wait_next() {
  std::int64_t now = monotonic_ns();
  // Overrun policy: too far behind -> skip to the tick due now.
  const std::int64_t behind = (now - due_ns(next_)) / period_ns_;
  if (behind > max_catch_up_) {
    skipped_ += static_cast<std::uint64_t>(behind);
    next_ += behind;
  }
  const std::int64_t due = due_ns(next_);
  while (now < due) {
    if (stop_requested()) return -1;
    const std::int64_t wake = std::min(due, now + kStopSliceNs);
    const timespec ts = to_timespec(wake);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    now = monotonic_ns();
  }
  if (stop_requested()) return -1;
  const double late = to_seconds(now - due);
  lateness_.add(late);
  if (now - due > period_ns_) ++late_;
  return next_++;
}

}  // namespace skyarm::runtime
