// Motion blur and rolling shutter over a stub render callback whose output
// is a known function of the pose.
#include <gtest/gtest.h>

#include <cmath>

#include "simslam/core/error.h"
#include "simslam/renderer/sensor.h"

namespace simslam {
namespace {

constexpr int kWidth = 16;
constexpr int kHeight = 12;
constexpr double kValueTolerance = 1e-6;

// rgb_linear = 0.1 + x-translation (plus a per-pixel pattern so rows and
// columns are told apart); depth_z = 2 + x-translation.
Frame StubRender(const SE3d& T_world_camera) {
  const double tx = T_world_camera.translation().x();
  Frame frame;
  frame.rgb_linear = ImageF32(kWidth, kHeight, 3);
  frame.depth_z = ImageF32(kWidth, kHeight, 1);
  frame.instance = ImageU16(kWidth, kHeight, 1, 4);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      for (int k = 0; k < 3; ++k)
        frame.rgb_linear.at(x, y, k) = static_cast<float>(0.1 + tx + 0.001 * (x + y + k));
      frame.depth_z.at(x, y) = static_cast<float>(2.0 + tx);
    }
  }
  frame.rgb = ToneMapToSrgb8(frame.rgb_linear, true);
  frame.rays_traced = 10;
  return frame;
}

SE3d At(double x) { return SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, 0, 0)); }

TEST(SensorShutterTest, MotionBlurOfAStaticPoseIsTheSingleRender) {
  const SE3d T_world_camera = LookAt(Eigen::Vector3d(0.3, 0.2, 1.2), Eigen::Vector3d(2, 1, 1));
  for (int samples : {1, 4, 5}) {
    MotionBlurOptions options;
    options.samples = samples;
    const Frame blurred = RenderMotionBlur(StubRender, T_world_camera, T_world_camera, options);
    const Frame single = StubRender(T_world_camera);
    EXPECT_EQ(blurred.rgb_linear, single.rgb_linear) << samples;
    EXPECT_EQ(blurred.rgb, single.rgb) << samples;
    EXPECT_EQ(blurred.depth_z, single.depth_z) << samples;
    EXPECT_EQ(blurred.instance, single.instance) << samples;
  }
}

TEST(SensorShutterTest, MotionBlurAveragesColourAndKeepsMidExposureGroundTruth) {
  MotionBlurOptions options;
  options.samples = 4;
  const Frame blurred = RenderMotionBlur(StubRender, At(0.0), At(0.4), options);
  // The mean of x over u = 1/8, 3/8, 5/8, 7/8 of [0, 0.4] is 0.2, the mid pose.
  EXPECT_NEAR(blurred.rgb_linear.at(0, 0, 0), 0.1 + 0.2, kValueTolerance);
  EXPECT_NEAR(blurred.depth_z.at(3, 3), 2.0 + 0.2, kValueTolerance);
  EXPECT_EQ(blurred.rays_traced, 50u);  // 4 sub-frames and the mid-exposure GT render
  options.samples = 0;
  EXPECT_THROW(RenderMotionBlur(StubRender, At(0.0), At(0.4), options), InputError);
}

TEST(SensorShutterTest, MotionBlurAlongACurvedPathSamplesThePoseFunction) {
  MotionBlurOptions options;
  options.samples = 4;
  // x(u) = u^2: the straight path between the ends would average 0.5 and
  // render the ground truth at 0.5; the path averages the samples' u^2 and
  // renders the ground truth at x(0.5) = 0.25.
  const Frame blurred = RenderMotionBlur(
      StubRender, [](double u) { return At(u * u); }, options);
  double mean_x = 0.0;
  for (int i = 0; i < 4; ++i) mean_x += std::pow((i + 0.5) / 4.0, 2) / 4.0;
  EXPECT_NEAR(blurred.rgb_linear.at(0, 0, 0), 0.1 + mean_x, kValueTolerance);
  EXPECT_NEAR(blurred.depth_z.at(3, 3), 2.0 + 0.25, kValueTolerance);
}

TEST(SensorShutterTest, RollingShutterOverRenderAtTakesEachRowFromItsReadoutTime) {
  RollingShutterOptions options;
  options.time_samples = 3;  // u = 0, 1/2, 1
  const Frame frame = RenderRollingShutter([](double u) { return StubRender(At(10.0 * u)); }, options);
  EXPECT_NEAR(frame.depth_z.at(0, 0), 2.0, kValueTolerance);
  EXPECT_NEAR(frame.depth_z.at(0, kHeight / 2), 2.0 + 5.0, kValueTolerance);
  EXPECT_NEAR(frame.depth_z.at(0, kHeight - 1), 2.0 + 10.0, kValueTolerance);
}

TEST(SensorShutterTest, RollingShutterRowsComeFromTheNearestReadoutTime) {
  RollingShutterOptions options;
  options.time_samples = 4;  // u = 0, 1/3, 2/3, 1
  const double motion = 0.3;
  const Frame frame = RenderRollingShutter(StubRender, At(0.0), At(motion), options);
  for (int y = 0; y < kHeight; ++y) {
    const double u = static_cast<double>(y) / (kHeight - 1);
    const double k = std::round(u * 3.0);
    EXPECT_NEAR(frame.depth_z.at(5, y), 2.0 + motion * k / 3.0, kValueTolerance) << "row " << y;
    EXPECT_NEAR(frame.rgb_linear.at(5, y, 0), 0.1 + motion * k / 3.0 + 0.001 * (5 + y), kValueTolerance);
  }
  EXPECT_EQ(frame.rays_traced, 40u);
}

}  // namespace
}  // namespace simslam
