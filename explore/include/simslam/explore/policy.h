// The exploration policies the closed loop calls once per step: frontier
// exploration on the SLAM's map, a random bounce walker (baseline) and an
// external program speaking a line protocol (docs/explore.md). A policy sees
// only what a real robot would: its SLAM's pose and grid, the tracking state,
// the current depth image and intrinsics, a bump sensor and the clock.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/pose.h"
#include "simslam/explore/controller.h"
#include "simslam/explore/costmap.h"
#include "simslam/explore/frontier.h"
#include "simslam/explore/local_layer.h"
#include "simslam/explore/planner.h"
#include "simslam/slam/slam.h"

namespace simslam {

enum class ActionMode { kDiscrete, kContinuous };
const char* ActionModeName(ActionMode mode);

struct ExploreAction {
  // kStop: no motion this step (ending the run is ExploreDecision::done).
  // kForward / kTurnLeft / kTurnRight: the discrete moves (ControllerOptions'
  // forward_step_m and turn_step_rad). kVelocity: v/omega for one step.
  enum Kind { kStop, kForward, kTurnLeft, kTurnRight, kVelocity } kind = kStop;
  double v_mps = 0.0, omega_radps = 0.0;  // kVelocity only
};
const char* ExploreActionName(ExploreAction::Kind kind);

struct ExploreObservation {
  int step = 0;
  int64_t t_ns = 0;
  std::optional<SE3d>
      T_world_camera;  // the pose the policy may use (SLAM's, or the oracle's); nullopt when lost
  TrackingState tracking = TrackingState::kTracking;
  int features = 0;                     // features the SLAM found in this frame (TrackResult::features)
  int inliers = 0;                      // map points that supported its pose (TrackResult::inliers)
  const OccupancyGrid* grid = nullptr;  // the live map (SLAM's); may be empty early on
  bool bumped = false;                  // the last motion was stopped by contact (a bump sensor)
  // This step's depth_z image (metres, 0 = no measurement; what the SLAM was
  // given, after the sensor model) and its camera: the live sensor for the
  // frontier policy's local obstacle layer. Either may be null.
  const ImageF32* depth_z = nullptr;
  const CameraModel* camera = nullptr;
  std::string rgb_path, depth_path;  // files of this step's images, for external agents (may be empty)
  std::string grid_path;             // the grid as a map_server YAML, for external agents (may be empty)
};

// done: explored / budget / no reachable frontier; reason says which.
struct ExploreDecision {
  ExploreAction action;
  bool done = false;
  std::string reason;
};

class ExplorationPolicy {
 public:
  virtual ~ExplorationPolicy() = default;
  virtual ExploreDecision Decide(const ExploreObservation& observation) = 0;
  // Current frontiers and goal, for the run's top-down image (may be empty).
  virtual std::vector<Frontier> Frontiers() const { return {}; }
  // The path being followed (world x-y), for the same image; may be empty.
  virtual std::vector<Eigen::Vector2d> CurrentPath() const { return {}; }
};

struct PolicyOptions {
  ActionMode mode = ActionMode::kDiscrete;
  uint64_t seed = 0;  // the random walker's turns (the frontier policy is deterministic)

  CostmapOptions costmap;  // robot_radius_m (0.18) lives here
  PlannerOptions planner;
  FrontierOptions frontier;
  ControllerOptions controller;
  // Obstacles from the current depth frame (and the last few), in the robot
  // frame: marked in the map planned on at the current pose estimate, and an
  // emergency stop for forward motion into them (local_layer.h).
  LocalLayerOptions local;

  // Frontiers, costmap and distance field are rebuilt when the grid changed
  // and this many steps passed since the last rebuild (a keyframe changes the
  // map every few steps; rebuilding on each is wasted work), or at once when
  // the goal is reached, blacklisted, or the path crosses a newly lethal cell.
  int replan_interval_steps = 5;
  // A frontier keeps being the goal unless another beats its utility by this
  // much (metres of utility): without it two similar frontiers take turns.
  double goal_hysteresis = 1.0;
  // Progress timeout: a goal the robot has not approached by more than
  // progress_min_m within progress_timeout_steps is blacklisted (radius
  // blacklist_radius_m around its goal point); 40 discrete steps allow a
  // half turn (18 steps) and some driving. A reached goal whose frontier is
  // still there is first faced (the camera looks one way), then blacklisted.
  int progress_timeout_steps = 40;
  double progress_min_m = 0.25;
  double blacklist_radius_m = 0.5;
  // Frontiers below frontier.min_frontier_size_m but at least this long are
  // goals only when no larger one is left: a doorway seen at an angle shows
  // a short frontier, and must not end the run while a room lies behind it.
  double final_min_frontier_size_m = 0.2;
  // When no reachable frontier remains: turn once in place to look around
  // (the map may be empty or blind behind the robot) before giving up.
  bool spin_before_done = true;
  // Then, with return_to_start, drive back to the first pose (on known free
  // cells only) before reporting done.
  bool return_to_start = false;

  // Bumps: the contact point (robot radius ahead) becomes an obstacle in the
  // policy's own overlay of the map (what a bumper layer does), the robot
  // backs off (continuous: bump_backoff_steps at -bump_backoff_mps; discrete
  // has no reverse, so it turns away by replanning around the new obstacle)
  // and replans; the goal is blacklisted after max_bumps_per_goal bumps.
  int bump_backoff_steps = 3;
  double bump_backoff_mps = 0.1;
  int max_bumps_per_goal = 3;

  // Lost tracking (no pose, or kLost): stop lost_wait_steps, then turn in
  // place (dead-reckoned from the policy's own commands since the last pose)
  // towards the heading of the best-textured recent view (most inliers among
  // the last pose_history_length poses), wait lost_wait_steps again, then turn
  // a full circle; max_recovery_attempts rounds, then done.
  int lost_wait_steps = 3;
  int pose_history_length = 100;
  int max_recovery_attempts = 3;

  // The random walker turns a seeded angle in [random_turn_min_rad, pi] after a bump.
  double random_turn_min_rad = 0.5;

  // external: the agent's command line (run by /bin/sh -c) and how long it
  // may take to answer one observation before the run fails.
  std::string agent_command;
  double agent_timeout_s = 10.0;

  bool IsValid(std::string* why) const;
};

// "frontier", "random" or "external"; InputError on an unknown name (listing
// the valid ones) or invalid options. The external policy starts its agent here.
std::unique_ptr<ExplorationPolicy> CreatePolicy(const std::string& name, const PolicyOptions& options);
// The names CreatePolicy accepts.
std::vector<std::string> PolicyNames();

}  // namespace simslam
