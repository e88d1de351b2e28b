// The streaming RGB-D SLAM: feed frames with Track(), read the state back;
// Finish() lets the mapping catch up and returns the trajectory. Inside:
// ORB features, frame-to-local-map tracking with PnP RANSAC and motion-only
// refinement, keyframes, local bundle adjustment (on a second thread), loop
// closure by place recognition and a pose graph, relocalisation and new map
// segments when tracking is lost, and a dense map (docs/slam.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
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
  std::vector<double> dense;  // the dense fallback, where it ran (part of tracking)
};

struct SlamSummary {
  std::vector<StampedPose> trajectory;  // every tracked frame, final poses
  std::vector<SlamKeyframe> keyframes;
  int frames = 0;          // frames given to Track
  int tracked_frames = 0;  // frames with a pose
  // Of tracked_frames, those bridged by the motion model (no pose could be
  // measured, within tracking.max_bridge_s of a tracked frame): their poses
  // lie on the path between the tracked frames around them.
  int bridged_frames = 0;
  int dense_frames = 0;  // of tracked_frames, those tracked by the dense fallback
  int segments = 0;
  int relocalizations = 0;
  // Relocalisations refused: the pose implied moving faster than
  // tracking.max_speed_mps, or the frame's depth did not agree with the
  // found keyframe's (frames that matched but awaited the next frames'
  // confirmation, tracking.relocalization_frames, are not counted).
  int relocalizations_refused_motion = 0;
  int relocalizations_refused_depth = 0;
  int loops_detected = 0;  // candidates that passed geometric verification
  int loops_accepted = 0;  // and fit the pose graph
  // Of loops_detected, those refused: the correction was more than the
  // odometry can have drifted (or a join between segments was not where
  // the camera could have been), the keyframe's depth did not agree with
  // the candidate's under the loop's pose, or the pose graph could not fit
  // them.
  int loops_refused_drift = 0;
  int loops_refused_depth = 0;
  int loops_refused_residual = 0;
  int map_points = 0;
  // Empty when at least half the frames were tracked; else why the frames
  // that were not tracked failed, the most common of: "no features", "no
  // valid depth", "depth out of range for the sensor's minimum" (features
  // and a little depth, all of it near the closest depth seen in the run,
  // with holes elsewhere: a surface too close for the sensor), "image too
  // dark", or "too few feature matches" (features and depth, but tracking
  // and relocalisation found no pose).
  std::string lost_reason;
  SlamStageTimes times;
};

// One keyframe's ORB features after Finish, for inter-session place
// recognition and geometric verification (PlaceDatabase takes
// `descriptors`; PnP takes `p_camera` and `normalized`).
struct SlamKeyframeFeatures {
  int id = 0;  // SlamKeyframe::id
  int64_t t_ns = 0;
  int segment = 0;
  SE3d T_world_camera;                      // the final pose
  std::vector<Eigen::Vector2d> pixels;      // keypoint positions at pyramid level 0, px
  std::vector<int> octaves;                 // pyramid level of each keypoint
  std::vector<Eigen::Vector2d> normalized;  // undistorted x/z, y/z of each keypoint
  cv::Mat descriptors;                      // CV_8U, one 32-byte ORB row per keypoint (a copy)
  // Each keypoint's 3D point in this keyframe's camera frame: its map point
  // (after bundle adjustment and loop closure) where it has one, else its
  // measured depth back-projected; has_point[i] = 0 where it has neither.
  std::vector<Eigen::Vector3d> p_camera;
  std::vector<uint8_t> has_point;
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
  // After Finish: every keyframe's features, in id order (read-only copies).
  std::vector<SlamKeyframeFeatures> KeyframeFeatures() const;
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
