#include "common/monitor/latency_stats.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace skyarm::monitor {

void LatencyStats::add(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) {
    ++invalid_;
    return;
  }
  int bin = 0;
  if (seconds > kMin) {
    bin = static_cast<int>(std::floor(std::log10(seconds / kMin) * kBinsPerDecade));
    bin = std::clamp(bin, 0, kBins - 1);
  }
  ++bins_[static_cast<std::size_t>(bin)];
  if (count_ == 0) {
    min_ = max_ = seconds;
  } else {
    min_ = std::min(min_, seconds);
    max_ = std::max(max_, seconds);
  }
  ++count_;
}

double LatencyStats::percentile(double q) const {
  if (count_ == 0) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (int i = 0; i < kBins; ++i) {
    seen += bins_[static_cast<std::size_t>(i)];
    if (seen >= rank) {
      const double centre = kMin * std::pow(10.0, (i + 0.5) / kBinsPerDecade);
      return std::clamp(centre, min_, max_);
    }
  }
  return max_;
}

void WindowSeries::push(double t, double value) {
  if (!std::isfinite(t) || !std::isfinite(value)) return;
  items_.emplace_back(t, value);
  const double newest = std::max(t, items_.back().first);
  while (!items_.empty() && items_.front().first < newest - span_) items_.pop_front();
}

WindowSeries::Summary WindowSeries::summarize(double from, double to, double q) const {
  Summary s;
  std::vector<double> values;
  for (const auto& [t, v] : items_) {
    if (t < from || t > to) continue;
    values.push_back(v);
  }
  s.count = values.size();
  if (values.empty()) return s;
  s.max = *std::max_element(values.begin(), values.end());
  for (double v : values) s.sum += v;
  q = std::clamp(q, 0.0, 1.0);
  const auto rank = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank - 1), values.end());
  s.quantile = values[rank - 1];
  return s;
}

}  // namespace skyarm::monitor
