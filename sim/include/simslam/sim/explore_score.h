// Ground-truth side of an exploration run: the scene's occupancy grid from
// the mesh, the area reachable from the start at the robot's clearance,
// coverage from exact depth at the true pose, aligned ATE, and the IoU of a
// map's grid against the GT grid (docs/explore.md, "Metrics").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/pose.h"
#include "simslam/scenes/scene.h"
#include "simslam/sim/explore_config.h"
#include "simslam/trajectories/collision.h"

namespace simslam {

// The floor height under (x, y): the first surface below a point at camera
// height over the lowest point of the scene; the scene's lowest z when
// nothing is below.
double FloorUnder(const CollisionChecker& checker, const Eigen::Vector2d& xy, double camera_height);

// The whole scene's grid over its x-y bounds (one cell of margin, as
// BuildOccupancyGrid): occupied where the mesh comes within half a cell
// diagonal of the cell's vertical axis between floor_z + robot.obstacle_min_height
// and floor_z + robot.height, free where the surface below that band is the
// floor (within floor_tolerance), unknown elsewhere (no floor, a rug, a pit).
OccupancyGrid BuildSceneGrid(const CollisionChecker& checker, double floor_z, const RobotOptions& robot,
                             const ScoringOptions& scoring);

struct ExplorableArea {
  // Per cell of the GT grid: 1 = explorable (free and within the robot's
  // radius of a cell its centre can reach from the start).
  std::vector<uint8_t> explorable;
  // Per cell: 1 = the robot's centre can stand there (free, and no occupied
  // or unknown cell within its radius) and reach it from the start through
  // 8-connected such cells.
  std::vector<uint8_t> reachable;
  int cells = 0;  // explorable cells
  double area_m2 = 0.0;
  bool start_ok = false;  // the start cell is one the robot's centre can stand on
};

// Explorable = the cells the robot's body sweeps when its centre visits every
// reachable cell: what it can drive over, which is what a navmesh holds.
ExplorableArea FindExplorableArea(const OccupancyGrid& grid, const Eigen::Vector2d& start_xy,
                                  double robot_radius);

// Coverage on the GT side: each step's exact range at the true pose is cast
// into the GT grid. A ray frees (sees) the cells it crosses within the
// robot's height band up to max_range; its end point marks its cell seen
// (occupied when it lies in the band). Covered = seen and explorable. The
// same integration is the oracle's map: observed() holds free where seen,
// occupied where a point in the band fell (occupied wins), unknown elsewhere.
class CoverageTracker {
 public:
  CoverageTracker(const OccupancyGrid& gt_grid, std::vector<uint8_t> explorable, double floor_z,
                  const RobotOptions& robot, const ScoringOptions& scoring);

  // range: Euclidean metres per pixel (0 = no hit); rays = RayTable::Build(camera).
  void Integrate(const ImageF32& range, const RayTable& rays, const SE3d& T_world_camera);

  int covered_cells() const { return covered_; }
  double covered_m2() const;
  const OccupancyGrid& observed() const { return observed_; }
  const std::vector<uint8_t>& seen() const { return seen_; }

 private:
  void See(int cx, int cy, bool occupied);

  OccupancyGrid observed_;
  std::vector<uint8_t> explorable_, seen_;
  double floor_z_;
  double band_min_, band_max_;
  ScoringOptions scoring_;
  int covered_ = 0;
};

// RMSE of est against truth (pairs in order) after the least-squares rigid
// alignment (Umeyama, no scale). 0 for fewer than 3 pairs.
double AlignedAteRmse(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& truth);

struct GridIoU {
  double free = 0.0;      // |GT free & map free| / |GT free | map free|
  double occupied = 0.0;  // the same for occupied
  double mean = 0.0;      // (free + occupied) / 2: the run's grid_iou
  int cells = 0;          // cells compared
};

// Compares `map` (in its own frame; T_world_map takes it to the GT world)
// with the GT grid over the cells the run knows something about: GT-known
// cells that the map knows or the sensor saw (`seen`, per GT cell). Cells of
// the map outside the GT grid are ignored.
GridIoU CompareGrids(const OccupancyGrid& gt, const OccupancyGrid& map, const SE3d& T_world_map,
                     const std::vector<uint8_t>& seen);

}  // namespace simslam
