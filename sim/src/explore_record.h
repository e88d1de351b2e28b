// `simslam explore --record`: the run written as a normal TUM-layout sequence
// (the generate pipeline's writers and ground-truth code), so `simslam slam`,
// `simslam eval run` and other SLAM systems replay it offline.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dataset_io.h"
#include "simslam/core/camera.h"
#include "simslam/renderer/renderer.h"
#include "simslam/scenes/scene.h"
#include "simslam/sim/explore_config.h"
#include "simslam/sim/ground_truth.h"
#include "simslam/trajectories/collision.h"

namespace simslam::sim_internal {

class SequenceRecorder {
 public:
  // Writes into seq_dir (created); the GT cloud keeps one point per voxel.
  SequenceRecorder(std::string seq_dir, const ExploreConfig& config, uint64_t depth_sensor_seed);

  // One step's frame at its true pose; depth_sensor empty unless the config
  // has a depth sensor model. Returns the rgb and depth paths written.
  std::pair<std::string, std::string> Add(int64_t t_ns, const Frame& frame, const ImageF32& depth_sensor,
                                          const SE3d& T_world_camera);
  // Text files, calibration.yaml, gt_cloud.ply, gt_grid, scene.ply and
  // manifest.json last (the sequence is complete once it exists).
  void Finish(const Scene& scene, const CollisionChecker& checker, double floor_z, uint64_t scene_seed);

 private:
  std::string dir_;
  const ExploreConfig& config_;
  GenerateConfig writer_config_;  // what the shared dataset writers read: camera, channels, grid
  SensorOptions sensor_;
  FrameLayout layout_;
  RayTable rays_;
  std::vector<StampedPose> poses_;
  std::vector<SE3d> T_world_camera_;
  VoxelCloud cloud_;
  FileRecords files_;
};

}  // namespace simslam::sim_internal
