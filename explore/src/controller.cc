// Pure pursuit and the discrete action rule.
#include "simslam/explore/controller.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace simslam {

bool ControllerOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (!(lookahead_m > 0.0)) return fail("controller.lookahead_m: must be > 0");
  if (!(max_v_mps > 0.0)) return fail("controller.max_v_mps: must be > 0");
  if (!(max_omega_radps > 0.0)) return fail("controller.max_omega_radps: must be > 0");
  if (!(rotate_in_place_rad > 0.0 && rotate_in_place_rad <= std::numbers::pi)) {
    return fail("controller.rotate_in_place_rad: must be in (0, pi]");
  }
  if (!(heading_gain > 0.0)) return fail("controller.heading_gain: must be > 0");
  if (!(goal_tolerance_m >= 0.0)) return fail("controller.goal_tolerance_m: must be >= 0");
  if (!(forward_step_m > 0.0)) return fail("controller.forward_step_m: must be > 0");
  if (!(turn_step_rad > 0.0 && turn_step_rad < std::numbers::pi))
    return fail("controller.turn_step_rad: must be in (0, pi)");
  return true;
}

PlanarPose ToPlanarPose(const SE3d& T_world_camera) {
  const Eigen::Vector3d forward_world = T_world_camera.rotation().col(2);
  PlanarPose pose;
  pose.position = T_world_camera.translation().head<2>();
  pose.yaw = std::atan2(forward_world.y(), forward_world.x());
  return pose;
}

Eigen::Vector2d LookaheadPoint(const PlanarPose& pose, const std::vector<Eigen::Vector2d>& path,
                               double lookahead_m) {
  if (path.empty()) return pose.position;
  size_t closest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < path.size(); ++i) {
    const double d2 = (path[i] - pose.position).squaredNorm();
    if (d2 < best) {
      best = d2;
      closest = i;
    }
  }
  double left = lookahead_m;
  for (size_t i = closest; i + 1 < path.size(); ++i) {
    const double segment = (path[i + 1] - path[i]).norm();
    if (segment >= left) return path[i] + (path[i + 1] - path[i]) * (left / segment);
    left -= segment;
  }
  return path.back();
}

double HeadingError(const PlanarPose& pose, const Eigen::Vector2d& target) {
  const Eigen::Vector2d d = target - pose.position;
  double error = std::atan2(d.y(), d.x()) - pose.yaw;
  error = std::remainder(error, 2.0 * std::numbers::pi);
  return error <= -std::numbers::pi ? error + 2.0 * std::numbers::pi : error;
}

VelocityCommand PurePursuit(const PlanarPose& pose, const std::vector<Eigen::Vector2d>& path,
                            const ControllerOptions& options) {
  VelocityCommand command;
  if (path.empty()) return command;
  const double to_goal = (path.back() - pose.position).norm();
  if (to_goal <= options.goal_tolerance_m) return command;
  const Eigen::Vector2d target = LookaheadPoint(pose, path, options.lookahead_m);
  const double alpha = HeadingError(pose, target);
  if (std::abs(alpha) > options.rotate_in_place_rad) {
    command.omega_radps =
        std::copysign(std::min(options.max_omega_radps, options.heading_gain * std::abs(alpha)), alpha);
    return command;
  }
  const double distance = std::max((target - pose.position).norm(), 1e-6);
  const double curvature = 2.0 * std::sin(alpha) / distance;
  // Slower when pointing away (cos) and on the last lookahead before the goal,
  // so the goal is approached, not overshot.
  double v = options.max_v_mps * std::cos(alpha) * std::min(1.0, to_goal / options.lookahead_m);
  if (std::abs(v * curvature) > options.max_omega_radps) v = options.max_omega_radps / std::abs(curvature);
  command.v_mps = v;
  command.omega_radps = v * curvature;
  return command;
}

DiscreteAction DiscreteTurnOrForward(double heading_error_rad, const ControllerOptions& options) {
  if (std::abs(heading_error_rad) <= 0.5 * options.turn_step_rad) return DiscreteAction::kForward;
  return heading_error_rad > 0.0 ? DiscreteAction::kTurnLeft : DiscreteAction::kTurnRight;
}

DiscreteAction DiscreteStep(const PlanarPose& pose, const std::vector<Eigen::Vector2d>& path,
                            const ControllerOptions& options) {
  if (path.empty() || (path.back() - pose.position).norm() <= options.goal_tolerance_m)
    return DiscreteAction::kStop;
  // Look at least one step ahead: a nearer target would swing the heading
  // by more than a turn step each time the robot passes a path cell.
  const Eigen::Vector2d target =
      LookaheadPoint(pose, path, std::max(options.lookahead_m, options.forward_step_m));
  return DiscreteTurnOrForward(HeadingError(pose, target), options);
}

}  // namespace simslam
