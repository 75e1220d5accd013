#pragma once
/// @file
/// LatencyStats: count, p50/p99/max of durations without storing samples (monitor reports), and
/// WindowSeries: the recent values of a signal with their timestamps (cause attribution looks
/// at the window before a broken check).
///
/// DDS-free and logging-free (the guarantee monitor's math core, usable offline by `skyarm
/// recheck`). LatencyStats uses log-spaced bins, 50 per decade from 1 us to 1000 s: a
/// percentile is its bin's geometric centre (within 2.3 % of the true value), clamped to the
/// exact min and max; count and max are exact. Negative or non-finite values are counted as
/// invalid and otherwise ignored (a clock step between hosts, a corrupt header).

#include <array>
#include <cstdint>
#include <deque>
#include <utility>

namespace skyarm::monitor {

class LatencyStats {
 public:
  static constexpr double kMin = 1e-6;  ///< s
  static constexpr int kDecades = 9;
  static constexpr int kBinsPerDecade = 50;
  static constexpr int kBins = kDecades * kBinsPerDecade;

  void add(double seconds);
  std::uint64_t count() const { return count_; }
  std::uint64_t invalid() const { return invalid_; }
  /// Nearest-rank q-quantile, q in [0, 1]; 0 when empty.
  double percentile(double q) const;
  double p50() const { return percentile(0.5); }
  double p99() const { return percentile(0.99); }
  double max() const { return count_ ? max_ : 0.0; }

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::uint64_t invalid_ = 0;
  double min_ = 0.0;
  double max_ = 0.0;
};

/// (time, value) pairs no older than `span` behind the newest time pushed. Times must be
/// non-decreasing per series (an older one is still stored, and dropped with its neighbours).
class WindowSeries {
 public:
  explicit WindowSeries(double span = 1.0) : span_(span) {}
  void set_span(double span) { span_ = span; }
  void push(double t, double value);
  void clear() { items_.clear(); }
  /// Values with t in [from, to]: their count, max and nearest-rank q-quantile.
  struct Summary {
    std::size_t count = 0;
    double max = 0.0;
    double sum = 0.0;
    double quantile = 0.0;
  };
  Summary summarize(double from, double to, double q) const;
  bool empty() const { return items_.empty(); }

 private:
  double span_;
  std::deque<std::pair<double, double>> items_;
};

}  // namespace skyarm::monitor
