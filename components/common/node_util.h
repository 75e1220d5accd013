#pragma once
/// @file
/// Small helpers shared by the component nodes (no control math here).

#include <chrono>
#include <cstdint>
#include <string>

#include <spdlog/spdlog.h>

#include "common/runtime/clock.h"

namespace skyarm::components {

/// Lets one message through per interval, and counts what it suppressed, so that a flood of
/// bad samples is visible in the log without drowning it.
class RateLimitedLog {
 public:
  explicit RateLimitedLog(std::chrono::nanoseconds interval) : interval_ns_(interval.count()) {}
  /// True if a message may be logged now.
  bool allow() {
    const std::int64_t now = runtime::monotonic_ns();
    if (last_ns_ != 0 && now - last_ns_ < interval_ns_) {
      ++suppressed_;
      return false;
    }
    if (suppressed_ > 0) spdlog::warn("({} similar messages suppressed)", suppressed_);
    suppressed_ = 0;
    last_ns_ = now;
    return true;
  }

 private:
  std::int64_t interval_ns_;
  std::int64_t last_ns_ = 0;
  std::uint64_t suppressed_ = 0;
};

}  // namespace skyarm::components
