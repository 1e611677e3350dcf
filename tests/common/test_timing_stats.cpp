// TimingStats' histogram quantiles and merging.
#include <gtest/gtest.h>

#include "common/core/timing_stats.hpp"

namespace swarm {
namespace {

TEST(TimingStats, QuantilesWithinOneBinAndExactMax) {
  TimingStats s;
  for (int i = 1; i <= 1000; ++i) s.add(0.01 * i);  // 0.01 .. 10 ms, median 5.005
  EXPECT_EQ(s.count(), 1000u);
  EXPECT_NEAR(s.quantileMs(0.5), 5.0, 5.0 * 0.13);  // one bin is 12 % wide
  EXPECT_NEAR(s.quantileMs(0.99), 9.9, 9.9 * 0.13);
  EXPECT_DOUBLE_EQ(s.maxMs(), 10.0);
  EXPECT_NEAR(s.meanMs(), 5.005, 1e-9);
  s.add(std::nan(""));
  s.add(-1.0);
  EXPECT_EQ(s.count(), 1000u);  // not durations
}

TEST(TimingStats, MergingIsLikeAddingEverything) {
  TimingStats a, b, all;
  for (int i = 0; i < 100; ++i) {
    a.add(0.1 * i);
    all.add(0.1 * i);
    b.add(3.0 + i);
    all.add(3.0 + i);
  }
  a.merge(b);
  EXPECT_EQ(a.count(), all.count());
  EXPECT_DOUBLE_EQ(a.totalMs(), all.totalMs());
  EXPECT_EQ(a.bins(), all.bins());
  EXPECT_DOUBLE_EQ(a.quantileMs(0.5), all.quantileMs(0.5));
  const TimingStats c = TimingStats::fromParts(a.count(), a.totalMs(), a.maxMs(), a.bins());
  EXPECT_DOUBLE_EQ(c.quantileMs(0.9), a.quantileMs(0.9));
}

}  // namespace
}  // namespace swarm
