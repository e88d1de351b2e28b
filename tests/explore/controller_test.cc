// Pure pursuit limits and the discrete action rule.
#include "simslam/explore/controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "simslam/core/rng.h"

namespace simslam {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kTol = 1e-9;

std::vector<Eigen::Vector2d> StraightPath(const Eigen::Vector2d& from, const Eigen::Vector2d& to, int n) {
  std::vector<Eigen::Vector2d> path;
  for (int i = 0; i <= n; ++i) path.push_back(from + (to - from) * (static_cast<double>(i) / n));
  return path;
}

PlanarPose At(double x, double y, double yaw) {
  PlanarPose pose;
  pose.position = Eigen::Vector2d(x, y);
  pose.yaw = yaw;
  return pose;
}

TEST(ToPlanarPose, YawIsTheOpticalAxisOnTheFloor) {
  for (const double yaw : {0.0, 0.5, 2.0, -2.5}) {
    const Eigen::Matrix3d R_world_camera =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_world_cvcamera_looking_x();
    const PlanarPose pose = ToPlanarPose(SE3d(R_world_camera, Eigen::Vector3d(1, 2, 0.8)));
    EXPECT_NEAR(pose.yaw, yaw, kTol);
    EXPECT_NEAR((pose.position - Eigen::Vector2d(1, 2)).norm(), 0.0, kTol);
  }
}

TEST(HeadingError, SignedAndWrapped) {
  EXPECT_NEAR(HeadingError(At(0, 0, 0), Eigen::Vector2d(0, 1)), std::numbers::pi / 2, kTol);
  EXPECT_NEAR(HeadingError(At(0, 0, 0), Eigen::Vector2d(0, -1)), -std::numbers::pi / 2, kTol);
  EXPECT_NEAR(HeadingError(At(0, 0, 3.0), Eigen::Vector2d(1, -0.1)),
              std::remainder(std::atan2(-0.1, 1) - 3.0, 2 * std::numbers::pi), kTol);
  EXPECT_NEAR(HeadingError(At(0, 0, 0), Eigen::Vector2d(-1, 0)), std::numbers::pi, kTol);
}

TEST(LookaheadPoint, WalksAlongThePath) {
  const std::vector<Eigen::Vector2d> path = StraightPath({0, 0}, {2, 0}, 20);
  EXPECT_NEAR((LookaheadPoint(At(0.5, 0.1, 0), path, 0.4) - Eigen::Vector2d(0.9, 0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((LookaheadPoint(At(1.9, 0, 0), path, 0.4) - Eigen::Vector2d(2, 0)).norm(), 0.0, 1e-9);
}

TEST(PurePursuit, StraightAheadIsFullSpeed) {
  ControllerOptions options;
  const VelocityCommand command = PurePursuit(At(0, 0, 0), StraightPath({0, 0}, {3, 0}, 30), options);
  EXPECT_NEAR(command.v_mps, options.max_v_mps, kTol);
  EXPECT_NEAR(command.omega_radps, 0.0, kTol);
}

TEST(PurePursuit, TurnsInPlaceBeyondSixtyDegrees) {
  ControllerOptions options;
  const std::vector<Eigen::Vector2d> path = StraightPath({0, 0}, {0, 3}, 30);  // straight left
  const VelocityCommand left = PurePursuit(At(0, 0, 0), path, options);
  EXPECT_EQ(left.v_mps, 0.0);
  EXPECT_NEAR(left.omega_radps, options.max_omega_radps, kTol);
  const VelocityCommand right = PurePursuit(At(0, 0, std::numbers::pi), path, options);
  EXPECT_EQ(right.v_mps, 0.0);
  EXPECT_LT(right.omega_radps, 0.0);
  // At 50 degrees it drives on an arc to the left.
  const VelocityCommand arc = PurePursuit(At(0, 0, 40 * kDeg), path, options);
  EXPECT_GT(arc.v_mps, 0.0);
  EXPECT_GT(arc.omega_radps, 0.0);
}

TEST(PurePursuit, NeverExceedsTheLimits) {
  ControllerOptions options;
  Rng rng(3);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector2d goal(rng.Uniform(-3, 3), rng.Uniform(-3, 3));
    const PlanarPose pose = At(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-4, 4));
    const VelocityCommand command = PurePursuit(pose, StraightPath(pose.position, goal, 10), options);
    EXPECT_LE(std::abs(command.v_mps), options.max_v_mps + kTol);
    EXPECT_GE(command.v_mps, 0.0);
    EXPECT_LE(std::abs(command.omega_radps), options.max_omega_radps + kTol);
  }
}

TEST(PurePursuit, StopsAtTheGoal) {
  ControllerOptions options;
  const VelocityCommand command = PurePursuit(At(0.9, 0, 0), StraightPath({0, 0}, {1, 0}, 10), options);
  EXPECT_EQ(command.v_mps, 0.0);
  EXPECT_EQ(command.omega_radps, 0.0);
}

TEST(DiscreteRule, TurnsWhileTheErrorExceedsHalfATurnStep) {
  ControllerOptions options;  // 10 degree turns
  EXPECT_EQ(DiscreteTurnOrForward(4.9 * kDeg, options), DiscreteAction::kForward);
  EXPECT_EQ(DiscreteTurnOrForward(-5.0 * kDeg, options), DiscreteAction::kForward);
  EXPECT_EQ(DiscreteTurnOrForward(5.1 * kDeg, options), DiscreteAction::kTurnLeft);
  EXPECT_EQ(DiscreteTurnOrForward(-90 * kDeg, options), DiscreteAction::kTurnRight);
  EXPECT_EQ(DiscreteTurnOrForward(std::numbers::pi, options), DiscreteAction::kTurnLeft);
}

TEST(DiscreteRule, ConvergesWithoutOscillation) {
  // From any heading the rule turns monotonically, ceil((|e| - 5)/10) turns, then goes forward.
  ControllerOptions options;
  const std::vector<Eigen::Vector2d> path = StraightPath({0, 0}, {5, 0}, 50);
  // Half degrees: no start lies on a rounding-sensitive 5 + 10k boundary.
  for (double degrees = -178.5; degrees <= 180.0; degrees += 7.0) {
    PlanarPose pose = At(0, 0, degrees * kDeg);
    int turns = 0;
    DiscreteAction action;
    while ((action = DiscreteStep(pose, path, options)) != DiscreteAction::kForward) {
      ASSERT_NE(action, DiscreteAction::kStop);
      pose.yaw += action == DiscreteAction::kTurnLeft ? options.turn_step_rad : -options.turn_step_rad;
      ASSERT_LE(++turns, 18);
    }
    EXPECT_LE(std::abs(std::remainder(pose.yaw, 2 * std::numbers::pi)), 5 * kDeg + kTol);
    EXPECT_EQ(turns, std::max(0, static_cast<int>(std::ceil((std::abs(degrees) - 5.0) / 10.0 - kTol))))
        << degrees;
  }
}

TEST(DiscreteRule, StopsWithinTheGoalTolerance) {
  ControllerOptions options;
  EXPECT_EQ(DiscreteStep(At(0.8, 0, 0), StraightPath({0, 0}, {1, 0}, 10), options), DiscreteAction::kStop);
  EXPECT_EQ(DiscreteStep(At(0.5, 0, 0), StraightPath({0, 0}, {1, 0}, 10), options), DiscreteAction::kForward);
  EXPECT_EQ(DiscreteStep(At(0, 0, 0), {}, options), DiscreteAction::kStop);
}

TEST(ControllerOptions, InvalidValuesAreNamed) {
  ControllerOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why));
  options.max_v_mps = 0.0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("max_v_mps"), std::string::npos);
}

}  // namespace
}  // namespace simslam
