// Path following: pure pursuit producing velocity commands within limits,
// and the rule that maps the same geometry to Habitat-like discrete actions.
#pragma once

#include <Eigen/Core>
#include <numbers>
#include <string>
#include <vector>

#include "simslam/core/pose.h"

namespace simslam {

// The robot on the floor plane: position and the heading of the camera's
// optical axis (OpenCV z) projected on world x-y, counter-clockwise from +x.
struct PlanarPose {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double yaw = 0.0;
};
PlanarPose ToPlanarPose(const SE3d& T_world_camera);

struct VelocityCommand {
  double v_mps = 0.0;
  double omega_radps = 0.0;
};

enum class DiscreteAction { kStop, kForward, kTurnLeft, kTurnRight };

struct ControllerOptions {
  // Pure pursuit looks this far along the path (ahead of the closest point).
  double lookahead_m = 0.4;
  double max_v_mps = 0.5;
  double max_omega_radps = 1.0;
  // Heading errors beyond this are turned away in place (v = 0): a
  // differential drive should not sweep a wide arc past obstacles.
  double rotate_in_place_rad = 60.0 * std::numbers::pi / 180.0;
  // Gain from heading error to omega (clamped by max_omega_radps).
  double heading_gain = 2.0;
  // Within this distance of the path's end the goal counts as reached.
  double goal_tolerance_m = 0.3;
  // The discrete action space (Habitat's): forward step and turn angle.
  double forward_step_m = 0.25;
  double turn_step_rad = 10.0 * std::numbers::pi / 180.0;

  bool IsValid(std::string* why) const;
};

// The point pure pursuit steers to: lookahead_m along the path from the path
// point closest to the robot (the last point when the path is shorter).
Eigen::Vector2d LookaheadPoint(const PlanarPose& pose, const std::vector<Eigen::Vector2d>& path,
                               double lookahead_m);
// Signed heading error to a point in (-pi, pi], positive = target on the left.
double HeadingError(const PlanarPose& pose, const Eigen::Vector2d& target);

// Pure pursuit on the lookahead point: curvature k = 2 sin(alpha) / L,
// v = max_v scaled down on tight curvature and near the goal, omega = v k
// within max_omega (v reduced to keep the curvature). Rotation in place when
// |alpha| > rotate_in_place_rad. Zero at the goal.
VelocityCommand PurePursuit(const PlanarPose& pose, const std::vector<Eigen::Vector2d>& path,
                            const ControllerOptions& options);

// The discrete rule: stop within the goal tolerance; else turn towards the
// lookahead point while |heading error| > turn_step / 2 (a turn then leaves
// a smaller error than it found, so the rule never oscillates), else forward.
DiscreteAction DiscreteStep(const PlanarPose& pose, const std::vector<Eigen::Vector2d>& path,
                            const ControllerOptions& options);
// The same rule for a heading error alone (turn while |error| > turn_step / 2).
DiscreteAction DiscreteTurnOrForward(double heading_error_rad, const ControllerOptions& options);

}  // namespace simslam
