// The closed loop of `simslam explore`: each step renders RGB-D at the
// robot's TRUE pose, applies the sensor model, tracks it with the SLAM, asks
// the policy (which sees only the SLAM's pose and live grid, or the oracle's)
// for an action, and moves the robot with actuation noise, stopping at
// contact with the GT mesh. Scored live against the ground truth, written to
// a run folder (docs/explore.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "simslam/core/rng.h"
#include "simslam/explore/policy.h"
#include "simslam/sim/explore_config.h"
#include "simslam/trajectories/collision.h"

namespace simslam {

// The robot base on the floor: centre (world x-y) and heading.
struct BodyPose {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  double yaw = 0.0;  // rad, 0 = +x
};

// The level camera at the base's centre, `camera_z` world z, looking along yaw.
SE3d CameraPoseOf(const BodyPose& T_world_body, double camera_z);

struct MotionResult {
  BodyPose pose;            // where the robot ended
  bool collided = false;    // the motion was stopped at contact
  double distance_m = 0.0;  // travelled (path length)
  double duration_s = 0.0;  // simulated time the action took
};

// Moves the robot body through the GT mesh. The body is a stack of spheres
// of the robot's radius between obstacle_min_height and height (what
// CollisionChecker::CheckSegment sweeps); a motion that would bring any of
// them closer than the radius to the mesh stops at the last clear point
// (bisection to contact_tolerance) and reports a collision: never passes through.
class RobotMotion {
 public:
  // Distance to contact is resolved to this (m).
  static constexpr double kContactTolerance = 0.002;

  RobotMotion(const CollisionChecker& checker, const RobotOptions& options, double floor_z,
              uint64_t noise_seed);

  // The body fits at xy (no sphere within its radius of the mesh).
  bool Clear(const Eigen::Vector2d& xy) const;
  // A straight move of `distance` (m, may be negative) along the heading,
  // noise-free, with the contact rule.
  MotionResult MoveStraight(const BodyPose& from, double distance) const;
  // One action with actuation noise: discrete forward / turns, or v/omega
  // held for one control period (diff-drive limits and acceleration limits
  // against the previous command). kStop waits one control period.
  MotionResult Apply(const BodyPose& from, const ExploreAction& action);

 private:
  std::vector<double> sphere_heights_;  // world z of the body's sphere centres
  const CollisionChecker& checker_;
  RobotOptions options_;
  Rng rng_;
  double v_ = 0.0, omega_ = 0.0;  // the last continuous command actually executed
};

struct ExploreRunOptions {
  std::string out_dir;   // the run folder
  bool record = false;   // also write RUN/sequence, a TUM-layout dataset of the run
  bool progress = true;  // a progress line on stderr
  bool force = false;    // write into a non-empty folder that is not an explore run

  bool IsValid(std::string* why) const;
};

struct ExploreSummary {
  bool complete = false;
  std::string reason;          // why it ended: done (the policy's reason), the step budget, or the failure
  int steps = 0;               // steps taken
  double sim_time_s = 0.0;     // simulated seconds
  double explorable_m2 = 0.0;  // GT explorable area
  double coverage_m2 = 0.0;
  double coverage = 0.0;  // fraction of the explorable area
  int steps_to_50 = -1;   // first step with coverage >= 0.5; -1 = never
  int steps_to_90 = -1;
  int collisions = 0;
  double path_length_m = 0.0;
  double ate_rmse_m = 0.0;        // SLAM online poses, SE3-aligned (0 with the oracle)
  double ate_final_rmse_m = 0.0;  // SLAM trajectory after Finish, SE3-aligned
  int tracked_steps = 0;          // steps the SLAM gave a pose for
  double grid_iou = 0.0;          // the policy's final grid against the GT grid (mean of free and occupied)
  // Wall time (timing.json, never metrics.json: it differs run to run).
  double wall_s = 0.0;       // the whole run: scene, GT grid, loop, outputs
  double loop_s = 0.0;       // the steps only
  double steps_per_s = 0.0;  // steps / loop_s: render + sensor + SLAM + policy + motion + scoring
  double render_median_ms = 0.0, coverage_median_ms = 0.0, slam_median_ms = 0.0, policy_median_ms = 0.0;
};

// Runs one exploration into options.out_dir: metrics.json, coverage.csv,
// coverage.png, topdown.png, report.html (and sequence/ with record). Bad
// input (start in a wall, an agent that fails, a folder in use) throws
// InputError after marking the run folder incomplete.
ExploreSummary RunExplore(const ExploreConfig& config, const ExploreRunOptions& options);

// Seeds "100-109" or "1,5,7" (or a mix): InputError "--seeds: ..." otherwise.
std::vector<uint64_t> ParseSeedList(const std::string& text);

struct ExploreBatchSummary {
  std::vector<uint64_t> seeds;
  std::vector<ExploreSummary> runs;  // one per seed, in order
};

// One run per scene seed into out_dir/seed_<s>/ (config seed and scene seed
// = s), then table.md and table.json: mean +- std of coverage, collisions,
// ATE and steps to 90 % for the config's policy and pose source.
ExploreBatchSummary RunExploreBatch(const ExploreConfig& config, const std::vector<uint64_t>& seeds,
                                    const ExploreRunOptions& options);

}  // namespace simslam
