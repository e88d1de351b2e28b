// The SLAM's dense outputs: a coloured point cloud from keyframe depth under
// the (optimised) keyframe poses, voxel-filtered, and a 2D occupancy grid
// with free space from ray casting and obstacles in a height band.
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>

#include "simslam/core/camera.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/core/pose.h"

namespace simslam {

struct DenseMapOptions {
  double voxel_size = 0.02;  // m; the default, fine enough for AME < 3 cm
  double min_depth = 0.1;    // m; closer pixels are sensor noise or the robot
  double max_depth = 4.0;    // m; Kinect-like depth is unreliable farther away
  int pixel_stride = 2;
  // Pixels whose depth differs from a neighbour's by more than this fraction
  // are silhouettes and stay out of the map (on a wall at 2 m seen at 60 deg
  // the step between pixels is ~1 %, so surfaces stay).
  double max_edge_step = 0.03;  // every n-th pixel per row and column enters the map
  // Grid: world z is up (the SLAM's world is gravity-aligned, see slam.h).
  double grid_resolution = 0.05;  // m per cell, as the GT grid
  // Obstacles are map points with z in [floor_z + min, floor_z + max]; the
  // band starts above the floor so floor noise is not an obstacle.
  double obstacle_min_height = 0.10;
  double obstacle_max_height = 1.50;
  double grid_margin = 0.5;  // m of unknown border around the observed area
  // Points voxel-sorted at a time when the cloud is built (24 bytes each,
  // 48 MB at the default): bounds the build's memory on a long run, not its
  // result, which is the same bytes for any value.
  int max_build_points = 1 << 21;

  bool IsValid(std::string* why) const;
};

class DenseMap {
 public:
  // Throws InputError ("map.<field> ...") for options IsValid rejects.
  explicit DenseMap(const DenseMapOptions& options);
  ~DenseMap();
  DenseMap(DenseMap&&) noexcept;
  DenseMap& operator=(DenseMap&&) noexcept;

  // Stores the keyframe's points in its camera frame (subsampled by
  // pixel_stride and voxel-filtered per keyframe), so that later pose
  // updates move them. depth_z in metres, 0 = invalid; rgb the same size.
  // Distortion is honoured through camera.Unproject. Ids may come in any
  // order; adding an id again replaces that keyframe. Image sizes that do
  // not match the camera are a caller bug (CHECK).
  void AddKeyframe(int keyframe_id, const ImageF32& depth_z_m, const ImageRgb8& rgb,
                   const CameraModel& camera);
  size_t keyframe_count() const;

  // The merged cloud under the given poses (keyframes missing from the map
  // are skipped), voxel-filtered at voxel_size: one point per voxel, the mean
  // position and colour (rounded) of the keyframes' stored points in it
  // (each a per-keyframe voxel mean, counted once), normals omitted.
  // Ordered by voxel coordinates (x, y, z), so that the result is
  // byte-identical whatever the threads or the insertion order.
  PlyData BuildCloud(const std::map<int, SE3d>& T_world_keyframe) const;
  // Occupancy grid. Each keyframe gives each cell at most one piece of
  // evidence: rays from the camera's (x, y) to every stored point's (x, y)
  // (Bresenham) mark the cells they cross free, and points in the obstacle
  // band mark their cell occupied (occupied wins within the keyframe). A
  // point below the band (floor) frees its cell; a ray above the band's top
  // (towards a ceiling) frees cells only up to where it crosses the top, and
  // one from a camera above the band only from where it enters it.
  // Evidence is summed over the keyframes as log-odds (a hit +0.85, a miss
  // -0.40, OctoMap's p = 0.7 and 0.4, exact in hundredths, unclamped so that
  // the sum does not depend on order and a keyframe's part can be taken
  // out): a cell is occupied above 0, free below, unknown at 0 (never seen).
  // The grid spans the cameras and points plus grid_margin, its origin
  // snapped to a multiple of grid_resolution (as the GT grid's); it is
  // empty (0 x 0) when no keyframe has a pose. Deterministic.
  OccupancyGrid BuildGrid(const std::map<int, SE3d>& T_world_keyframe, double floor_z) const;

  // The live grid, kept up to date by the mapping: integrates the keyframes
  // that are new, re-added or whose pose changed since the last call (each
  // keyframe's last evidence is stored, as runs of cells, and taken out
  // first), and takes out those no longer in the map or the poses. Returns
  // how many keyframes it (re-)integrated. A new floor_z re-integrates all.
  // Afterwards the live grid's cells equal BuildGrid's for the same poses
  // and floor, cell for cell in world position (it spans more cells, all
  // unknown outside BuildGrid's). It grows, by 2 m beyond what a keyframe
  // needs, when a keyframe reaches past it, and never shrinks.
  int UpdateLiveGrid(const std::map<int, SE3d>& T_world_keyframe, double floor_z);
  // The grid as of the last UpdateLiveGrid: an immutable snapshot, O(1),
  // safe to call from any thread while another updates (0 x 0 before the
  // first update). Its origin is on BuildGrid's lattice of cells.
  std::shared_ptr<const OccupancyGrid> LiveGrid() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simslam
