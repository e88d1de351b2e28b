// Frontiers of the SLAM's occupancy grid (free cells next to unknown ones):
// wavefront detection from the robot, 8-connected clustering, a minimum
// size, a goal point and a utility = information gain against path cost.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "simslam/core/grid.h"
#include "simslam/explore/planner.h"

namespace simslam {

struct FrontierOptions {
  // A free cell is a frontier cell when one of its 4 (explore_lite) or 8
  // neighbours is unknown.
  int unknown_neighbourhood = 4;
  // Clusters shorter than this are dropped (explore_lite's min_frontier_size):
  // single unknown cells in a seen room are sensor holes, not places to go.
  double min_frontier_size_m = 0.75;
  // utility = gain_scale * size_m - potential_scale * path_cost_m
  // (explore_lite's defaults; the path cost is in metres, scaled once).
  double gain_scale = 1.0;
  double potential_scale = 3.0;
  // When no cell of a frontier is reachable in the costmap (all within the
  // robot radius of a wall), its goal is the reachable cell nearest the
  // centroid within this radius; beyond that the frontier is unreachable.
  double goal_search_radius_m = 0.5;

  bool IsValid(std::string* why) const;
};

struct Frontier {
  std::vector<Eigen::Vector2i> cells;  // grid cells (x, y)
  // Extent: cell count * resolution (explore_lite's measure; a diagonal
  // frontier counts its cells, i.e. the area it can reveal per cell).
  double size_m = 0.0;
  Eigen::Vector2d centroid_world = Eigen::Vector2d::Zero();
  Eigen::Vector2i goal_cell = Eigen::Vector2i::Zero();
  Eigen::Vector2d goal_world = Eigen::Vector2d::Zero();
  double path_cost_m = 0.0;  // from the distance field at the goal cell
  double utility = 0.0;
};

// True when (x, y) is free and has an unknown neighbour (4 or 8).
bool IsFrontierCell(const OccupancyGrid& grid, int x, int y, int neighbourhood);

// Wavefront frontier detection: a breadth-first search from `robot_cell`
// through free cells (8-connected) visits the reachable free space; its
// frontier cells are clustered 8-connected. Without a distance field the goal
// is the cluster's cell nearest its centroid and the utility counts only the
// gain. With the planner's field (from the robot, on the inflated costmap) a
// goal must be reachable in it, the frontier is dropped otherwise, and the
// path cost is the field's. Sorted by decreasing utility. A robot cell that is
// not free starts the search from the nearest free cell within
// `goal_search_radius_m`.
std::vector<Frontier> FindFrontiers(const OccupancyGrid& grid, const Eigen::Vector2i& robot_cell,
                                    const FrontierOptions& options, const DistanceField* field = nullptr);

}  // namespace simslam
