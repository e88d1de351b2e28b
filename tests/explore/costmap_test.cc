// The costmap's distance transform and costs against brute force.
#include "simslam/explore/costmap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "explore/grid_art.h"
#include "simslam/core/rng.h"

namespace simslam {
namespace {

// Float storage of distances up to a few metres.
constexpr double kDistanceTol = 1e-5;

TEST(SquaredDistanceTransform, EqualsBruteForceOnRandomImages) {
  Rng rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = static_cast<int>(rng.UniformInt(1, 40)), h = static_cast<int>(rng.UniformInt(1, 40));
    const double density = rng.Uniform(0.0, 0.2);
    std::vector<bool> seed(static_cast<size_t>(w) * h);
    for (size_t i = 0; i < seed.size(); ++i) seed[i] = rng.Bernoulli(density);
    const std::vector<float> d2 = SquaredDistanceTransform(seed, w, h);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double best = std::numeric_limits<double>::infinity();
        for (int sy = 0; sy < h; ++sy) {
          for (int sx = 0; sx < w; ++sx) {
            if (seed[static_cast<size_t>(sy) * w + sx])
              best = std::min(best, double((x - sx) * (x - sx) + (y - sy) * (y - sy)));
          }
        }
        const float got = d2[static_cast<size_t>(y) * w + x];
        if (std::isinf(best)) {
          EXPECT_TRUE(std::isinf(got)) << trial << " " << x << "," << y;
        } else {
          EXPECT_EQ(got, static_cast<float>(best)) << trial << " " << x << "," << y;  // exact: integers
        }
      }
    }
  }
}

TEST(BuildCostmap, LethalAndInflationAtKnownDistances) {
  // One occupied cell in a known free room, 5 cm cells.
  OccupancyGrid grid(41, 41, 0.05, Eigen::Vector2d::Zero());
  std::fill(grid.cells.begin(), grid.cells.end(), OccupancyGrid::kFree);
  grid.at(20, 20) = OccupancyGrid::kOccupied;
  CostmapOptions options;  // robot 0.18 m, inflation 0.25 m, decay 10/m
  const Costmap costmap = BuildCostmap(grid, options);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      const double d = std::hypot(x - 20, y - 20) * 0.05;
      const size_t i = costmap.Index(x, y);
      ASSERT_NEAR(costmap.obstacle_distance_m[i], d, kDistanceTol);
      if (d < options.robot_radius_m) {
        EXPECT_TRUE(costmap.Lethal(x, y)) << x << "," << y;
      } else if (d < options.robot_radius_m + options.inflation_radius_m) {
        EXPECT_NEAR(costmap.cost[i], std::exp(-10.0 * (d - 0.18)), 1e-6) << x << "," << y;
      } else {
        EXPECT_EQ(costmap.cost[i], 0.0f) << x << "," << y;
      }
    }
  }
  EXPECT_TRUE(costmap.Lethal(23, 20));   // 0.15 m
  EXPECT_FALSE(costmap.Lethal(24, 20));  // 0.20 m
  EXPECT_NEAR(costmap.cost[costmap.Index(24, 20)], std::exp(-0.2), 1e-6);
}

TEST(BuildCostmap, UnknownIsTraversableAtCostOrLethal) {
  const OccupancyGrid grid = testing::GridFromArt({"??????", "......", "......"}, 0.05);
  CostmapOptions options;
  options.robot_radius_m = 0.0;
  options.inflation_radius_m = 0.0;
  options.unknown_cost = 0.5;
  Costmap costmap = BuildCostmap(grid, options);
  EXPECT_FLOAT_EQ(costmap.cost[costmap.Index(2, 2)], 0.5f);
  EXPECT_FLOAT_EQ(costmap.cost[costmap.Index(2, 1)], 0.0f);
  options.unknown_is_lethal = true;
  costmap = BuildCostmap(grid, options);
  EXPECT_TRUE(costmap.Lethal(2, 2));
  EXPECT_FALSE(costmap.Lethal(2, 1));
}

TEST(BuildCostmap, WindowIsTheKnownBoxPlusTheMargin) {
  OccupancyGrid grid(100, 80, 0.05, Eigen::Vector2d::Zero());
  for (int y = 30; y < 40; ++y) {
    for (int x = 50; x < 60; ++x) grid.at(x, y) = OccupancyGrid::kFree;
  }
  grid.at(55, 35) = OccupancyGrid::kOccupied;
  CostmapOptions options;
  options.window_margin_m = 0.5;  // 10 cells
  const Costmap costmap = BuildCostmap(grid, options);
  EXPECT_EQ(costmap.x0, 40);
  EXPECT_EQ(costmap.x1, 70);
  EXPECT_EQ(costmap.y0, 20);
  EXPECT_EQ(costmap.y1, 50);
  // Inside the window distances are exact even in unknown cells.
  EXPECT_NEAR(costmap.obstacle_distance_m[costmap.Index(45, 35)], 0.5, kDistanceTol);
  // An empty grid has an empty window.
  const Costmap empty = BuildCostmap(OccupancyGrid(10, 10, 0.05, Eigen::Vector2d::Zero()), options);
  EXPECT_EQ(empty.x0, empty.x1);
}

TEST(CostmapOptions, InvalidValuesAreNamed) {
  CostmapOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why));
  options.unknown_cost = 2.0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("unknown_cost"), std::string::npos);
}

}  // namespace
}  // namespace simslam
