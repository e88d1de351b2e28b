// The view-based map metric as MAOMaps' published evaluation code computes
// it (octomap_processing.cpp in CnnDepth/slam_comparison), built on OctoMap
// itself so voxelisation and ray marching are theirs: numbers comparable
// with MAOMaps papers. docs/eval.md lists where it departs from METRICS.md.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/pose.h"

namespace simslam {

struct MaoMapsOptions {
  double resolution_m = 0.05;  // the octree voxel, 5 cm as in their code
  // A voxel counts as seen when the first occupied voxel on the ray from the
  // estimated camera towards it lies closer than this to it (their 0.5 m).
  double visibility_tolerance_m = 0.5;
  // Their visibility ray ends at 10x the point's distance, the GT ray at 100x.
  double visibility_ray_factor = 10.0;
  double gt_ray_factor = 100.0;

  bool IsValid(std::string* why) const;
};

// One way of picking t: their plain mean (not RMSE) over every (voxel, t)
// pair picked, of the world-frame distance (`abs`) and of the camera-frame
// distance with each side's own pose (`rel`).
struct MaoMapsValues {
  size_t pairs = 0;
  double abs_mean = 0.0;
  double rel_mean = 0.0;
};

struct MaoMapsResult {
  size_t gt_voxels = 0;
  size_t est_voxels = 0;         // occupied leaves scored (their "slam octomap" nodes)
  size_t not_visible = 0;        // est voxels seen from no pose
  size_t no_correspondence = 0;  // seen, but no picked ray met an occupied GT voxel
  MaoMapsValues first, last, nearest, all;
};

// Both clouds into OctoMap OcTrees (insertPointCloud from the world origin),
// the occupied leaves of the estimate scored. Field of view: the camera-frame
// point divided by its depth inside the image's half-angles (from the
// intrinsics: their 1 and 0.75 for a 320x240 camera with 90 deg hfov) —
// including, as in their code, the mirrored frustum behind the camera (they
// divide by the depth before testing its sign). Poses are paired in order
// (T_world_camera_est[t] with T_world_camera_true[t]), camera frames OpenCV.
// InputError on mismatched pose counts or invalid options.
MaoMapsResult EvaluateMaoMapsMetric(const std::vector<Eigen::Vector3f>& gt_cloud,
                                    const std::vector<Eigen::Vector3f>& map_est,
                                    const std::vector<SE3d>& T_world_camera_est,
                                    const std::vector<SE3d>& T_world_camera_true, const CameraModel& camera,
                                    const MaoMapsOptions& options = {});

}  // namespace simslam
