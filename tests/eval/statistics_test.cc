// ErrorStatistics on lists with hand-computed answers.
#include "simslam/eval/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace simslam {
namespace {

constexpr double kExact = 1e-12;

TEST(StatisticsTest, EvenCountMedianAndPopulationStd) {
  // 1, 2, 3, 6: mean 3, median 2.5, var (4 + 1 + 0 + 9) / 4 = 3.5, rmse sqrt(50 / 4).
  const ErrorStatistics s = ComputeErrorStatistics({6, 1, 3, 2});
  EXPECT_EQ(s.n, 4u);
  EXPECT_NEAR(s.mean, 3.0, kExact);
  EXPECT_NEAR(s.median, 2.5, kExact);
  EXPECT_NEAR(s.std, std::sqrt(3.5), kExact);
  EXPECT_NEAR(s.rmse, std::sqrt(12.5), kExact);
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 6.0);
}

TEST(StatisticsTest, OddCountMedianAndEmptyList) {
  EXPECT_EQ(ComputeErrorStatistics({5, 1, 4}).median, 4.0);
  const ErrorStatistics empty = ComputeErrorStatistics({});
  EXPECT_EQ(empty.n, 0u);
  EXPECT_EQ(empty.rmse, 0.0);
}

}  // namespace
}  // namespace simslam
