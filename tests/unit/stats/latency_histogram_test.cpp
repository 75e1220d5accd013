// stats::LatencyHistogram (common/stats/latency_histogram.h): percentiles within one bin of the
// exact value, exact count/min/max, invalid samples counted apart, out-of-range values clamped.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "common/stats/latency_histogram.h"

namespace skyarm::stats {
namespace {

TEST(LatencyHistogram, PercentilesAreWithinOneBinOfTheExactValue) {
  LatencyHistogram h;
  for (int i = 1; i <= 1000; ++i) h.add(i * 1e-6);  // 1 us .. 1 ms
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_NEAR(h.p50(), 500e-6, 500e-6 * 0.024);
  EXPECT_NEAR(h.p99(), 990e-6, 990e-6 * 0.024);
  EXPECT_DOUBLE_EQ(h.max(), 1e-3);
  EXPECT_DOUBLE_EQ(h.min(), 1e-6);
  EXPECT_NEAR(h.mean(), 500.5e-6, 1e-12);
}

TEST(LatencyHistogram, NegativeAndNonFiniteValuesAreCountedAsInvalidOnly) {
  LatencyHistogram h;
  h.add(2e-3);
  h.add(-1.0);
  h.add(std::numeric_limits<double>::quiet_NaN());
  h.add(std::numeric_limits<double>::infinity());
  EXPECT_EQ(h.invalid(), 3u);
  EXPECT_EQ(h.count(), 1u);
  EXPECT_DOUBLE_EQ(h.p99(), 2e-3);
}

TEST(LatencyHistogram, ValuesOutsideTheBinsKeepExactExtremesAndEmptyIsZero) {
  LatencyHistogram h;
  EXPECT_EQ(h.p50(), 0.0);
  EXPECT_EQ(h.max(), 0.0);
  h.add(0.0);
  h.add(1e-9);   // below the first bin (100 ns)
  h.add(500.0);  // above the last (100 s)
  EXPECT_EQ(h.count(), 3u);
  EXPECT_DOUBLE_EQ(h.min(), 0.0);
  EXPECT_DOUBLE_EQ(h.max(), 500.0);
  EXPECT_DOUBLE_EQ(h.percentile(1.0), 500.0);  // clamped to the exact max
  EXPECT_LE(h.p50(), 1e-7 * std::pow(10.0, 1.0 / LatencyHistogram::kBinsPerDecade));
  h.reset();
  EXPECT_EQ(h.count(), 0u);
}

TEST(LatencyHistogram, SummaryIsInMilliseconds) {
  LatencyHistogram h;
  h.add(1e-3);
  EXPECT_EQ(h.summary_ms(), "n=1 p50=1.000 ms p99=1.000 ms max=1.000 ms");
}

}  // namespace
}  // namespace skyarm::stats
