#pragma once
/// @file
/// LatencyHistogram: p50/p99/max of durations without storing samples or allocating.
///
/// Log-spaced bins, 100 per decade from 100 ns to 100 s (900 bins): a percentile is reported as
/// its bin's geometric centre, within 1.2 % of the true value; min, max, mean and count are
/// exact, and so is the 1-quantile (the max). Values below the first bin land in it, above the
/// last in the last one. Adding a sample is O(1) and never allocates, so it is safe on the loop path.
/// Not thread-safe: one owner (the loop). No dependencies: the runtime, the monitor core and
/// the tools share it.

#include <array>
#include <cstdint>
#include <string>

namespace skyarm::stats {

class LatencyHistogram {
 public:
  static constexpr double kMin = 1e-7;  ///< s
  static constexpr int kDecades = 9;
  static constexpr int kBinsPerDecade = 100;
  static constexpr int kBins = kDecades * kBinsPerDecade;

  /// Adds one duration in seconds. Negative or non-finite values are counted as invalid.
  void add(double seconds);
  void reset();

  std::uint64_t count() const { return count_; }
  std::uint64_t invalid() const { return invalid_; }
  /// q in [0, 1]; 0 when empty.
  double percentile(double q) const;
  double p50() const { return percentile(0.5); }
  double p99() const { return percentile(0.99); }
  double max() const { return count_ ? max_ : 0.0; }
  double min() const { return count_ ? min_ : 0.0; }
  double mean() const { return count_ ? sum_ / static_cast<double>(count_) : 0.0; }

  /// "n=1000 p50=0.123 ms p99=0.456 ms max=1.234 ms".
  std::string summary_ms() const;

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::uint64_t invalid_ = 0;
  double sum_ = 0.0;
  double min_ = 0.0;
  double max_ = 0.0;
};

}  // namespace skyarm::stats
