// Scripted trajectories end to end: YAML parsing, orientation modes, motion
// models, the wall error naming its segment, TUM files, determinism.
#include "simslam/trajectories/trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "box_scenes.h"
#include "simslam/core/error.h"

namespace simslam {
namespace {

using ::testing::HasSubstr;
using ::testing::MatchesRegex;
using ::testing::StartsWith;

constexpr double kAngleTol = 1e-6;     // rad
constexpr double kPositionTol = 1e-9;  // m
constexpr double kDeg = std::numbers::pi / 180.0;

TrajectoryOptions Parse(const std::string& yaml) {
  return ParseTrajectoryOptions(ConfigNode::LoadString(yaml, "configs/x.yaml")["trajectory"]);
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

Eigen::Vector3d OpticalAxis(const StampedPose& pose) { return pose.T_world_camera.rotation().col(2); }

TEST(TrajectoryConfigTest, DefaultsAndTimestamps) {
  const TrajectoryOptions options = Parse(R"(
trajectory:
  type: waypoints
  waypoints: [[0.5, 1.5, 1.2], [3.5, 1.5, 1.2]]
)");
  EXPECT_EQ(options.rate_hz, 30.0);
  EXPECT_EQ(options.clearance, 0.3);
  ASSERT_EQ(options.waypoint_locations.size(), 2u);
  EXPECT_EQ(options.waypoint_locations[1], "configs/x.yaml:4");
  TrajectorySummary summary;
  const std::vector<StampedPose> poses = GenerateTrajectory(options, testing::BoxRoom(), &summary);
  ASSERT_GE(poses.size(), 2u);
  EXPECT_EQ(poses[0].t_ns, 1'000'000'000);   // start_time 1.0 s
  EXPECT_EQ(poses[30].t_ns, 2'000'000'000);  // 30 Hz
  // 3 m at 0.5 m/s with 0.5 m/s^2 ramps: 1 s up, 1 s down, 5 s cruise.
  constexpr double kDurationTol = 1.0 / 30.0;
  EXPECT_NEAR(summary.duration_s, 7.0, kDurationTol);
  EXPECT_NEAR(summary.length_m, 3.0, 1e-6);
  EXPECT_EQ(summary.frames, static_cast<int>(poses.size()));
  EXPECT_NEAR(summary.min_clearance_m, 0.5, 1e-5);  // the path ends 0.5 m from the east and west walls
  constexpr double kArcLengthSpeedTol = 1e-4;       // arc-length table accuracy, relative
  EXPECT_LE(summary.max_speed, 0.5 * (1.0 + kArcLengthSpeedTol));
}

TEST(TrajectoryConfigTest, UnknownKeysAndBadValuesNameTheirLine) {
  EXPECT_THAT(ErrorOf([] { Parse("trajectory:\n  type: waypoints\n  waypoint: [[0, 0, 1], [1, 0, 1]]\n"); }),
              StartsWith("configs/x.yaml:3: trajectory.waypoint: unknown key (did you mean 'waypoints'?)"));
  EXPECT_THAT(ErrorOf([] { Parse("trajectory:\n  type: spiral\n"); }),
              StartsWith("configs/x.yaml:2: trajectory.type: unknown trajectory type 'spiral'"));
  EXPECT_THAT(ErrorOf([] {
                Parse("trajectory:\n  type: waypoints\n  waypoints: [[0, 0, 1], [1, 0, 1]]\n  rate_hz: -3\n");
              }),
              StartsWith("configs/x.yaml:4: trajectory.rate_hz: -3 is outside (0, 1000] Hz"));
  EXPECT_THAT(ErrorOf([] {
                Parse(
                    "trajectory:\n  type: waypoints\n  waypoints: [[0, 0, 1], [1, 0, 1]]\n  motion:\n"
                    "    model: robot\n    shake_cutoff: 3\n");
              }),
              StartsWith("configs/x.yaml:6: trajectory.motion.shake_cutoff: unknown key"));
  EXPECT_THAT(ErrorOf([] { Parse("trajectory:\n  type: tour\n  waypoints: [[0, 0, 1], [1, 0, 1]]\n"); }),
              StartsWith("configs/x.yaml:3: trajectory.waypoints: only allowed with type: waypoints"));
  EXPECT_THAT(ErrorOf([] {
                Parse("trajectory:\n  type: waypoints\n  waypoints: [[0, 0, 1], [1, 0, 1], [1, 0, 1]]\n");
              }),
              HasSubstr("trajectory: waypoints[2]: same point as waypoints[1]"));
}

// Regression (issue 16): rate_hz: 1e5 ran for minutes even with --frames 2,
// a waypoint at 1e20 m aborted in an Embree assertion.
TEST(TrajectoryConfigTest, UpperBoundsAreOneLineErrors) {
  const std::string head = "trajectory:\n  type: waypoints\n  waypoints: [[0, 0, 1], [1, 0, 1]]\n";
  EXPECT_EQ(ErrorOf([&] { Parse(head + "  rate_hz: 1e5\n"); }),
            "configs/x.yaml:4: trajectory.rate_hz: 100000 is outside (0, 1000] Hz");
  EXPECT_EQ(ErrorOf([&] { Parse(head + "  max_speed: 1e9\n"); }),
            "configs/x.yaml:4: trajectory.max_speed: 1000000000 is outside (0, 100] m/s");
  EXPECT_EQ(
      ErrorOf([&] { Parse("trajectory:\n  type: waypoints\n  waypoints: [[0, 0, 1], [1e20, 0, 1]]\n"); }),
      "configs/x.yaml:3: trajectory.waypoints[1]: coordinates must be finite and in [-1e+05, 1e+05] m");
  EXPECT_EQ(ErrorOf([&] { Parse(head + "  motion: {model: handheld, shake_components: 1e6}\n"); }),
            "configs/x.yaml:4: trajectory.motion.shake_components: 1000000 is outside [1, 64]");
  EXPECT_EQ(ErrorOf([&] { Parse(head + "  start_time: 1e10\n"); }),
            "configs/x.yaml:4: trajectory.start_time: 1e+10 is outside [0, 4000000000] s");
}

TEST(TrajectoryTest, PathThroughAWallNamesTheSegment) {
  // Waypoints 2 -> 3 cross the divider between the rooms away from the door.
  const std::string yaml = R"(trajectory:
  type: waypoints
  waypoints:
    - [1.0, 1.5, 1.2]
    - [2.0, 1.5, 1.2]
    - [3.0, 0.6, 1.2]
    - [5.0, 0.6, 1.2]
)";
  const TrajectoryOptions options = Parse(yaml);
  const std::string error = ErrorOf([&] { GenerateTrajectory(options, testing::TwoRooms()); });
  // Through the 0.1 m divider at x in [4, 4.1]: the closest sample is inside
  // it or within the sweep's 1 cm minimum step of it.
  EXPECT_THAT(error, MatchesRegex("configs/x\\.yaml:6: trajectory\\.waypoints\\[2\\]->\\[3\\]: path passes "
                                  "0\\.0[01] m from the scene mesh \\(clearance 0\\.30 m\\) at "
                                  "\\(4\\.[01][0-9], 0\\.[0-9]+, 1\\.20\\)"));
}

TEST(TrajectoryTest, PathThroughTheDoorIsClear) {
  TrajectoryOptions options;
  options.waypoints = {{2.0, 1.5, 1.2}, {4.05, 1.5, 1.2}, {6.0, 1.8, 1.2}};
  options.clearance = 0.3;  // the door leaves 0.5 m either side of its centre line
  TrajectorySummary summary;
  GenerateTrajectory(options, testing::TwoRooms(), &summary);
  EXPECT_GE(summary.min_clearance_m, options.clearance);
}

TEST(TrajectoryTest, KeyedRotationsSlerpAlongTheSegment) {
  const TrajectoryOptions options = Parse(R"(
trajectory:
  type: waypoints
  waypoints: [[0.5, 1.5, 1.2], [3.5, 1.5, 1.2]]
  rotations: [[0, 0, 0], [90, 20, 10]]
)");
  const Eigen::Quaterniond q0 = CameraRotationFromYawPitchRoll(0.0, 0.0, 0.0);
  const Eigen::Quaterniond q1 = CameraRotationFromYawPitchRoll(90 * kDeg, 20 * kDeg, 10 * kDeg);
  const std::vector<StampedPose> poses = GenerateTrajectory(options, testing::BoxRoom());
  EXPECT_LT(AngleBetween(poses.front().T_world_camera.quaternion(), q0), kAngleTol);
  EXPECT_LT(AngleBetween(poses.back().T_world_camera.quaternion(), q1), kAngleTol);
  for (const StampedPose& pose : poses) {
    // A straight path: the segment fraction is the distance covered over 3 m.
    const double fraction = (pose.T_world_camera.translation().x() - 0.5) / 3.0;
    EXPECT_LT(AngleBetween(pose.T_world_camera.quaternion(), Slerp(q0, q1, fraction)), kAngleTol);
  }
}

TEST(TrajectoryTest, LookAheadFacesTheDirectionOfTravel) {
  // A circle of radius 1 (24 waypoints): looking 0.5 m of arc ahead lags the
  // tangent by half the subtended angle, 0.25 rad, with a level horizon.
  constexpr double kRadius = 1.0, kLookAhead = 0.5, kLagTol = 0.01;
  TrajectoryOptions options;
  for (int k = 0; k <= 24; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 24;
    options.waypoints.push_back({2.0 + kRadius * std::cos(a), 1.5 + kRadius * std::sin(a), 1.2});
  }
  options.look_ahead = kLookAhead;
  const std::vector<StampedPose> poses = GenerateTrajectory(options, testing::BoxRoom());
  // In the last look_ahead the target runs on along the end tangent instead.
  const double circumference = 2.0 * std::numbers::pi * kRadius;
  double travelled = 0.0;
  for (size_t i = 1; i + 1 < poses.size(); ++i) {
    travelled += (poses[i].T_world_camera.translation() - poses[i - 1].T_world_camera.translation()).norm();
    if (travelled > circumference - kLookAhead) break;
    const Eigen::Vector3d travel =
        poses[i + 1].T_world_camera.translation() - poses[i - 1].T_world_camera.translation();
    const Eigen::Vector3d axis = OpticalAxis(poses[i]);
    EXPECT_NEAR(axis.z(), 0.0, kAngleTol);
    EXPECT_NEAR(poses[i].T_world_camera.rotation().col(0).z(), 0.0, kAngleTol);  // level horizon
    const double angle = std::acos(std::clamp(axis.dot(travel.normalized()), -1.0, 1.0));
    EXPECT_NEAR(angle, kLookAhead / (2.0 * kRadius), kLagTol) << "frame " << i;
  }
}

TEST(TrajectoryTest, LookAtKeepsTheTargetOnTheOpticalAxis) {
  TrajectoryOptions options;
  options.waypoints = {{0.5, 0.5, 1.2}, {3.5, 0.5, 1.5}};
  options.orientation = OrientationMode::kLookAt;
  options.look_at = {{2.0, 2.5, 0.5}};
  for (const StampedPose& pose : GenerateTrajectory(options, testing::BoxRoom())) {
    const Eigen::Vector3d to_target = (options.look_at[0] - pose.T_world_camera.translation()).normalized();
    EXPECT_LT((OpticalAxis(pose) - to_target).norm(), kAngleTol);
  }
}

TEST(TrajectoryTest, RobotDrivesLevelAtCameraHeightWithinLimits) {
  TrajectoryOptions options = Parse(R"(
trajectory:
  type: waypoints
  waypoints: [[0.8, 0.8, 2.0], [3.2, 0.8, 2.0], [3.2, 2.2, 2.0], [0.8, 2.2, 2.0]]
  camera_height: 0.6
  max_speed: 0.4
  motion: {model: robot, max_angular_speed: 45, max_angular_acceleration: 90}
)");
  TrajectorySummary summary;
  const std::vector<StampedPose> poses = GenerateTrajectory(options, testing::BoxRoom(), &summary);
  for (const StampedPose& pose : poses) {
    EXPECT_NEAR(pose.T_world_camera.translation().z(), 0.6, 1e-5);  // floor at 0 below the first waypoint
    EXPECT_NEAR(OpticalAxis(pose).z(), 0.0, kAngleTol);             // no wobble asked for
  }
  constexpr double kFiniteDifferenceTol = 1e-2;
  EXPECT_LE(summary.max_speed, 0.4 + 1e-9);
  EXPECT_LE(summary.max_acceleration, 0.5 + kFiniteDifferenceTol);
  EXPECT_LE(summary.max_angular_speed, 45 * kDeg + 1e-9);
  EXPECT_LT((poses.back().T_world_camera.translation() - Eigen::Vector3d(0.8, 2.2, 0.6)).norm(), 0.04);
}

TEST(TrajectoryTest, HandheldShakeIsBoundedAndSeeded) {
  TrajectoryOptions free_options;
  free_options.waypoints = {{0.6, 0.6, 1.2}, {3.4, 1.0, 1.4}, {2.0, 2.4, 1.0}};
  TrajectoryOptions handheld = free_options;
  handheld.motion = MotionModel::kHandheld;
  handheld.seed = 9;
  const Scene scene = testing::BoxRoom();
  const std::vector<StampedPose> base = GenerateTrajectory(free_options, scene);
  const std::vector<StampedPose> shaken = GenerateTrajectory(handheld, scene);
  const std::vector<StampedPose> again = GenerateTrajectory(handheld, scene);
  handheld.seed = 10;
  const std::vector<StampedPose> other = GenerateTrajectory(handheld, scene);
  ASSERT_EQ(base.size(), shaken.size());
  double peak_offset = 0.0;
  bool differs = false;
  for (size_t i = 0; i < base.size(); ++i) {
    const SE3d T_base_shaken = base[i].T_world_camera.Inverse() * shaken[i].T_world_camera;
    EXPECT_LE(T_base_shaken.translation().cwiseAbs().maxCoeff(), handheld.shake.translation_amplitude + 1e-9);
    EXPECT_LE(RotationAngle(T_base_shaken.rotation()),
              std::sqrt(3.0) * handheld.shake.rotation_amplitude + 1e-9);
    peak_offset = std::max(peak_offset, T_base_shaken.translation().cwiseAbs().maxCoeff());
    EXPECT_EQ(shaken[i].T_world_camera.Matrix(), again[i].T_world_camera.Matrix());  // bit for bit
    differs = differs || shaken[i].T_world_camera.Matrix() != other[i].T_world_camera.Matrix();
  }
  EXPECT_GT(peak_offset, 0.3 * handheld.shake.translation_amplitude);
  EXPECT_TRUE(differs);
}

TEST(TrajectoryTest, TumFileLoadsRelativeToTheYaml) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "simslam_trajectory_tum_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream tum(dir / "poses.txt");
    tum << "# t tx ty tz qx qy qz qw\n1.5 1 1.5 1.2 0 0 0 1\n1.6 1.1 1.5 1.2 0 0 0.0499792 0.9987503\n";
    std::ofstream yaml(dir / "trajectory.yaml");
    yaml << "trajectory:\n  type: tum\n  path: poses.txt\n";
  }
  const std::string yaml_path = (dir / "trajectory.yaml").string();
  const TrajectoryOptions options = ParseTrajectoryOptions(ConfigNode::LoadFile(yaml_path)["trajectory"]);
  EXPECT_EQ(options.tum_path, (dir / "poses.txt").string());
  const std::vector<StampedPose> poses = GenerateTrajectory(options, testing::BoxRoom());
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].t_ns, 1'500'000'000);
  EXPECT_EQ(poses[1].t_ns, 1'600'000'000);
  EXPECT_LT((poses[1].T_world_camera.translation() - Eigen::Vector3d(1.1, 1.5, 1.2)).norm(), kPositionTol);
  // The same file in a scene where pose 1 is 0.1 m from a pillar.
  Scene scene = testing::BoxRoom();
  testing::AddBox(&scene, {1.2f, 1.0f, 0.0f}, {1.5f, 2.0f, 2.5f}, "pillar");
  EXPECT_THAT(
      ErrorOf([&] { GenerateTrajectory(options, scene); }),
      HasSubstr(
          "trajectory.path: pose 0 (t = 1.500 s) passes 0.10 m from the scene mesh (clearance 0.30 m)"));
  std::filesystem::remove_all(dir);
}

// Three samples 0.1 s apart along +x, the last two turned about z by 0.2 rad.
std::vector<StampedPose> ThreeSamples() {
  const auto pose = [](int64_t t_ns, double x, double yaw) {
    return StampedPose{t_ns, SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
                                  Eigen::Vector3d(x, 0.0, 1.0))};
  };
  return {pose(1'000'000'000, 0.0, 0.0), pose(1'100'000'000, 0.1, 0.0), pose(1'200'000'000, 0.3, 0.2)};
}

TEST(TrajectoryPoseAtTest, SamplesAreExactAndBetweenThemItInterpolates) {
  const std::vector<StampedPose> poses = ThreeSamples();
  for (const StampedPose& p : poses) {
    EXPECT_EQ(TrajectoryPoseAt(poses, p.t_ns).Matrix(), p.T_world_camera.Matrix());
  }
  const SE3d quarter = TrajectoryPoseAt(poses, 1'125'000'000);  // u = 1/4 of the second segment
  EXPECT_NEAR(quarter.translation().x(), 0.15, kPositionTol);
  EXPECT_NEAR(RotationAngle(quarter.rotation()), 0.05, kAngleTol);
}

TEST(TrajectoryPoseAtTest, BeyondTheEndsTheEndSegmentsContinueAtConstantVelocity) {
  const std::vector<StampedPose> poses = ThreeSamples();
  const SE3d before = TrajectoryPoseAt(poses, 950'000'000);  // u = -1/2 of the first segment
  EXPECT_NEAR(before.translation().x(), -0.05, kPositionTol);
  EXPECT_NEAR(RotationAngle(before.rotation()), 0.0, kAngleTol);
  const SE3d after = TrajectoryPoseAt(poses, 1'250'000'000);  // u = 3/2 of the last segment
  EXPECT_NEAR(after.translation().x(), 0.4, kPositionTol);
  EXPECT_NEAR(RotationAngle(after.rotation()), 0.3, kAngleTol);
  EXPECT_EQ(TrajectoryPoseAt({poses[1]}, 0).Matrix(), poses[1].T_world_camera.Matrix());
}

}  // namespace
}  // namespace simslam
