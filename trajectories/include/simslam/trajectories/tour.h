// Automatic tours of procedural scenes: a route over the walkable floor that
// enters rooms through their doors and loops around each one, keeping a
// clearance from walls and furniture, optionally back to where it started.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "simslam/scenes/scene.h"
#include "simslam/trajectories/collision.h"

namespace simslam {

struct TourOptions {
  std::string start_room;   // Scene::rooms name to start in; empty = the first room
  int max_rooms = 0;        // rooms visited, the start room included; 0 = all reachable
  bool close_loop = false;  // end where the tour began, so SLAM gets a loop closure
  double clearance = 0.3;   // m the route keeps from every surface (the trajectory's clearance)
  double margin = 0.08;     // m planned on top of the clearance: room for spline overshoot and robot tracking
  double camera_height =
      1.0;                   // m above the floor; obstacles are sought from the floor's clearance up to here
  double resolution = 0.05;  // m, occupancy-grid cell (door gaps are a few cells wide at 0.05)
  uint64_t seed = 1;         // loop direction and corner jitter per room

  bool IsValid(std::string* why) const;
};

struct TourPlan {
  bool ok = false;
  std::string message;                     // why not, when !ok
  std::vector<Eigen::Vector3d> waypoints;  // camera-height points; their Catmull-Rom spline is verified
  std::vector<int> rooms_visited;          // indices into Scene::rooms, in visiting order
};

// A spot where a motion model following an earlier plan came closer than
// the clearance: the next plan keeps extra_margin more margin within radius
// of it, and only there, so a wider margin cannot close a door elsewhere.
struct TourKeepOut {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // world x-y
  double radius = 0.75;                              // m around the spot
  double extra_margin = 0.05;                        // m on top of clearance + margin (they add up)
  // false: only the spline keeps the extra margin, by taking back grid
  // points (A* keeps to the middle of a doorway); for a spot in a door that
  // the wider grid margin would close.
  bool grid = true;
};

// Rooms are ordered depth-first over the door graph from the start room, the
// nearest door first. The floor is a 2D occupancy grid (free where a sphere
// of clearance + margin fits at every height of the camera band, inside a room
// or a doorway); legs between goals are A* paths on it (cost rising near
// obstacles, so routes keep to the middle), shortened by line of sight, and
// the spline through them is checked against the mesh, with points of the
// grid path put back wherever it comes too close. Near keep_out spots the
// margin grows by their extra_margin, for the grid (unless !grid) and the
// spline.
//
// `grids` (optional) keeps the occupancy grids of earlier calls on the same
// scene and checker and reuses one when the floor height, clearance, margin,
// camera height, resolution and keep-out spots are the same: a pair search
// plans dozens of tours in one flat, and the grid is most of a plan's cost.
class TourGridCache;
TourPlan PlanTour(const Scene& scene, const CollisionChecker& checker, const TourOptions& options,
                  const std::vector<TourKeepOut>& keep_out = {}, TourGridCache* grids = nullptr);

// Grids of one scene and checker (see PlanTour); not thread-safe: one per
// thread of planning.
class TourGridCache {
 public:
  TourGridCache();
  ~TourGridCache();
  TourGridCache(const TourGridCache&) = delete;
  TourGridCache& operator=(const TourGridCache&) = delete;

 private:
  friend TourPlan PlanTour(const Scene&, const CollisionChecker&, const TourOptions&,
                           const std::vector<TourKeepOut>&, TourGridCache*);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simslam
