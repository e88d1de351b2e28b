// The local obstacle layer: obstacles from the current depth frame in the
// robot's own frame (move_base's local costmap on the live sensor), with a
// short memory of recent frames carried along by the robot's relative
// motion. It does not depend on the SLAM's map or on where the SLAM thinks
// the robot is in its world, only on how it moved since a few steps ago, so
// a drifted or broken map cannot drive the robot into a wall it sees.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/image.h"
#include "simslam/explore/controller.h"

namespace simslam {

struct LocalLayerOptions {
  // Off: the policy plans on the SLAM's grid only (the behaviour before the layer).
  bool enabled = true;
  // The level camera's nominal mount height above the floor (the robot's
  // description, as a real robot knows it): a point's height is this minus
  // its camera-frame y. Independent of the SLAM's z, which drifts.
  double camera_height_m = 0.8;
  // Points between these heights above the floor block the robot: above
  // floor noise and rugs, up to the robot's top (robot.height).
  double min_height_m = 0.05;
  double max_height_m = 0.9;
  // Every pixel_stride-th pixel on both axes is projected (4: 80 x 60 at 320 x 240).
  int pixel_stride = 4;
  // Points farther than this from the robot are left to the SLAM's grid.
  double max_range_m = 2.0;
  // A frame's points are thinned to one per cell of this size (robot frame).
  double cell_m = 0.025;
  // Frames remembered (the current one included): obstacles that left the
  // field of view while turning are kept; 40 discrete steps hold a full turn.
  int memory_frames = 40;
  // The emergency stop: a forward motion may not bring the body within
  // robot radius + margin_m of a local obstacle it is approaching.
  double margin_m = 0.05;
  // Local obstacles within this distance of the robot are marked occupied in
  // the map the policy plans on (at the current pose estimate).
  double mark_range_m = 1.0;
  // A SLAM relative motion per step beyond these is not believed (a
  // relocalisation jump): the memory moves by the commanded motion instead.
  double max_step_motion_m = 0.5;
  double max_step_turn_rad = 0.6;
  // Continuous mode: the deceleration the robot can brake with (m/s^2,
  // robot.max_acceleration); the speed is capped so it stops before the margin.
  double brake_mps2 = 0.5;

  bool IsValid(std::string* why) const;
};

// A planar rigid motion of the robot: the new body frame in the old one.
struct PlanarMotion {
  double forward_m = 0.0, left_m = 0.0, yaw_rad = 0.0;
};
// The motion from body pose a to body pose b, expressed in a's frame.
PlanarMotion RelativeMotion(const PlanarPose& a, const PlanarPose& b);

class LocalObstacleLayer {
 public:
  explicit LocalObstacleLayer(const LocalLayerOptions& options = {}) : options_(options) {}

  // Moves the memory by `motion` (the robot's motion since the last update),
  // then adds the obstacle points of this depth_z image (metres, 0 = none).
  // The camera looks along the body's heading, level (OpenCV axes).
  void Update(const PlanarMotion& motion, const ImageF32* depth_z, const CameraModel* camera);
  void Clear();

  // Obstacle points in the current body frame (x forward, y left), within
  // max_range_m, the current frame and the memory together.
  const std::vector<Eigen::Vector2d>& points_body() const { return points_body_; }
  // The points in the world of `pose` (the current pose estimate).
  std::vector<Eigen::Vector2d> PointsWorld(const PlanarPose& pose, double max_range_m) const;

  // Distance the body (radius `radius_m`) can drive straight ahead before it
  // comes within radius_m + margin_m of an obstacle it approaches; +inf when
  // nothing lies in its way. Obstacles beside or behind it that the motion
  // only moves away from do not count.
  double FreeDistanceAhead(double radius_m) const;
  // A straight forward move of distance_m is blocked by the layer.
  bool ForwardBlocked(double distance_m, double radius_m) const {
    return FreeDistanceAhead(radius_m) < distance_m;
  }
  // +1 when the nearest obstacle ahead lies on the right (turn left), -1 on
  // the left, 0 when nothing is ahead.
  double TurnAwaySign(double radius_m) const;

 private:
  LocalLayerOptions options_;
  // Our own odometry frame: the robot's pose in it, and each remembered
  // frame's points in it (newest last).
  PlanarPose T_odom_body_;
  std::deque<std::vector<Eigen::Vector2d>> frames_odom_;
  std::vector<Eigen::Vector2d> points_body_;
  // The camera's pixel rays (z = 1 scaled), cached per camera.
  std::vector<Eigen::Vector3d> rays_;
  std::vector<Eigen::Vector2i> ray_pixels_;
  int ray_width_ = -1, ray_height_ = -1;
  double ray_fx_ = 0.0, ray_fy_ = 0.0, ray_cx_ = 0.0, ray_cy_ = 0.0;
};

}  // namespace simslam
