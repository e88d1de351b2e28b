// A* and the Dijkstra field against a brute-force shortest-path relaxation.
#include "simslam/explore/planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "explore/grid_art.h"
#include "simslam/core/rng.h"

namespace simslam {
namespace {

// Path costs are float sums of a few hundred steps.
constexpr double kCostTol = 1e-4;
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

// Bellman-Ford style relaxation until nothing changes: slow, obviously right.
std::vector<double> BruteForceCosts(const Costmap& costmap, const Eigen::Vector2i& start, double weight) {
  const int w = costmap.width(), h = costmap.height();
  std::vector<double> d(static_cast<size_t>(w) * h, std::numeric_limits<double>::infinity());
  d[costmap.Index(start.x(), start.y())] = 0.0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const double here = d[costmap.Index(x, y)];
        if (std::isinf(here)) continue;
        for (int k = 0; k < 8; ++k) {
          const int nx = x + kDx[k], ny = y + kDy[k];
          if (!costmap.InWindow(nx, ny) || costmap.Lethal(nx, ny)) continue;
          const double step = (k < 4 ? 1.0 : std::sqrt(2.0)) * costmap.frame.resolution *
                              (1.0 + weight * costmap.cost[costmap.Index(nx, ny)]);
          if (here + step < d[costmap.Index(nx, ny)] - 1e-12) {
            d[costmap.Index(nx, ny)] = here + step;
            changed = true;
          }
        }
      }
    }
  }
  return d;
}

// A random maze-like grid: walls of random segments in a free room.
OccupancyGrid RandomMaze(uint64_t seed, int w, int h) {
  Rng rng(seed);
  OccupancyGrid grid(w, h, 0.05, Eigen::Vector2d::Zero());
  std::fill(grid.cells.begin(), grid.cells.end(), OccupancyGrid::kFree);
  for (int i = 0; i < 12; ++i) {
    const bool horizontal = rng.Bernoulli(0.5);
    const int x = static_cast<int>(rng.UniformInt(0, w - 1)), y = static_cast<int>(rng.UniformInt(0, h - 1));
    const int length = static_cast<int>(rng.UniformInt(3, horizontal ? w : h));
    for (int k = 0; k < length; ++k) {
      const int cx = horizontal ? x + k : x, cy = horizontal ? y : y + k;
      if (cx < w && cy < h) grid.at(cx, cy) = OccupancyGrid::kOccupied;
    }
  }
  for (int i = 0; i < 30; ++i) {
    grid.at(static_cast<int>(rng.UniformInt(0, w - 1)), static_cast<int>(rng.UniformInt(0, h - 1))) =
        OccupancyGrid::kUnknown;
  }
  return grid;
}

void ExpectValidPath(const Costmap& costmap, const Path& path, const Eigen::Vector2i& goal) {
  ASSERT_FALSE(path.cells.empty());
  EXPECT_EQ(path.cells.back(), goal);
  for (size_t i = 0; i < path.cells.size(); ++i) {
    EXPECT_FALSE(costmap.Lethal(path.cells[i].x(), path.cells[i].y()));
    if (i > 0) {
      const Eigen::Vector2i d = path.cells[i] - path.cells[i - 1];
      EXPECT_LE(std::max(std::abs(d.x()), std::abs(d.y())), 1);
      EXPECT_NE(d, Eigen::Vector2i::Zero());
    }
  }
}

TEST(PlanAStar, OptimalOnUnitCostMazes) {
  CostmapOptions costmap_options;
  costmap_options.robot_radius_m = 0.0;
  costmap_options.inflation_radius_m = 0.0;
  costmap_options.unknown_cost = 0.0;
  PlannerOptions options;
  options.inflation_weight = 0.0;  // every step costs its length: unit costs
  int reached = 0, unreachable = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    const OccupancyGrid grid = RandomMaze(seed, 30, 25);
    const Costmap costmap = BuildCostmap(grid, costmap_options);
    const Eigen::Vector2i start(0, 0), goal(29, 24);
    if (costmap.Lethal(0, 0) || costmap.Lethal(29, 24)) continue;
    const std::vector<double> brute = BruteForceCosts(costmap, start, 0.0);
    const std::optional<Path> path = PlanAStar(costmap, start, goal, options);
    const double expected = brute[costmap.Index(goal.x(), goal.y())];
    if (std::isinf(expected)) {
      EXPECT_FALSE(path) << seed;
      ++unreachable;
      continue;
    }
    ASSERT_TRUE(path) << seed;
    ++reached;
    ExpectValidPath(costmap, *path, goal);
    EXPECT_NEAR(path->cost_m, expected, kCostTol) << seed;
    EXPECT_NEAR(path->length_m, expected, kCostTol) << seed;  // unit costs: cost is length
  }
  EXPECT_GE(reached, 10);  // the mazes test something, both ways
  EXPECT_GE(unreachable, 1);
}

TEST(PlanAStar, OptimalWithInflationAndTheFieldAgrees) {
  PlannerOptions options;  // inflation_weight 3
  for (uint64_t seed = 20; seed < 26; ++seed) {
    const OccupancyGrid grid = RandomMaze(seed, 40, 30);
    CostmapOptions costmap_options;
    costmap_options.robot_radius_m = 0.05;
    const Costmap costmap = BuildCostmap(grid, costmap_options);
    const Eigen::Vector2i start(2, 2);
    if (costmap.Lethal(2, 2)) continue;
    const std::vector<double> brute = BruteForceCosts(costmap, start, options.inflation_weight);
    const std::optional<DistanceField> field = ComputeDistanceField(costmap, start, options);
    ASSERT_TRUE(field);
    for (int y = 0; y < costmap.height(); ++y) {
      for (int x = 0; x < costmap.width(); ++x) {
        const double expected = brute[costmap.Index(x, y)];
        if (std::isinf(expected)) {
          EXPECT_FALSE(field->Reachable(x, y));
          continue;
        }
        ASSERT_NEAR(field->Cost(x, y), expected, kCostTol) << seed << " " << x << "," << y;
      }
    }
    const Eigen::Vector2i goal(37, 27);
    const std::optional<Path> path = PlanAStar(costmap, start, goal, options);
    if (!field->Reachable(goal.x(), goal.y())) {
      EXPECT_FALSE(path);
      continue;
    }
    ASSERT_TRUE(path);
    ExpectValidPath(costmap, *path, goal);
    EXPECT_NEAR(path->cost_m, field->Cost(goal.x(), goal.y()), kCostTol);
    const std::optional<Path> traced = field->PathTo(costmap, goal);
    ASSERT_TRUE(traced);
    ExpectValidPath(costmap, *traced, goal);
    EXPECT_NEAR(traced->cost_m, path->cost_m, kCostTol);
  }
}

TEST(PlanAStar, UnreachableBehindAWallIsNullopt) {
  const OccupancyGrid grid = testing::GridFromArt({"....#....", "....#....", "....#...."}, 0.05);
  CostmapOptions costmap_options;
  costmap_options.robot_radius_m = 0.0;
  const Costmap costmap = BuildCostmap(grid, costmap_options);
  EXPECT_FALSE(PlanAStar(costmap, Eigen::Vector2i(0, 1), Eigen::Vector2i(8, 1), PlannerOptions()));
  EXPECT_FALSE(
      PlanAStar(costmap, Eigen::Vector2i(0, 1), Eigen::Vector2i(4, 1), PlannerOptions()));  // goal lethal
  EXPECT_TRUE(PlanAStar(costmap, Eigen::Vector2i(0, 1), Eigen::Vector2i(3, 2), PlannerOptions()));
}

TEST(PlanAStar, StraightCorridorHasTheStraightLength) {
  OccupancyGrid grid(50, 5, 0.05, Eigen::Vector2d(1.0, -2.0));
  std::fill(grid.cells.begin(), grid.cells.end(), OccupancyGrid::kFree);
  CostmapOptions costmap_options;
  costmap_options.robot_radius_m = 0.0;
  const Costmap costmap = BuildCostmap(grid, costmap_options);
  const std::optional<Path> path =
      PlanAStar(costmap, Eigen::Vector2i(0, 2), Eigen::Vector2i(49, 2), PlannerOptions());
  ASSERT_TRUE(path);
  EXPECT_NEAR(path->length_m, 49 * 0.05, kCostTol);
  EXPECT_EQ(path->cells.size(), 50u);
  EXPECT_NEAR((path->points_world.front() - Eigen::Vector2d(1.025, -1.875)).norm(), 0.0, 1e-9);
}

TEST(SearchStart, EscapesFromALethalCell) {
  const OccupancyGrid grid = testing::GridFromArt({"#.......", "#.......", "#......."}, 0.05);
  CostmapOptions costmap_options;
  costmap_options.robot_radius_m = 0.08;  // cells at 0.05 m from the wall are lethal
  const Costmap costmap = BuildCostmap(grid, costmap_options);
  ASSERT_TRUE(costmap.Lethal(1, 1));
  const std::optional<Eigen::Vector2i> start = SearchStart(costmap, Eigen::Vector2i(1, 1), PlannerOptions());
  ASSERT_TRUE(start);
  EXPECT_EQ(*start, Eigen::Vector2i(2, 1));
  PlannerOptions no_escape;
  no_escape.escape_radius_m = 0.0;
  EXPECT_FALSE(SearchStart(costmap, Eigen::Vector2i(1, 1), no_escape));
}

}  // namespace
}  // namespace simslam
