#include "common/stats/latency_histogram.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace skyarm::stats {

void LatencyHistogram::add(double seconds) {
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
  sum_ += seconds;
}

void LatencyHistogram::reset() { *this = LatencyHistogram(); }

double LatencyHistogram::percentile(double q) const {
  if (count_ == 0) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  // Rank of the q-quantile (nearest-rank definition), 1-based.
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  if (rank == count_) return max_;  // the largest sample, exactly (also beyond the last bin)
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

std::string LatencyHistogram::summary_ms() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "n=%llu p50=%.3f ms p99=%.3f ms max=%.3f ms",
                static_cast<unsigned long long>(count_), p50() * 1e3, p99() * 1e3, max() * 1e3);
  return buf;
}

}  // namespace skyarm::stats
