#pragma once
/// @file
/// WindowSeries: the recent values of a signal with their timestamps (cause attribution looks
/// at the window before a broken check). The monitor's latency distributions are
/// stats::LatencyHistogram (common/stats/latency_histogram.h).
///
/// DDS-free and logging-free (the guarantee monitor's math core, usable offline by `skyarm
/// recheck`).

#include <cstdint>
#include <deque>
#include <utility>

namespace skyarm::monitor {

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
