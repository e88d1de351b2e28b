// Ground truth of a generated sequence: the voxel-downsampled cloud of what
// the camera observed, the 2D occupancy grid made from it, whole-surface
// area samples of the mesh, and observed-area IoU for pairs.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/core/pose.h"
#include "simslam/scenes/scene.h"
#include "simslam/trajectories/collision.h"

namespace simslam {

// One observed surface point, the representative of its voxel.
struct VoxelPoint {
  double distance2 = 0.0;  // squared distance to the voxel centre: the one closest wins
  uint32_t frame = 0;      // frame and pixel that saw it: tie-break, and the ray its normal comes from
  uint32_t pixel = 0;
  Eigen::Vector3f p_world = Eigen::Vector3f::Zero();
  std::array<uint8_t, 3> color{};  // from the frame's rgb image

  // Strict total order on (distance2, frame, pixel): keeping the minimum is
  // associative and commutative, so the cloud does not depend on the order
  // frames arrive in, on threads, on shards or on resumed runs.
  bool BetterThan(const VoxelPoint& other) const;
};

// (voxel key, representative) sorted by key, one entry per key.
using FrameVoxels = std::vector<std::pair<uint64_t, VoxelPoint>>;

// The voxels one frame observes. `range` holds Euclidean metres per pixel
// (0 = no hit), `rays` is RayTable::Build(camera).
FrameVoxels VoxelizeFrame(uint32_t frame_index, const ImageF32& range, const ImageRgb8& rgb,
                          const RayTable& rays, const SE3d& T_world_camera, double voxel_size);

class VoxelCloud {
 public:
  explicit VoxelCloud(double voxel_size) : voxel_size_(voxel_size) {}
  void Insert(const FrameVoxels& voxels);
  // Adds `other`'s points with their frame indices shifted by frame_offset
  // (one cloud of two sequences, frames numbered one after the other).
  void Merge(const VoxelCloud& other, uint32_t frame_offset = 0);
  size_t size() const { return voxels_.size(); }
  double voxel_size() const { return voxel_size_; }
  // Representatives ordered by voxel key (deterministic file order).
  std::vector<VoxelPoint> SortedPoints() const;

 private:
  void Keep(uint64_t key, const VoxelPoint& point);

  double voxel_size_;
  std::unordered_map<uint64_t, VoxelPoint> voxels_;
};

// Packs integer voxel coordinates into a key (21 bits each: +-1M voxels).
uint64_t VoxelKey(const Eigen::Vector3d& p, double voxel_size);

// xyz, rgb and normals of the representatives. Each normal is the mesh's at
// the point, found by casting the ray from the camera that saw it, and
// points back towards that camera.
PlyData CloudWithNormals(const std::vector<VoxelPoint>& points, const std::vector<SE3d>& T_world_camera,
                         const CollisionChecker& checker);

struct GridOptions {
  double resolution = 0.05;  // m per cell
  double floor_z = 0.0;      // world z of the floor the band is measured from
  double height_min = 0.1;   // m above floor_z: points in [min, max] occupy their cell
  double height_max = 1.8;
  double floor_tolerance = 0.03;  // m: points this close to floor_z mark their cell observed free
};

// Occupied where a point lies in the height band, free where the floor was
// seen and nothing occupies, unknown elsewhere. The grid spans the scene's
// x-y bounds (snapped to the resolution), so grids of one scene align.
OccupancyGrid BuildOccupancyGrid(const std::vector<Eigen::Vector3f>& points_world, const Box3& scene_bounds,
                                 const GridOptions& options);

// Uniform area samples of every triangle (expected density per m^2), with
// the surface colour (vertex colours, or material x texture) and the face
// normal. Triangle t of mesh m draws from Rng(seed).Fork(m).Fork(t).
PlyData SampleSurface(const Scene& scene, double samples_per_m2, uint64_t seed);

// Sorted, unique 2D cells (x-y at `resolution`) that contain a point.
std::vector<uint64_t> ObservedCells(const std::vector<Eigen::Vector3f>& points_world, double resolution);
// |a n b| / |a u b| of two sorted cell sets; 0 when both are empty.
double CellIoU(const std::vector<uint64_t>& a, const std::vector<uint64_t>& b);

}  // namespace simslam
