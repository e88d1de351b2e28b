// The closed exploration loop: the contact rule of the robot's motion, the
// GT explorable area and coverage on box rooms with answers written down by
// hand, a short closed-loop run on the small apartment, determinism, and bad
// input.
#include "simslam/sim/explore_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>

#include "../trajectories/box_scenes.h"
#include "generate_fixture.h"
#include "simslam/core/fs.h"
#include "simslam/scenes/scene_config.h"
#include "simslam/sim/explore_score.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;
using testing::BoxRoom;
using testing::TempDir;
using testing::TwoRooms;

// CheckSegment samples the sweep at >= 1 cm near contact and the bisection
// stops at RobotMotion::kContactTolerance: the contact point is this exact.
constexpr double kContactSlack = 0.015;
// A GT grid loses one cell along each wall (cells the wall touches are
// occupied): perimeter x this many cells. And the round body misses part of
// each corner: less than a square of its radius plus a cell.
constexpr double kWallCells = 1.0;
double CornerLoss(const RobotOptions& robot, const ScoringOptions& scoring) {
  return (robot.radius + scoring.grid_resolution) * (robot.radius + scoring.grid_resolution);
}
// Coverage of a wedge differs from its area by the cells its edges cut.
constexpr double kEdgeCellFraction = 1.0;

RobotOptions NoiselessRobot() {
  RobotOptions robot;
  robot.forward_sigma = 0.0;
  robot.turn_sigma = 0.0;
  return robot;
}

std::string SmallApartmentConfig() {
  return std::string(SIMSLAM_SOURCE_DIR) + "/configs/explore/small_apartment.yaml";
}

TEST(RobotMotionTest, MotionIntoAWallStopsAtContactAndCountsOneCollision) {
  const Scene scene = BoxRoom();  // interior [0, 4] x [0, 3], floor at z = 0
  const CollisionChecker checker(scene);
  const RobotOptions robot = NoiselessRobot();
  RobotMotion motion(checker, robot, 0.0, /*noise_seed=*/1);
  const double contact_x = 4.0 - robot.radius;  // the east wall's face minus the radius

  // A long straight move stops at contact, never beyond.
  const MotionResult long_move = motion.MoveStraight({{2.0, 1.5}, 0.0}, 3.0);
  EXPECT_TRUE(long_move.collided);
  EXPECT_NEAR(long_move.pose.xy.x(), contact_x, kContactSlack);
  EXPECT_LE(long_move.pose.xy.x(), contact_x + 1e-9);
  EXPECT_NEAR(long_move.pose.xy.y(), 1.5, 1e-12);
  EXPECT_NEAR(long_move.distance_m, contact_x - 2.0, kContactSlack);

  // Discrete forward steps from 0.5 m before contact: two clear, then each
  // step into the wall is one collision and no progress.
  BodyPose body{{contact_x - 0.5, 1.5}, 0.0};
  int collisions = 0;
  ExploreAction forward;
  forward.kind = ExploreAction::kForward;
  for (int step = 0; step < 2; ++step) {
    const MotionResult r = motion.Apply(body, forward);
    EXPECT_FALSE(r.collided) << step;
    EXPECT_NEAR(r.distance_m, robot.forward_step, 1e-12);
    body = r.pose;
  }
  const MotionResult bump = motion.Apply(body, forward);
  collisions += bump.collided;
  EXPECT_EQ(collisions, 1);
  EXPECT_LE(bump.pose.xy.x(), contact_x + 1e-9);
  EXPECT_TRUE(motion.Clear(bump.pose.xy));

  // A clear move and a turn in place (a round base cannot collide turning).
  const MotionResult back = motion.MoveStraight({{2.0, 1.5}, std::numbers::pi}, 0.5);
  EXPECT_FALSE(back.collided);
  EXPECT_NEAR(back.pose.xy.x(), 1.5, 1e-12);
  ExploreAction turn;
  turn.kind = ExploreAction::kTurnLeft;
  const MotionResult turned = motion.Apply(bump.pose, turn);
  EXPECT_FALSE(turned.collided);
  EXPECT_NEAR(turned.pose.yaw, robot.turn_step, 1e-12);
}

TEST(RobotMotionTest, ContinuousCommandsStopAtContactToo) {
  const Scene scene = BoxRoom();
  const CollisionChecker checker(scene);
  RobotOptions robot = NoiselessRobot();
  RobotMotion motion(checker, robot, 0.0, 1);
  ExploreAction drive;
  drive.kind = ExploreAction::kVelocity;
  drive.v_mps = robot.drive.max_speed;
  BodyPose body{{3.0, 1.5}, 0.0};
  int collisions = 0;
  for (int step = 0; step < 100; ++step) {
    const MotionResult r = motion.Apply(body, drive);
    collisions += r.collided;
    body = r.pose;
    ASSERT_LE(body.xy.x(), 4.0 - robot.radius + 1e-9) << step;
  }
  EXPECT_GE(collisions, 1);
  EXPECT_NEAR(body.xy.x(), 4.0 - robot.radius, kContactSlack);
}

TEST(ExplorableAreaTest, RectangularRoomIsItsFloorLessTheWallCells) {
  const Scene scene = BoxRoom();
  const CollisionChecker checker(scene);
  const RobotOptions robot;
  const ScoringOptions scoring;
  const OccupancyGrid grid = BuildSceneGrid(checker, 0.0, robot, scoring);
  const ExplorableArea area = FindExplorableArea(grid, {2.0, 1.5}, robot.radius);
  ASSERT_TRUE(area.start_ok);
  const double floor_m2 = 4.0 * 3.0, perimeter_m = 2.0 * (4.0 + 3.0);
  EXPECT_LE(area.area_m2, floor_m2);
  EXPECT_NEAR(area.area_m2, floor_m2,
              perimeter_m * kWallCells * scoring.grid_resolution + 4 * CornerLoss(robot, scoring));
  // A start inside the wall is no start.
  EXPECT_FALSE(FindExplorableArea(grid, {4.05, 1.5}, robot.radius).start_ok);
}

TEST(ExplorableAreaTest, DoorNarrowerThanTheRobotClosesTheSecondRoom) {
  const Scene scene = TwoRooms();  // two 4 x 3 rooms, a 1 m door, a 0.5 m cube in the east one
  const CollisionChecker checker(scene);
  RobotOptions robot;
  const ScoringOptions scoring;
  const OccupancyGrid grid = BuildSceneGrid(checker, 0.0, robot, scoring);
  const double room_m2 = 12.0, cube_m2 = 0.25, perimeter_m = 2.0 * 14.0 + 2.0;  // rooms and cube
  const int corners = 2 * 4 + 4;
  const ExplorableArea both = FindExplorableArea(grid, {1.0, 1.5}, robot.radius);
  EXPECT_NEAR(both.area_m2, 2.0 * room_m2 - cube_m2,
              perimeter_m * kWallCells * scoring.grid_resolution + corners * CornerLoss(robot, scoring));
  const double wide_radius = 0.6;  // a 1.2 m robot does not fit the 1 m door
  const ExplorableArea west = FindExplorableArea(grid, {1.0, 1.5}, wide_radius);
  EXPECT_LT(west.area_m2, room_m2);
  EXPECT_GT(west.area_m2, 0.5 * room_m2);
}

// Range of every pixel by casting the camera's rays into the mesh.
ImageF32 CastRange(const CollisionChecker& checker, const RayTable& rays, const SE3d& T_world_camera) {
  ImageF32 range(rays.width, rays.height, 1);
  for (int y = 0; y < rays.height; ++y) {
    for (int x = 0; x < rays.width; ++x) {
      const Eigen::Vector3d d = T_world_camera.rotation() * rays.at(x, y).cast<double>();
      const std::optional<RayHit> hit = checker.CastRay(T_world_camera.translation(), d);
      range.at(x, y) = hit ? static_cast<float>(hit->distance) : 0.0f;
    }
  }
  return range;
}

TEST(CoverageTest, OneViewCoversTheWedgeInFrontOfTheCamera) {
  const Scene scene = BoxRoom();
  const CollisionChecker checker(scene);
  const RobotOptions robot;
  ScoringOptions scoring;
  scoring.ray_stride = 1;
  const OccupancyGrid grid = BuildSceneGrid(checker, 0.0, robot, scoring);
  const ExplorableArea area = FindExplorableArea(grid, {2.0, 1.5}, robot.radius);
  CoverageTracker coverage(grid, area.explorable, 0.0, robot, scoring);
  EXPECT_EQ(coverage.covered_cells(), 0);

  // From (2, 1.5) looking along +x with a 90 deg horizontal field of view:
  // the wedge |y - 1.5| <= x - 2 inside the room, 1.5^2 + 0.5 * 3 = 3.75 m^2.
  const CameraModel camera = CameraModel::FromHfov(160, 120, 0.5 * std::numbers::pi);
  const RayTable rays = RayTable::Build(camera);
  const SE3d T_world_camera = CameraPoseOf({{2.0, 1.5}, 0.0}, robot.camera_height);
  coverage.Integrate(CastRange(checker, rays, T_world_camera), rays, T_world_camera);
  const double wedge_m2 = 3.75, edges_m = 2.0 * std::sqrt(2.0) * 1.5 + 3.0 + 1.0;
  EXPECT_NEAR(coverage.covered_m2(), wedge_m2, edges_m * scoring.grid_resolution * kEdgeCellFraction);
  // Seeing the same again adds nothing; turning round covers the other half.
  const int once = coverage.covered_cells();
  coverage.Integrate(CastRange(checker, rays, T_world_camera), rays, T_world_camera);
  EXPECT_EQ(coverage.covered_cells(), once);
  const SE3d T_world_back = CameraPoseOf({{2.0, 1.5}, std::numbers::pi}, robot.camera_height);
  coverage.Integrate(CastRange(checker, rays, T_world_back), rays, T_world_back);
  EXPECT_NEAR(coverage.covered_m2(), 2.0 * wedge_m2,
              2.0 * edges_m * scoring.grid_resolution * kEdgeCellFraction);
  // The oracle's map holds the east wall as occupied where it was seen (its
  // face x = 4 is a cell edge: its points fall on either side).
  int cx = 0, cy = 0;
  ASSERT_TRUE(coverage.observed().WorldToCell({4.0, 1.5}, &cx, &cy));
  EXPECT_TRUE(coverage.observed().at(cx, cy) == OccupancyGrid::kOccupied ||
              coverage.observed().at(cx - 1, cy) == OccupancyGrid::kOccupied);
}

TEST(AteTest, ATrajectoryMovedByAKnownRigidMotionAlignsBackToZero) {
  std::vector<Eigen::Vector3d> truth, est;
  const SE3d T(ExpSO3(Eigen::Vector3d(0.1, -0.2, 0.7)), Eigen::Vector3d(1.0, -2.0, 0.5));
  for (int i = 0; i < 20; ++i) {
    truth.emplace_back(0.3 * i, std::sin(0.4 * i), 0.8);
    est.push_back(T * truth.back());
  }
  EXPECT_NEAR(AlignedAteRmse(est, truth), 0.0, 1e-9);
  est[5].x() += 1.0;
  EXPECT_GT(AlignedAteRmse(est, truth), 0.1);
}

ExploreRunOptions Quiet(const std::string& out) {
  ExploreRunOptions options;
  options.out_dir = out;
  options.progress = false;
  return options;
}

// Steps of the closed-loop tests: a few rooms' worth of the small apartment.
constexpr int kLoopSteps = 150;
// Frontier exploration with the SLAM covers at least this much in kLoopSteps
// (measured 0.57; the bound leaves room for tuning of the policy and SLAM).
constexpr double kMinLoopCoverage = 0.4;

TEST(ExploreLoopTest, FrontierWithSlamExploresAndIsDeterministic) {
  TempDir dir;
  ExploreOverrides overrides;
  overrides.steps = kLoopSteps;
  const ExploreConfig config = LoadExploreConfig(SmallApartmentConfig(), overrides);
  const ExploreSummary first = RunExplore(config, Quiet(dir / "a"));
  EXPECT_TRUE(first.complete);
  EXPECT_GE(first.coverage, kMinLoopCoverage);
  EXPECT_GT(first.explorable_m2, 30.0);  // most of the ~60 m^2 flat
  EXPECT_GT(first.tracked_steps, kLoopSteps / 2);
  for (const char* name : {"metrics.json", "coverage.csv", "coverage.png", "topdown.png", "report.html"})
    EXPECT_TRUE(fs::exists(dir / ("a/" + std::string(name)))) << name;
  EXPECT_FALSE(fs::exists(dir / "a/.incomplete"));
  const nlohmann::json metrics = nlohmann::json::parse(ReadFileBytes(dir / "a/metrics.json"));
  EXPECT_TRUE(metrics["complete"].get<bool>());
  EXPECT_EQ(metrics["collisions"].get<int>(), first.collisions);

  // Same config and seed: the same run, byte for byte (timing.json is wall time).
  RunExplore(config, Quiet(dir / "b"));
  fs::remove(dir / "a/timing.json");
  fs::remove(dir / "b/timing.json");
  EXPECT_TRUE(testing::Differences(dir / "a", dir / "b").empty());
}

TEST(ExploreLoopTest, StartInsideAWallIsBadInputAndMarksTheRunIncomplete) {
  TempDir dir;
  // Inside the outer west wall (0.12 m thick) of the flat, half-way up.
  const Box3 bounds =
      LoadSceneFromPath(std::string(SIMSLAM_SOURCE_DIR) + "/configs/scenes/small_apartment.yaml").Bounds();
  const double x = bounds.min.x() + 0.06, y = 0.5 * (bounds.min.y() + bounds.max.y());
  std::string text = ReadFileBytes(SmallApartmentConfig());
  text.replace(text.find("  camera_height: 0.8"), 0,
               "  start: [" + std::to_string(x) + ", " + std::to_string(y) + ", 0]\n");
  const std::string path = testing::WriteConfig(dir, text, "wall.yaml");
  const ExploreConfig config = LoadExploreConfig(path);
  const std::string message = testing::InputErrorOf([&] { RunExplore(config, Quiet(dir / "run")); });
  EXPECT_NE(message.find("robot.start"), std::string::npos) << message;
  EXPECT_NE(message.find("inside"), std::string::npos) << message;
  EXPECT_TRUE(fs::exists(dir / "run/.incomplete"));
  const nlohmann::json metrics = nlohmann::json::parse(ReadFileBytes(dir / "run/metrics.json"));
  EXPECT_FALSE(metrics["complete"].get<bool>());
}

TEST(ExploreConfigTest, BadKeysAndNamesAreLocatedErrors) {
  TempDir dir;
  const std::string base = ReadFileBytes(SmallApartmentConfig());
  const std::string unknown_key = testing::WriteConfig(dir, base + "speed: 3\n", "key.yaml");
  EXPECT_NE(testing::InputErrorOf([&] { LoadExploreConfig(unknown_key); }).find("speed"), std::string::npos);
  ExploreOverrides policy;
  policy.policy = "teleport";
  EXPECT_NE(
      testing::InputErrorOf([&] { LoadExploreConfig(SmallApartmentConfig(), policy); }).find("--policy"),
      std::string::npos);
  // A 1 m robot's spheres do not fit the default 0.1-0.9 m band.
  std::string wide = base;
  wide.replace(wide.find("  radius: 0.18"), std::string("  radius: 0.18").size(), "  radius: 0.5");
  const std::string wide_path = testing::WriteConfig(dir, wide, "wide.yaml");
  EXPECT_NE(testing::InputErrorOf([&] { LoadExploreConfig(wide_path); }).find("height"), std::string::npos);
  EXPECT_EQ(ParseSeedList("100-102,7"), (std::vector<uint64_t>{100, 101, 102, 7}));
  EXPECT_NE(testing::InputErrorOf([] { ParseSeedList("5-x"); }).find("--seeds"), std::string::npos);
}

}  // namespace
}  // namespace simslam
