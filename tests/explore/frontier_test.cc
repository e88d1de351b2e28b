// Frontier detection and clustering on hand-drawn grids with known answers.
#include "simslam/explore/frontier.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <utility>

#include "explore/grid_art.h"

namespace simslam {
namespace {

using testing::GridFromArt;
using CellSet = std::set<std::pair<int, int>>;

constexpr double kRes = 0.1;
constexpr double kTol = 1e-9;

CellSet Cells(const Frontier& f) {
  CellSet s;
  for (const Eigen::Vector2i& c : f.cells) s.emplace(c.x(), c.y());
  return s;
}

// The art's row index r maps to y = height - 1 - r.
std::pair<int, int> At(int x, int row, int height) { return {x, height - 1 - row}; }

const std::vector<std::string> kRooms = {
    "############",  // 0
    "#..........?",  // 1
    "#..........?",  // 2
    "#..........?",  // 3
    "#..........?",  // 4
    "#..........?",  // 5
    "#..........#",  // 6
    "####..######",  // 7  a 2-cell gap onto unknown: under the minimum size
    "####??######",  // 8
    "############",  // 9
    "#..????....#",  // 10 frontiers behind the wall: unreachable
    "############",  // 11
};

TEST(FrontierCell, FourAndEightNeighbourhoods) {
  const OccupancyGrid grid = GridFromArt({"?..", "...", "..."}, kRes);
  EXPECT_FALSE(IsFrontierCell(grid, 1, 1, 4));
  EXPECT_TRUE(IsFrontierCell(grid, 1, 1, 8));
  EXPECT_TRUE(IsFrontierCell(grid, 1, 2, 4));   // beside the unknown corner
  EXPECT_FALSE(IsFrontierCell(grid, 0, 2, 8));  // the unknown cell itself
  EXPECT_FALSE(IsFrontierCell(grid, 2, 0, 8));
}

TEST(FindFrontiers, ExactCellsSmallDroppedUnreachableIgnored) {
  const OccupancyGrid grid = GridFromArt(kRooms, kRes);
  const int h = grid.height;
  FrontierOptions options;
  options.min_frontier_size_m = 0.3;  // 3 cells: the 2-cell gap is dropped
  const std::vector<Frontier> frontiers = FindFrontiers(grid, Eigen::Vector2i(3, h - 1 - 3), options);
  ASSERT_EQ(frontiers.size(), 1u);
  CellSet expected;
  for (int row = 1; row <= 5; ++row) expected.insert(At(10, row, h));
  EXPECT_EQ(Cells(frontiers[0]), expected);
  EXPECT_NEAR(frontiers[0].size_m, 5 * kRes, kTol);
  // Five cells in a column: the centroid is the middle one's centre, and so is the goal.
  EXPECT_EQ(frontiers[0].goal_cell, Eigen::Vector2i(10, h - 1 - 3));
  EXPECT_NEAR((frontiers[0].centroid_world - grid.CellCenter(10, h - 1 - 3)).norm(), 0.0, kTol);
  EXPECT_NEAR(frontiers[0].utility, frontiers[0].size_m, kTol);  // no field: gain only

  options.min_frontier_size_m = 0.2;  // now the gap counts too
  const std::vector<Frontier> both = FindFrontiers(grid, Eigen::Vector2i(3, h - 1 - 3), options);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(Cells(both[1]), (CellSet{At(4, 7, h), At(5, 7, h)}));
  EXPECT_NEAR(both[1].size_m, 2 * kRes, kTol);
}

TEST(FindFrontiers, MinimumSizeIsInclusive) {
  const OccupancyGrid grid = GridFromArt(kRooms, kRes);
  FrontierOptions options;
  options.min_frontier_size_m = 0.5;  // exactly the 5-cell column
  EXPECT_EQ(FindFrontiers(grid, Eigen::Vector2i(3, 8), options).size(), 1u);
  options.min_frontier_size_m = 0.5 + 1e-6;
  EXPECT_TRUE(FindFrontiers(grid, Eigen::Vector2i(3, 8), options).empty());
}

TEST(FindFrontiers, RobotInTheSealedRoomFindsOnlyItsFrontiers) {
  const OccupancyGrid grid = GridFromArt(kRooms, kRes);
  const int h = grid.height;
  FrontierOptions options;
  options.min_frontier_size_m = 0.1;
  const std::vector<Frontier> frontiers = FindFrontiers(grid, Eigen::Vector2i(1, h - 1 - 10), options);
  ASSERT_EQ(frontiers.size(), 1u);  // the cells right of the unknown strip are another room
  EXPECT_EQ(Cells(frontiers[0]), (CellSet{At(2, 10, h)}));
}

TEST(FindFrontiers, DiagonalCellsFormOneCluster) {
  // A staircase edge: frontier cells touch only at corners with 4-neighbour
  // detection, and 8-connected clustering joins them.
  const OccupancyGrid grid =
      GridFromArt({"....?????", ".....????", "......???", ".......??", "........?"}, kRes);
  FrontierOptions options;
  options.min_frontier_size_m = 0.0;
  const std::vector<Frontier> frontiers = FindFrontiers(grid, Eigen::Vector2i(0, 0), options);
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_EQ(frontiers[0].cells.size(), 5u);
}

TEST(FindFrontiers, NoFreeCellNearTheRobotFindsNothing) {
  const OccupancyGrid grid = GridFromArt({"?????", "?????", "?????"}, kRes);
  EXPECT_TRUE(FindFrontiers(grid, Eigen::Vector2i(2, 1), FrontierOptions()).empty());
}

TEST(FindFrontiers, UtilityUsesThePlannersPathCostInMetres) {
  // A corridor 9 cells long; without inflation or a footprint every free step costs its length.
  const OccupancyGrid grid =
      GridFromArt({"###########", "#.........?", "#.........?", "#.........?", "###########"}, kRes);
  CostmapOptions costmap_options;
  costmap_options.robot_radius_m = 0.0;
  costmap_options.inflation_radius_m = 0.0;
  const Costmap costmap = BuildCostmap(grid, costmap_options);
  const Eigen::Vector2i robot(1, 2);
  const std::optional<DistanceField> field = ComputeDistanceField(costmap, robot, PlannerOptions());
  ASSERT_TRUE(field);
  FrontierOptions options;
  options.min_frontier_size_m = 0.0;
  const std::vector<Frontier> frontiers = FindFrontiers(grid, robot, options, &*field);
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_EQ(frontiers[0].goal_cell, Eigen::Vector2i(9, 2));
  EXPECT_NEAR(frontiers[0].path_cost_m, 8 * kRes, 1e-5);
  EXPECT_NEAR(frontiers[0].utility, 1.0 * 3 * kRes - 3.0 * 8 * kRes, 1e-5);
}

TEST(FindFrontiers, SortedByUtilityNearBeatsFarOfEqualSize) {
  const OccupancyGrid grid =
      GridFromArt({"#####################", "?...................?", "?...................?",
                   "?...................?", "#####################"},
                  kRes);
  const Costmap costmap =
      BuildCostmap(grid, CostmapOptions{.robot_radius_m = 0.0, .inflation_radius_m = 0.0});
  const Eigen::Vector2i robot(5, 2);
  const std::optional<DistanceField> field = ComputeDistanceField(costmap, robot, PlannerOptions());
  ASSERT_TRUE(field);
  FrontierOptions options;
  options.min_frontier_size_m = 0.0;
  const std::vector<Frontier> frontiers = FindFrontiers(grid, robot, options, &*field);
  ASSERT_EQ(frontiers.size(), 2u);
  EXPECT_EQ(frontiers[0].goal_cell.x(), 1);  // 4 cells away, the other 15
  EXPECT_GT(frontiers[0].utility, frontiers[1].utility);
}

TEST(FindFrontiers, GoalFallsBackToAReachableCellWhenTheFrontierIsInsideTheFootprint) {
  // A frontier in a 3-cell-wide corridor end: every frontier cell is within
  // the robot radius of a wall, so the goal is the nearest reachable cell.
  const OccupancyGrid grid = GridFromArt({"#########", "#.......#", "#.......#", "#.......#", "#.......#",
                                          "#.......#", "###...###", "###???###"},
                                         0.05);
  CostmapOptions costmap_options;
  costmap_options.robot_radius_m = 0.12;  // 2.4 cells: the whole 3-wide gap and the row above it are lethal
  const Costmap costmap = BuildCostmap(grid, costmap_options);
  const Eigen::Vector2i robot(4, 5);
  const std::optional<DistanceField> field = ComputeDistanceField(costmap, robot, PlannerOptions());
  ASSERT_TRUE(field);
  FrontierOptions options;
  options.min_frontier_size_m = 0.0;
  const std::vector<Frontier> frontiers = FindFrontiers(grid, robot, options, &*field);
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_TRUE(field->Reachable(frontiers[0].goal_cell.x(), frontiers[0].goal_cell.y()));
  EXPECT_TRUE(costmap.Lethal(4, 1));
  EXPECT_TRUE(costmap.Lethal(4, 2));
  EXPECT_EQ(frontiers[0].goal_cell, Eigen::Vector2i(4, 3));  // nearest the centroid (4, 1) and reachable
}

}  // namespace
}  // namespace simslam
