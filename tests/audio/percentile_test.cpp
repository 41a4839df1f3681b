// interpolated_percentile (the error quantiles of eval doa / eval trigger) against quantiles
// worked out by hand with linear interpolation between order statistics.
#include "core/util/percentile.hpp"

#include <gtest/gtest.h>

TEST(Percentile, MatchesHandComputedInterpolatedQuantiles) {
  const std::vector<double> v = {4, 1, 3, 2};  // unsorted on purpose
  EXPECT_DOUBLE_EQ(startle::interpolated_percentile(v, 0.0), 1);
  EXPECT_DOUBLE_EQ(startle::interpolated_percentile(v, 1.0), 4);
  EXPECT_DOUBLE_EQ(startle::interpolated_percentile(v, 0.5), 2.5);    // between 2 and 3
  EXPECT_DOUBLE_EQ(startle::interpolated_percentile(v, 0.25), 1.75);  // position 0.75
  EXPECT_DOUBLE_EQ(startle::interpolated_percentile(v, 0.9), 3.7);    // position 2.7
  EXPECT_DOUBLE_EQ(startle::interpolated_percentile({7}, 0.3), 7);
  EXPECT_DOUBLE_EQ(startle::interpolated_percentile({}, 0.5), 0);
}
