// Global planning on the inflated costmap: A* between two cells and a
// Dijkstra cost field from the robot (the frontier utility's path cost).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "simslam/explore/costmap.h"

namespace simslam {

struct PlannerOptions {
  // Step cost = length_m * (1 + inflation_weight * cost of the cell entered):
  // with 3, a cell at full inflation cost counts as 4x its length, so paths
  // keep off walls but still go through a doorway.
  double inflation_weight = 3.0;
  // When the robot's own cell is lethal (drift, a new wall in the map) the
  // search starts from the nearest non-lethal cell within this radius.
  double escape_radius_m = 0.5;

  bool IsValid(std::string* why) const;
};

struct Path {
  std::vector<Eigen::Vector2i> cells;         // start to goal, 8-connected
  std::vector<Eigen::Vector2d> points_world;  // the cells' centres
  double length_m = 0.0;                      // geometric length
  double cost_m = 0.0;                        // weighted length, what the search minimised
};

// The cell the search starts from for a robot at `start` (itself, or the
// nearest non-lethal cell within the escape radius); nullopt when none.
std::optional<Eigen::Vector2i> SearchStart(const Costmap& costmap, const Eigen::Vector2i& start,
                                           const PlannerOptions& options);

// A* with 8 neighbours and the octile heuristic (admissible: every step costs
// at least its length), so the path has minimal cost. Lethal cells and cells
// outside the window are never entered; nullopt when the goal is unreachable.
std::optional<Path> PlanAStar(const Costmap& costmap, const Eigen::Vector2i& start,
                              const Eigen::Vector2i& goal, const PlannerOptions& options);

// Dijkstra from one cell over the window: cost_m per cell (+inf unreachable)
// and each cell's predecessor, so the path to any cell costs no second search.
struct DistanceField {
  int width = 0, height = 0;
  Eigen::Vector2i source = Eigen::Vector2i::Zero();  // where the search started
  std::vector<float> cost_m;
  std::vector<int> parent;  // linear index, -1 for the source and unreached cells

  bool Reachable(int x, int y) const { return cost_m[static_cast<size_t>(y) * width + x] < kInf; }
  float Cost(int x, int y) const { return cost_m[static_cast<size_t>(y) * width + x]; }
  std::optional<Path> PathTo(const Costmap& costmap, const Eigen::Vector2i& goal) const;

  static constexpr float kInf = 1e30f;
};

// nullopt when the start has no non-lethal cell within the escape radius.
std::optional<DistanceField> ComputeDistanceField(const Costmap& costmap, const Eigen::Vector2i& start,
                                                  const PlannerOptions& options);

}  // namespace simslam
