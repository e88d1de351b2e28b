// The policies driving a simulated point robot on hand-made grid worlds: a
// ground-truth grid, a sensor that reveals cells in a range and field of
// view by ray casting, bumps at contact. Plus lost-tracking recovery, the
// random walker and the factory's errors.
#include "simslam/explore/policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <limits>
#include <numbers>

#include "simslam/core/error.h"

namespace simslam {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRes = 0.05;
// Coverage the frontier policy must reach on the test worlds (the issue's
// target is 0.95 of the explorable area; a perfect sensor here gives more).
constexpr double kMinCoverage = 0.97;

class GridWorld {
 public:
  // An 8 m x 6 m flat: three rooms, two doors, a table in the big room.
  GridWorld()
      : truth_(160, 120, kRes, Eigen::Vector2d(-1.0, -1.0)),
        map_(160, 120, kRes, Eigen::Vector2d(-1.0, -1.0)) {
    std::fill(truth_.cells.begin(), truth_.cells.end(), OccupancyGrid::kFree);
    // Cells whose centres lie in the box [x0, x1] x [y0, y1] become `cell`.
    auto fill = [&](double x0, double y0, double x1, double y1, int8_t cell) {
      for (int y = 0; y < truth_.height; ++y) {
        for (int x = 0; x < truth_.width; ++x) {
          const Eigen::Vector2d c = truth_.CellCenter(x, y);
          if (c.x() >= x0 && c.x() <= x1 && c.y() >= y0 && c.y() <= y1) truth_.at(x, y) = cell;
        }
      }
    };
    auto wall = [&](double x0, double y0, double x1, double y1) {
      fill(x0, y0, x1, y1, OccupancyGrid::kOccupied);
    };
    wall(-1.0, -1.0, 7.0, -0.9);  // outer walls
    wall(-1.0, 4.9, 7.0, 5.0);
    wall(-1.0, -1.0, -0.9, 5.0);
    wall(6.9, -1.0, 7.0, 5.0);
    wall(3.0, -1.0, 3.1, 5.0);  // splits left and right, a door at y 1.5 .. 2.4
    fill(3.0, 1.5, 3.1, 2.4, OccupancyGrid::kFree);
    wall(3.0, 2.0, 7.0, 2.1);  // splits the right part, a door at x 4.5 .. 5.4
    fill(4.5, 2.0, 5.4, 2.1, OccupancyGrid::kFree);
    wall(0.8, 2.5, 1.6, 3.1);  // the table
  }

  // A column the bump sensor finds but the depth camera never sees (glass).
  void AddInvisible(const Eigen::Vector2d& p_world, double half_m) {
    for (int y = 0; y < truth_.height; ++y) {
      for (int x = 0; x < truth_.width; ++x) {
        const Eigen::Vector2d c = truth_.CellCenter(x, y);
        if (std::abs(c.x() - p_world.x()) <= half_m && std::abs(c.y() - p_world.y()) <= half_m)
          invisible_.push_back({x, y});
      }
    }
  }

  void Place(const Eigen::Vector2d& p, double yaw) {
    pose_.position = p;
    pose_.yaw = yaw;
    start_ = p;
  }

  SE3d T_world_camera() const {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(pose_.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                              R_world_cvcamera_looking_x();
    return SE3d(R, Eigen::Vector3d(pose_.position.x(), pose_.position.y(), 0.5));
  }

  // Reveals what a 90-degree, 3 m depth camera sees from the current pose.
  void Sense() {
    for (double a = -45.0; a <= 45.0; a += 0.25) {
      const Eigen::Vector2d dir(std::cos(pose_.yaw + a * kDeg), std::sin(pose_.yaw + a * kDeg));
      for (double s = 0.0; s <= 3.0; s += 0.5 * kRes) {
        int x, y;
        if (!truth_.WorldToCell(pose_.position + s * dir, &x, &y)) break;
        if (truth_.at(x, y) == OccupancyGrid::kOccupied) {
          map_.at(x, y) = OccupancyGrid::kOccupied;
          break;
        }
        map_.at(x, y) = OccupancyGrid::kFree;
      }
    }
  }

  // Applies one action; a motion into an obstacle stops at contact and bumps.
  void Act(const ExploreAction& action, double dt_s) {
    bumped_ = false;
    Eigen::Vector2d delta = Eigen::Vector2d::Zero();
    const Eigen::Vector2d heading(std::cos(pose_.yaw), std::sin(pose_.yaw));
    switch (action.kind) {
      case ExploreAction::kStop:
        return;
      case ExploreAction::kTurnLeft:
        pose_.yaw += 10 * kDeg;
        return;
      case ExploreAction::kTurnRight:
        pose_.yaw -= 10 * kDeg;
        return;
      case ExploreAction::kForward:
        delta = 0.25 * heading;
        break;
      case ExploreAction::kVelocity:
        EXPECT_LE(std::abs(action.v_mps), 0.5 + 1e-9);
        EXPECT_LE(std::abs(action.omega_radps), 1.0 + 1e-9);
        pose_.yaw += action.omega_radps * dt_s;
        delta = action.v_mps * dt_s * Eigen::Vector2d(std::cos(pose_.yaw), std::sin(pose_.yaw));
        break;
    }
    const int samples = 25;
    for (int i = 1; i <= samples; ++i) {
      const Eigen::Vector2d p = pose_.position + delta / samples;
      if (Collides(p)) {
        bumped_ = true;
        ++bumps_;
        return;
      }
      path_m_ += (delta / samples).norm();
      pose_.position = p;
    }
  }

  bool Collides(const Eigen::Vector2d& p) const {
    auto hit = [&](int x, int y) { return (truth_.CellCenter(x, y) - p).norm() < kBodyRadius; };
    int cx, cy;
    if (!truth_.WorldToCell(p, &cx, &cy)) return true;
    const int r = static_cast<int>(std::ceil(kBodyRadius / kRes)) + 1;
    for (int y = std::max(0, cy - r); y <= std::min(truth_.height - 1, cy + r); ++y) {
      for (int x = std::max(0, cx - r); x <= std::min(truth_.width - 1, cx + r); ++x) {
        if (truth_.at(x, y) == OccupancyGrid::kOccupied && hit(x, y)) return true;
      }
    }
    for (const Eigen::Vector2i& c : invisible_) {
      if (hit(c.x(), c.y())) return true;
    }
    return false;
  }

  // Seen free cells of the free space connected to the start, over all of it.
  double Coverage() const {
    int sx, sy;
    EXPECT_TRUE(truth_.WorldToCell(start_, &sx, &sy));
    std::vector<uint8_t> seen(truth_.cells.size(), 0);
    std::deque<int> queue{sy * truth_.width + sx};
    seen[queue.front()] = 1;
    int explorable = 0, covered = 0;
    while (!queue.empty()) {
      const int i = queue.front();
      queue.pop_front();
      ++explorable;
      covered += map_.cells[i] == OccupancyGrid::kFree;
      const int x = i % truth_.width, y = i / truth_.width;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= truth_.width || ny >= truth_.height) continue;
          const int j = ny * truth_.width + nx;
          if (seen[j] || truth_.cells[j] != OccupancyGrid::kFree) continue;
          seen[j] = 1;
          queue.push_back(j);
        }
      }
    }
    return static_cast<double>(covered) / explorable;
  }

  const OccupancyGrid& map() const { return map_; }
  const PlanarPose& pose() const { return pose_; }
  bool bumped() const { return bumped_; }
  int bumps() const { return bumps_; }

  // Smaller than the policy's 0.18 m so that a careful policy never touches.
  static constexpr double kBodyRadius = 0.15;

 private:
  OccupancyGrid truth_, map_;
  std::vector<Eigen::Vector2i> invisible_;
  PlanarPose pose_;
  Eigen::Vector2d start_ = Eigen::Vector2d::Zero();
  bool bumped_ = false;
  int bumps_ = 0;
  double path_m_ = 0.0;
};

struct RunResult {
  int steps = 0;
  bool done = false;
  std::string reason;
  double coverage = 0.0;
  int bumps = 0;
};

RunResult Explore(GridWorld& world, ExplorationPolicy& policy, int max_steps, double dt_s) {
  RunResult result;
  for (int step = 0; step < max_steps; ++step) {
    world.Sense();
    ExploreObservation observation;
    observation.step = step;
    observation.t_ns = static_cast<int64_t>(std::llround(step * dt_s * 1e9));
    observation.T_world_camera = world.T_world_camera();
    observation.grid = &world.map();
    observation.bumped = world.bumped();
    observation.inliers = 100;
    const ExploreDecision decision = policy.Decide(observation);
    result.steps = step + 1;
    if (decision.done) {
      result.done = true;
      result.reason = decision.reason;
      break;
    }
    world.Act(decision.action, dt_s);
  }
  result.coverage = world.Coverage();
  result.bumps = world.bumps();
  return result;
}

TEST(FrontierPolicy, DiscreteExploresTheFlatWithoutCollisions) {
  GridWorld world;
  world.Place({0.0, 0.0}, 0.3);
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", PolicyOptions());
  const RunResult result = Explore(world, *policy, 1500, 0.1);
  EXPECT_TRUE(result.done) << result.steps;
  EXPECT_NE(result.reason.find("explored"), std::string::npos) << result.reason;
  EXPECT_GE(result.coverage, kMinCoverage);
  EXPECT_EQ(result.bumps, 0);
  EXPECT_TRUE(policy->Frontiers().empty());
  std::printf("discrete: %d steps, coverage %.4f\n", result.steps, result.coverage);
}

TEST(FrontierPolicy, ContinuousExploresTheFlatWithoutCollisions) {
  GridWorld world;
  world.Place({5.5, 4.0}, -2.0);
  PolicyOptions options;
  options.mode = ActionMode::kContinuous;
  options.progress_timeout_steps = 60;  // 6 s at 10 Hz
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", options);
  const RunResult result = Explore(world, *policy, 6000, 0.1);
  EXPECT_TRUE(result.done) << result.steps;
  EXPECT_GE(result.coverage, kMinCoverage);
  EXPECT_EQ(result.bumps, 0);
  std::printf("continuous: %d steps, coverage %.4f\n", result.steps, result.coverage);
}

TEST(FrontierPolicy, GetsAroundAnObstacleOnlyTheBumperFinds) {
  GridWorld world;
  world.Place({0.0, 0.0}, 0.0);
  world.AddInvisible({0.25, 1.6}, 0.1);  // on the way from the start to the top of the left room
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", PolicyOptions());
  const RunResult result = Explore(world, *policy, 2000, 0.1);
  EXPECT_TRUE(result.done) << result.steps;
  EXPECT_GE(result.coverage, kMinCoverage);
  EXPECT_GE(result.bumps, 1);
  EXPECT_LE(result.bumps, 6);  // a bump makes the contact point an obstacle: few repeats
}

TEST(FrontierPolicy, ReturnsToTheStart) {
  GridWorld world;
  world.Place({0.0, 0.0}, 0.3);
  PolicyOptions options;
  options.return_to_start = true;
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", options);
  const RunResult result = Explore(world, *policy, 2000, 0.1);
  EXPECT_TRUE(result.done);
  EXPECT_NE(result.reason.find("returned to the start"), std::string::npos) << result.reason;
  EXPECT_LE(world.pose().position.norm(), options.controller.goal_tolerance_m + 1e-9);
}

TEST(FrontierPolicy, LostTrackingTurnsTowardsTheBestTexturedViewThenSweeps) {
  PolicyOptions options;
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", options);
  GridWorld world;
  world.Place({0.0, 0.0}, 0.0);
  world.Sense();
  auto observe = [&](int step, std::optional<SE3d> T_world_camera, int inliers) {
    ExploreObservation observation;
    observation.step = step;
    observation.t_ns = step * 100'000'000LL;
    observation.T_world_camera = T_world_camera;
    observation.tracking = T_world_camera ? TrackingState::kTracking : TrackingState::kLost;
    observation.inliers = inliers;
    observation.grid = &world.map();
    return policy->Decide(observation);
  };
  // A well-textured view facing yaw 0, then a poor one facing yaw 90 degrees.
  observe(0, world.T_world_camera(), 300);
  world.Place({0.0, 0.0}, 90 * kDeg);
  observe(1, world.T_world_camera(), 20);
  int step = 2;
  for (int i = 0; i < options.lost_wait_steps; ++i) {
    EXPECT_EQ(observe(step++, std::nullopt, 0).action.kind, ExploreAction::kStop);
  }
  for (int i = 0; i < 9; ++i) {  // 90 degrees back to the textured heading, by dead reckoning
    EXPECT_EQ(observe(step++, std::nullopt, 0).action.kind, ExploreAction::kTurnRight) << i;
  }
  for (int i = 0; i < options.lost_wait_steps; ++i) {
    EXPECT_EQ(observe(step++, std::nullopt, 0).action.kind, ExploreAction::kStop);
  }
  for (int i = 0; i < 36; ++i) {  // then a full circle
    EXPECT_EQ(observe(step++, std::nullopt, 0).action.kind, ExploreAction::kTurnLeft) << i;
  }
  // Bounded: without relocalisation the run ends with a reason.
  ExploreDecision decision;
  for (int i = 0; i < 500 && !decision.done; ++i) decision = observe(step++, std::nullopt, 0);
  EXPECT_TRUE(decision.done);
  EXPECT_NE(decision.reason.find("tracking lost"), std::string::npos) << decision.reason;
}

TEST(FrontierPolicy, ResumesAfterRelocalisation) {
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", PolicyOptions());
  GridWorld world;
  world.Place({0.0, 0.0}, 0.3);
  ExploreObservation observation;
  observation.grid = &world.map();
  world.Sense();
  observation.T_world_camera = world.T_world_camera();
  EXPECT_FALSE(policy->Decide(observation).done);
  observation.T_world_camera.reset();
  observation.tracking = TrackingState::kLost;
  for (int i = 1; i < 10; ++i) {
    observation.step = i;
    EXPECT_FALSE(policy->Decide(observation).done);
  }
  observation.T_world_camera = world.T_world_camera();
  observation.tracking = TrackingState::kRelocalized;
  const ExploreDecision decision = policy->Decide(observation);
  EXPECT_FALSE(decision.done);
  EXPECT_NE(decision.action.kind, ExploreAction::kStop);
  EXPECT_FALSE(policy->Frontiers().empty());
}

TEST(FrontierPolicy, EmptyMapIsWaitedForThenReported) {
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", PolicyOptions());
  const OccupancyGrid empty(100, 100, kRes, Eigen::Vector2d(-2.5, -2.5));
  ExploreObservation observation;
  observation.grid = &empty;
  observation.T_world_camera = SE3d();
  ExploreDecision decision;
  int steps = 0;
  for (; steps < 200 && !decision.done; ++steps) {
    decision = policy->Decide(observation);
    if (!decision.done) {
      EXPECT_EQ(decision.action.kind, ExploreAction::kTurnLeft);
    }
  }
  EXPECT_TRUE(decision.done);
  EXPECT_EQ(steps, 73);  // two full turns of 36 steps, then done
  EXPECT_NE(decision.reason.find("no map"), std::string::npos);
}

TEST(RandomPolicy, BouncesAndIsSeeded) {
  PolicyOptions options;
  options.seed = 42;
  auto actions = [&](uint64_t seed) {
    options.seed = seed;
    GridWorld world;
    world.Place({0.0, 0.0}, 0.0);
    std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("random", options);
    std::vector<int> kinds;
    for (int step = 0; step < 300; ++step) {
      ExploreObservation observation;
      observation.step = step;
      observation.bumped = world.bumped();
      const ExploreDecision decision = policy->Decide(observation);
      if (world.bumped()) {  // never straight back into it
        EXPECT_NE(decision.action.kind, ExploreAction::kForward);
      }
      kinds.push_back(decision.action.kind);
      world.Act(decision.action, 0.1);
    }
    EXPECT_GT(world.bumps(), 0);
    return kinds;
  };
  EXPECT_EQ(actions(42), actions(42));
  EXPECT_NE(actions(42), actions(43));
}

// A level depth camera at camera_z above the floor at `pose`, in front of a
// wall x = wall_x (world) that reaches from the floor to above the camera:
// depth_z per pixel is the wall's, or the floor's where the ray meets the
// floor first, or 0 (nothing within range) where it never meets the wall.
ImageF32 WallDepth(const CameraModel& camera, const PlanarPose& pose, double camera_z, double wall_x) {
  ImageF32 depth(camera.width, camera.height, 1);
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray = camera.Unproject(Eigen::Vector2d(u, v));  // z = 1
      // Horizontal direction of the ray in the world (forward 1, left -x).
      const double dir_x = std::cos(pose.yaw) * 1.0 - std::sin(pose.yaw) * -ray.x();
      double z =
          dir_x > 1e-9 ? (wall_x - pose.position.x()) / dir_x : std::numeric_limits<double>::infinity();
      if (ray.y() > 0.0) z = std::min(z, camera_z / ray.y());  // the floor
      depth.at(u, v) = z <= 8.0 ? static_cast<float>(z) : 0.0f;
    }
  }
  return depth;
}

// Regression for issue 13's collisions with the SLAM pose: the map the
// policy plans on can be wrong near a wall (drift, a relocalisation); the
// depth frame is not. A wall that only the depth image shows, with the grid
// all free up to a frontier behind it, must stop the robot before contact.
TEST(FrontierPolicy, AWallOnlyInTheDepthImageStopsTheRobotBeforeContact) {
  constexpr double kCameraZ = 0.5, kWallX = 1.0, kRadius = 0.18;
  const CameraModel camera = CameraModel::FromHfov(160, 120, 90.0 * kDeg);
  OccupancyGrid grid(160, 120, kRes, Eigen::Vector2d(-1.0, -1.0));
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      grid.at(x, y) = grid.CellCenter(x, y).x() < 4.0 ? OccupancyGrid::kFree : OccupancyGrid::kUnknown;
    }
  }
  for (const bool layer : {true, false}) {
    PolicyOptions options;
    options.local.enabled = layer;
    options.local.camera_height_m = kCameraZ;
    std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", options);
    PlanarPose pose;
    pose.position = Eigen::Vector2d(0.0, 2.0);
    double max_x = pose.position.x();
    int contacts = 0;
    for (int step = 0; step < 60; ++step) {
      const ImageF32 depth = WallDepth(camera, pose, kCameraZ, kWallX);
      ExploreObservation observation;
      observation.step = step;
      observation.t_ns = step * 100000000LL;
      const Eigen::Matrix3d R = Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                R_world_cvcamera_looking_x();
      observation.T_world_camera = SE3d(R, Eigen::Vector3d(pose.position.x(), pose.position.y(), kCameraZ));
      observation.grid = &grid;
      observation.inliers = 100;
      observation.depth_z = &depth;
      observation.camera = &camera;
      const ExploreDecision decision = policy->Decide(observation);
      ASSERT_FALSE(decision.done) << decision.reason;
      if (decision.action.kind == ExploreAction::kTurnLeft) pose.yaw += 10 * kDeg;
      if (decision.action.kind == ExploreAction::kTurnRight) pose.yaw -= 10 * kDeg;
      if (decision.action.kind == ExploreAction::kForward) {
        pose.position += 0.25 * Eigen::Vector2d(std::cos(pose.yaw), std::sin(pose.yaw));
        if (pose.position.x() + kRadius > kWallX) {  // contact: stopped at the wall
          pose.position.x() = kWallX - kRadius;
          ++contacts;
        }
      }
      max_x = std::max(max_x, pose.position.x());
    }
    if (layer) {
      EXPECT_EQ(contacts, 0);
      EXPECT_LE(max_x + kRadius, kWallX - 0.02);  // the margin kept, not just no contact
    } else {
      EXPECT_GT(contacts, 0) << "without the layer the grid-only policy drives into the wall";
    }
  }
}

TEST(LocalObstacleLayer, MemoryFollowsTheMotionAndForgetsOldFrames) {
  LocalLayerOptions options;
  options.camera_height_m = 0.5;
  options.memory_frames = 3;
  LocalObstacleLayer layer(options);
  const CameraModel camera = CameraModel::FromHfov(160, 120, 90.0 * kDeg);
  const ImageF32 depth = WallDepth(camera, PlanarPose(), 0.5, 1.0);  // a wall 1 m ahead
  layer.Update(PlanarMotion(), &depth, &camera);
  ASSERT_FALSE(layer.points_body().empty());
  for (const Eigen::Vector2d& p : layer.points_body()) EXPECT_NEAR(p.x(), 1.0, 1e-4);
  EXPECT_NEAR(layer.FreeDistanceAhead(0.18), 1.0 - 0.23, 1e-3);
  // Turn 90 degrees left without a frame: the wall is now on the right.
  PlanarMotion turn;
  turn.yaw_rad = 0.5 * std::numbers::pi;
  layer.Update(turn, nullptr, nullptr);
  ASSERT_FALSE(layer.points_body().empty());
  for (const Eigen::Vector2d& p : layer.points_body()) EXPECT_NEAR(p.y(), -1.0, 1e-4);
  EXPECT_TRUE(std::isinf(layer.FreeDistanceAhead(0.18)));
  layer.Update(PlanarMotion(), nullptr, nullptr);
  EXPECT_FALSE(layer.points_body().empty());
  layer.Update(PlanarMotion(), nullptr, nullptr);  // the frame with the wall is the fourth newest now
  EXPECT_TRUE(layer.points_body().empty());
}

TEST(CreatePolicy, UnknownNameListsTheValidOnes) {
  try {
    CreatePolicy("wander", PolicyOptions());
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'wander'"), std::string::npos) << message;
    EXPECT_NE(message.find("frontier, random, external"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos);
  }
}

TEST(CreatePolicy, InvalidOptionsAndAMissingAgentAreInputErrors) {
  PolicyOptions options;
  options.costmap.robot_radius_m = -1.0;
  EXPECT_THROW(CreatePolicy("frontier", options), InputError);
  EXPECT_THROW(CreatePolicy("external", PolicyOptions()), InputError);  // no agent command
}

}  // namespace
}  // namespace simslam
