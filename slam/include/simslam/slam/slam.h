// The streaming RGB-D SLAM: feed frames with Track(), read the state back;
// Finish() lets the mapping catch up and returns the trajectory. Inside:
// ORB features, frame-to-local-map tracking with PnP RANSAC and motion-only
// refinement, keyframes, local bundle adjustment (on a second thread), loop
// closure by place recognition and a pose graph, relocalisation and new map
// segments when tracking is lost, and a dense map (docs/slam.md).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/core/pose.h"
#include "simslam/core/tum.h"
#include "simslam/slam/slam_options.h"

namespace simslam {

enum class TrackingState {
  kNotInitialized,  // no frame with enough features and depth yet
  kTracking,
  kRelocalized,  // lost before, found again against an earlier keyframe
  kNewSegment,   // lost for too long: a new map segment starts here
  kLost,
};
const char* TrackingStateName(TrackingState state);

struct TrackResult {
  TrackingState state = TrackingState::kNotInitialized;
  std::optional<SE3d> T_world_camera;  // the estimate now (it moves later with the keyframes)
  int features = 0;
  int inliers = 0;  // map points that support the pose
  bool keyframe = false;
};

struct SlamKeyframe {
  int id = 0;
  int64_t t_ns = 0;
  SE3d T_world_camera;
  int segment = 0;
};

// Milliseconds per call of each stage, in call order.
struct SlamStageTimes {
  std::vector<double> features, tracking, local_ba, loop_detection, optimization, live_grid;
};

struct SlamSummary {
  std::vector<StampedPose> trajectory;  // every tracked frame, final poses
  std::vector<SlamKeyframe> keyframes;
  int frames = 0;          // frames given to Track
  int tracked_frames = 0;  // frames with a pose
  int segments = 0;
  int relocalizations = 0;
  int loops_detected = 0;  // candidates that passed geometric verification
  int loops_accepted = 0;  // and fit the pose graph
  int map_points = 0;
  SlamStageTimes times;
};

class SlamSystem {
 public:
  // The world frame is gravity-aligned on the assumption that the first
  // camera is level: x forward, y left, z up, its origin `camera_height_m`
  // below the first camera (so z = 0 is the floor when the height is known).
  // InputError when the options or the camera are not valid.
  SlamSystem(const CameraModel& camera, const SlamOptions& options, double camera_height_m = 0.0);
  ~SlamSystem();
  SlamSystem(const SlamSystem&) = delete;
  SlamSystem& operator=(const SlamSystem&) = delete;

  // One frame: RGB and depth_z in metres (0 = no measurement), both of the
  // camera's size (CHECK), timestamps increasing (CHECK).
  TrackResult Track(int64_t t_ns, const ImageRgb8& rgb, const ImageF32& depth_z_m);
  // Lets the mapping thread finish the queued keyframes (local BA, loop
  // closure) and returns the result; Track must not be called afterwards.
  SlamSummary Finish();
  // After Finish: the dense cloud and the occupancy grid (floor at z = 0 when
  // the camera height was given, else at `floor_z`).
  PlyData BuildMap() const;
  OccupancyGrid BuildGrid(double floor_z) const;
  // The occupancy grid of the map so far, for a policy that reads it every
  // step: after each keyframe's mapping (local BA, loop closure) the new
  // keyframe is ray cast into a log-odds grid and every keyframe whose pose
  // moved is re-integrated under its new pose (DenseMap::UpdateLiveGrid).
  // Floor at z = 0, so it needs the camera height. An immutable snapshot,
  // O(1) to get and safe to read from any thread while tracking goes on; a
  // new pointer means a new map. Empty (0 x 0) until the first keyframe is
  // mapped; with the mapping thread it lags by the keyframes still queued.
  // After Finish it equals BuildGrid(0.0) on every cell of the world (the
  // live grid spans more cells, unknown outside BuildGrid's).
  std::shared_ptr<const OccupancyGrid> LiveGrid() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simslam
