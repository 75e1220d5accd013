#pragma once
/// @file
/// The one conversion between durations as SkyArm configures and reports them (seconds, a YAML
/// double) and as its clocks count them (integer nanoseconds of CLOCK_MONOTONIC or
/// CLOCK_REALTIME, common/runtime/clock.h). Header-only and DDS-free: the monitor's core, the
/// tools and every process use it, so no code multiplies by 1e9 or 1e-9 on its own.

#include <chrono>
#include <cstdint>

namespace skyarm::config {

/// A duration configured in seconds as nanoseconds, rounded to the nearest.
inline std::chrono::nanoseconds from_seconds(double seconds) {
  return std::chrono::round<std::chrono::nanoseconds>(std::chrono::duration<double>(seconds));
}

/// A nanosecond interval (a difference of clock readings) in seconds.
inline double to_seconds(std::int64_t ns) {
  return std::chrono::duration<double>(std::chrono::nanoseconds(ns)).count();
}

}  // namespace skyarm::config
