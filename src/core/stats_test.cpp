// The shared statistics (core/stats.h) on values whose answers are known by hand.
#include "alight/core/stats.h"

#include <gtest/gtest.h>

namespace alight {
namespace {

TEST(Stats, MeanStdMedianAndNearestRankQuantile) {
  const std::vector<double> v = {4, 1, 3, 2, 5};
  EXPECT_DOUBLE_EQ(mean(v), 3.0);
  EXPECT_DOUBLE_EQ(sample_std(v), std::sqrt(2.5));  // sum of squares 10 over n - 1 = 4
  EXPECT_DOUBLE_EQ(median(v), 3.0);
  EXPECT_DOUBLE_EQ(nearest_rank_quantile(v, 0.95), 5.0);  // ceil(4.75) = 5th smallest
  EXPECT_DOUBLE_EQ(nearest_rank_quantile(v, 0.5), 3.0);   // ceil(2.5) = 3rd
  EXPECT_DOUBLE_EQ(nearest_rank_quantile(v, 0.0), 1.0);
  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_DOUBLE_EQ(nearest_rank_quantile(hundred, 0.95), 95.0);
}

TEST(Stats, EmptyAndSingleValues) {
  EXPECT_EQ(mean({}), 0.0);
  EXPECT_EQ(sample_std({7.0}), 0.0);
  EXPECT_EQ(median({}), 0.0);
  EXPECT_EQ(nearest_rank_quantile({}, 0.95), 0.0);
  EXPECT_EQ(nearest_rank_quantile({7.0}, 0.95), 7.0);
}

}  // namespace
}  // namespace alight
