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
  // Occupancy grid: for each keyframe, rays from the camera's (x, y) to every
  // stored point's (x, y) mark cells free (Bresenham), points in the
  // obstacle band mark their cell occupied (occupied wins over free); other
  // cells stay unknown. An obstacle's ray stops short of its cell; a point
  // below the band (floor) frees its cell; a ray above the band's top
  // (towards a ceiling) frees cells only up to where it crosses the top, and
  // one from a camera above the band only from where it enters it.
  // The grid spans the cameras and points plus grid_margin, its origin
  // snapped to a multiple of grid_resolution (as the GT grid's); it is
  // empty (0 x 0) when no keyframe has a pose. Deterministic.
  OccupancyGrid BuildGrid(const std::map<int, SE3d>& T_world_keyframe, double floor_z) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simslam
