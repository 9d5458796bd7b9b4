#include <compctl/core/statistics.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace compctl {
namespace {

TEST(Statistics, QuantilesInterpolateLikeNumpy) {
  // numpy.percentile([7, 1, 3, 9], [0, 25, 50, 75, 100]) = [1, 2.5, 5, 7.5, 9]
  const std::vector<double> v{7, 1, 3, 9};
  EXPECT_EQ(quantile(v, 0.0), 1.0);
  EXPECT_EQ(quantile(v, 0.25), 2.5);
  EXPECT_EQ(median(v), 5.0);
  EXPECT_EQ(quantile(v, 0.75), 7.5);
  EXPECT_EQ(quantile(v, 1.0), 9.0);
  EXPECT_EQ(median({4}), 4.0);
  EXPECT_TRUE(std::isnan(median({})));
  EXPECT_THROW(quantile(v, 1.5), std::invalid_argument);
}

}  // namespace
}  // namespace compctl
