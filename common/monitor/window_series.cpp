#include "common/monitor/window_series.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace skyarm::monitor {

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
