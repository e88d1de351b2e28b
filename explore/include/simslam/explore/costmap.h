// The inflated costmap the planner searches: lethal cells (an occupied cell
// within the robot radius), an inflation cost that decays beyond it, and a
// cost for unknown cells, built from the SLAM's occupancy grid.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "simslam/core/grid.h"

namespace simslam {

struct CostmapOptions {
  // Robot footprint radius: cell centres closer than this to an occupied
  // cell's centre are lethal (the robot's centre may never be there).
  double robot_radius_m = 0.18;
  // Band beyond the robot radius where the inflation cost decays from 1 to 0;
  // paths keep away from walls when there is room (move_base's inflation layer).
  double inflation_radius_m = 0.25;
  // Exponential decay rate of the inflation cost per metre beyond the robot
  // radius (ROS's cost_scaling_factor, there 10/m); cost = exp(-rate * d).
  double inflation_decay_per_m = 10.0;
  // Unknown cells are traversable at this cost (in [0, 1], like inflation)
  // so that paths can reach frontiers, which lie at the edge of the unknown.
  // With `unknown_is_lethal` they are never crossed (for a return to start).
  double unknown_cost = 0.5;
  bool unknown_is_lethal = false;
  // Cells computed beyond the bounding box of the known cells: the search
  // window. Nothing outside it matters (no obstacle, no frontier lies there),
  // so the cost of a rebuild scales with the explored area, not the grid.
  double window_margin_m = 1.0;

  bool IsValid(std::string* why) const;
};

// Per-cell values, row-major like the grid. Outside the window every cell is
// unknown and has no obstacle within reach.
struct Costmap {
  static constexpr float kLethal = -1.0f;

  OccupancyGrid frame;  // the grid's size, resolution and origin; cells left empty
  // Exact Euclidean distance (metres, centre to centre) to the nearest
  // occupied cell, +inf when there is none (2-pass Felzenszwalb-Huttenlocher
  // squared-distance transform, so no chamfer error along diagonals).
  std::vector<float> obstacle_distance_m;
  // kLethal, or a traversal cost in [0, 1] (max of inflation and unknown costs).
  std::vector<float> cost;
  std::vector<int8_t> occupancy;  // the grid's cells, for frontier tests
  // Search window [x0, x1) x [y0, y1): the known cells' bounding box plus the margin.
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;

  int width() const { return frame.width; }
  int height() const { return frame.height; }
  size_t Index(int x, int y) const { return static_cast<size_t>(y) * frame.width + x; }
  bool InWindow(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
  bool Lethal(int x, int y) const { return cost[Index(x, y)] == kLethal; }
};

Costmap BuildCostmap(const OccupancyGrid& grid, const CostmapOptions& options);

// Exact squared Euclidean distance transform (in cells^2) of a w x h binary
// image (`seed` true = distance 0), Felzenszwalb & Huttenlocher 2012: one 1D
// lower-envelope-of-parabolas pass over columns, then one over rows.
// Unreachable (no seed at all) gives +inf.
std::vector<float> SquaredDistanceTransform(const std::vector<bool>& seed, int w, int h);

}  // namespace simslam
