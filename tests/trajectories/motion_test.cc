// Motion models: differential-drive limits by finite differences, shake
// bounds and determinism, orientation helper conventions.
#include "simslam/trajectories/motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace simslam {
namespace {

constexpr double kRotationTol = 1e-12;
// Chord speeds between frames differ from the mean speed by v (w dt)^2 / 24;
// over a frame interval that is well below this.
constexpr double kFiniteDifferenceTol = 1e-2;
constexpr double kLimitTol = 1e-9;  // averages of bounded quantities obey the bound exactly

double Wrap(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

TEST(CameraRotationTest, YawZeroLooksAlongX) {
  const Eigen::Matrix3d R = CameraRotationFromYawPitchRoll(0.0, 0.0, 0.0).toRotationMatrix();
  EXPECT_LT((R.col(2) - Eigen::Vector3d::UnitX()).norm(), kRotationTol);  // optical axis
  EXPECT_LT((R.col(0) + Eigen::Vector3d::UnitY()).norm(), kRotationTol);  // right = -y (y is left)
  EXPECT_LT((R.col(1) + Eigen::Vector3d::UnitZ()).norm(), kRotationTol);  // image down = world down
  const Eigen::Matrix3d up =
      CameraRotationFromYawPitchRoll(0.5 * std::numbers::pi, 0.3, 0.0).toRotationMatrix();
  EXPECT_GT(up.col(2).z(), 0.0);                  // positive pitch looks up
  EXPECT_NEAR(up.col(0).z(), 0.0, kRotationTol);  // and keeps the horizon level
  const Eigen::Matrix3d rolled = CameraRotationFromYawPitchRoll(0.0, 0.0, 0.2).toRotationMatrix();
  EXPECT_LT(rolled.col(0).z(), 0.0);  // positive roll drops the right side
}

TEST(DiffDriveTest, SpeedAccelerationAndTurnLimitsHold) {
  const CatmullRomPath path(
      {{0.0, 0.0, 0.5}, {3.0, 0.0, 0.5}, {3.0, 2.0, 0.5}, {0.5, 2.5, 0.5}, {0.0, 0.5, 0.5}});
  DiffDriveOptions options;
  options.max_speed = 0.6;
  options.max_acceleration = 0.4;
  options.max_angular_speed = 0.8;
  options.max_angular_acceleration = 1.5;
  constexpr double kRate = 30.0, kDt = 1.0 / kRate;
  const DiffDriveResult result = SimulateDiffDrive(path, options, kRate);
  ASSERT_TRUE(result.reached_goal);
  const std::vector<PlanarState>& s = result.states;
  ASSERT_GT(s.size(), 3u);
  EXPECT_LT((s.back().position - Eigen::Vector2d(0.0, 0.5)).norm(), 2.0 * options.goal_tolerance);
  EXPECT_LT(result.max_tracking_error_m, 0.15);  // pure pursuit keeps near the path
  double peak_speed = 0.0;
  for (size_t i = 0; i + 2 < s.size(); ++i) {
    const double v0 = (s[i + 1].position - s[i].position).norm() / kDt;
    const double v1 = (s[i + 2].position - s[i + 1].position).norm() / kDt;
    const double w0 = Wrap(s[i + 1].yaw - s[i].yaw) / kDt, w1 = Wrap(s[i + 2].yaw - s[i + 1].yaw) / kDt;
    peak_speed = std::max(peak_speed, v0);
    EXPECT_LE(v0, options.max_speed + kLimitTol) << "frame " << i;
    EXPECT_LE(std::abs(v1 - v0) / kDt, options.max_acceleration + kFiniteDifferenceTol) << "frame " << i;
    EXPECT_LE(std::abs(w0), options.max_angular_speed + kLimitTol) << "frame " << i;
    EXPECT_LE(std::abs(w1 - w0) / kDt, options.max_angular_acceleration + kFiniteDifferenceTol)
        << "frame " << i;
  }
  EXPECT_GT(peak_speed, 0.9 * options.max_speed);  // the straight 3 m reaches cruise speed
}

TEST(WobbleTest, StaysWithinAmplitude) {
  constexpr double kAmplitude = 0.02;
  const Wobble wobble(kAmplitude, 1.5, 7);
  double peak = 0.0;
  for (double t = 0.0; t < 20.0; t += 0.01) {
    EXPECT_LE(std::abs(wobble.Pitch(t)), kAmplitude);
    EXPECT_LE(std::abs(wobble.Roll(t)), kAmplitude);
    peak = std::max(peak, std::abs(wobble.Pitch(t)));
  }
  EXPECT_GT(peak, 0.99 * kAmplitude);  // a single sinusoid reaches its amplitude
}

TEST(HandShakeTest, AmplitudeAndBandLimitHold) {
  ShakeOptions options;
  options.translation_amplitude = 0.004;
  options.rotation_amplitude = 0.01;
  options.cutoff_hz = 2.0;
  const HandShake shake(options, 42);
  constexpr double kDt = 1e-3;
  Eigen::Matrix<double, 6, 1> peak = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> previous = shake.Channels(0.0);
  for (double t = kDt; t < 60.0; t += kDt) {
    const Eigen::Matrix<double, 6, 1> c = shake.Channels(t);
    for (int axis = 0; axis < 6; ++axis) {
      const double amplitude = axis < 3 ? options.translation_amplitude : options.rotation_amplitude;
      EXPECT_LE(std::abs(c[axis]), amplitude + kLimitTol);
      // Bernstein: a sum of sinusoids below f_c has |x'| <= 2 pi f_c max|x|.
      EXPECT_LE(std::abs(c[axis] - previous[axis]) / kDt,
                2.0 * std::numbers::pi * options.cutoff_hz * amplitude + kLimitTol);
      peak[axis] = std::max(peak[axis], std::abs(c[axis]) / amplitude);
    }
    previous = c;
  }
  EXPECT_GT(peak.minCoeff(), 0.4);  // it does shake, on every axis
}

TEST(HandShakeTest, SameSeedSameShakeOtherSeedOther) {
  const HandShake a(ShakeOptions{}, 3), b(ShakeOptions{}, 3), c(ShakeOptions{}, 4);
  for (double t = 0.0; t < 5.0; t += 0.1) {
    EXPECT_EQ(a.Channels(t), b.Channels(t));
    EXPECT_NE(a.Channels(t), c.Channels(t));
  }
}

}  // namespace
}  // namespace simslam
