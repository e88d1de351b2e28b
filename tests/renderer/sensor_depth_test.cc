// Depth sensor models on synthetic depth images (no renderer): noise
// statistics against the published formulas, quantisation, range limits,
// holes, grazing dropout and seeded reproducibility.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "simslam/core/error.h"
#include "simslam/renderer/sensor.h"

namespace simslam {
namespace {

// 76800 samples estimate a std to ~0.3 %; the bound leaves room for that
// and for the few pixels lost to rounding of shifted lookups.
constexpr double kStdRelTolerance = 0.10;
// Binomial std of a dropout fraction over 76800 pixels is <= 0.002.
constexpr double kFractionTolerance = 0.01;
// Float depth turned back into disparity: a few ulps of ~350 steps.
constexpr double kQuantisationTolerance = 1e-3;

CameraModel TestCamera() {
  CameraModel camera;
  camera.width = 320;
  camera.height = 240;
  camera.fx = camera.fy = 300.0;
  camera.cx = 159.5;
  camera.cy = 119.5;
  return camera;
}

Frame FlatFrame(const CameraModel& camera, float depth_z) {
  Frame frame;
  frame.depth_z = ImageF32(camera.width, camera.height, 1, depth_z);
  return frame;
}

SensorModelOptions Kinect() {
  SensorModelOptions options;
  options.model = "kinect_v1";
  options.seed = 42;
  return options;
}

double StdDev(const ImageF32& image, double truth) {
  double sum2 = 0.0;
  int n = 0;
  for (float v : image.data) {
    if (v <= 0.0f) continue;
    sum2 += (v - truth) * (v - truth);
    ++n;
  }
  return std::sqrt(sum2 / n);
}

TEST(SensorDepthTest, KinectAxialStdMatchesNguyenFormula) {
  const CameraModel camera = TestCamera();
  const RayTable rays = RayTable::Build(camera);
  for (double z : {1.0, 2.0, 3.0}) {
    // No normals: incidence 0, so sigma_z = 0.0012 + 0.0019 (z - 0.4)^2.
    const ImageF32 noisy =
        ApplyDepthSensorModel(Kinect(), FlatFrame(camera, static_cast<float>(z)), rays, SE3d(), 0);
    const double expected = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
    EXPECT_NEAR(StdDev(noisy, z), expected, kStdRelTolerance * expected) << "z = " << z;
  }
}

TEST(SensorDepthTest, NoiseIsReproducibleAndIndependentOfThreadCount) {
  const CameraModel camera = TestCamera();
  const RayTable rays = RayTable::Build(camera);
  const Frame frame = FlatFrame(camera, 2.0f);
  for (const char* model : {"kinect_v1", "icl_nuim"}) {
    SensorModelOptions options = Kinect();
    options.model = model;
    const ImageF32 first = ApplyDepthSensorModel(options, frame, rays, SE3d(), 7);
    ImageF32 single_thread;
    {
      tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
      single_thread = ApplyDepthSensorModel(options, frame, rays, SE3d(), 7);
    }
    EXPECT_EQ(first, single_thread) << model;
    EXPECT_NE(first, ApplyDepthSensorModel(options, frame, rays, SE3d(), 8)) << model << ": other frame";
    options.seed = 43;
    EXPECT_NE(first, ApplyDepthSensorModel(options, frame, rays, SE3d(), 7)) << model << ": other seed";
  }
}

TEST(SensorDepthTest, IclNuimOutputSitsOnDisparitySteps) {
  const CameraModel camera = TestCamera();
  const RayTable rays = RayTable::Build(camera);
  SensorModelOptions options = Kinect();
  options.model = "icl_nuim";
  // A ramp so the bilinear shifts see varying depth.
  Frame frame = FlatFrame(camera, 1.0f);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) frame.depth_z.at(x, y) = 1.0f + 0.01f * x;
  }
  const ImageF32 noisy = ApplyDepthSensorModel(options, frame, rays, SE3d(), 0);
  int checked = 0;
  for (float z : noisy.data) {
    if (z <= 0.0f) continue;
    const double steps = options.focal_baseline / z / options.disparity_step;
    ASSERT_NEAR(steps, std::round(steps), kQuantisationTolerance) << z;
    ++checked;
  }
  EXPECT_GT(checked, camera.width * camera.height / 2);
  // At 1 m one step is z^2 step / (f b) = 2.8 mm, as ICL-NUIM's 35130 / z[cm].
  const double step_at_1m =
      options.focal_baseline / (options.focal_baseline / 1.0 - options.disparity_step) - 1.0;
  EXPECT_NEAR(step_at_1m, 35130.0 / (35130.0 / 100.0 - 1.0) / 100.0 - 1.0, 1e-5);
}

TEST(SensorDepthTest, DepthsOutsideTheRangeReadZero) {
  const CameraModel camera = TestCamera();
  const RayTable rays = RayTable::Build(camera);
  SensorModelOptions options = Kinect();
  // Noise-free Kinect so only the limits act.
  options.axial_base = options.axial_quadratic = options.axial_angle_coeff = 0.0;
  options.lateral_base = options.lateral_angle_coeff = 0.0;
  options.edge_hole_radius = 0;
  for (const auto& [truth, expected] : {std::pair{0.3f, 0.0f}, {0.5f, 0.5f}, {7.9f, 7.9f}, {8.5f, 0.0f}}) {
    const ImageF32 out = ApplyDepthSensorModel(options, FlatFrame(camera, truth), rays, SE3d(), 0);
    EXPECT_EQ(out.at(100, 100), expected) << "truth " << truth;
  }
}

TEST(SensorDepthTest, HolesOpenAtDepthDiscontinuities) {
  const CameraModel camera = TestCamera();
  const RayTable rays = RayTable::Build(camera);
  SensorModelOptions options = Kinect();
  options.edge_hole_radius = 2;
  Frame frame = FlatFrame(camera, 3.0f);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < 160; ++x) frame.depth_z.at(x, y) = 1.5f;  // a step edge between x = 159 and 160
  }
  const ImageF32 out = ApplyDepthSensorModel(options, frame, rays, SE3d(), 0);
  for (int x = 158; x <= 161; ++x) EXPECT_EQ(out.at(x, 100), 0.0f) << x;
  EXPECT_GT(out.at(150, 100), 0.0f);
  EXPECT_GT(out.at(170, 100), 0.0f);
}

TEST(SensorDepthTest, DropoutRisesWithIncidenceAngle) {
  const CameraModel camera = TestCamera();
  const RayTable rays = RayTable::Build(camera);
  const SensorModelOptions options = Kinect();
  auto dropped_fraction = [&](double theta) {
    // Normals at exactly `theta` from each pixel's ray (identity pose: the
    // world frame is the camera frame).
    Frame frame = FlatFrame(camera, 2.0f);
    frame.normal = ImageF32(camera.width, camera.height, 3);
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const Eigen::Vector3f ray = rays.at(x, y);
        const Eigen::Vector3f axis = ray.cross(Eigen::Vector3f::UnitX()).normalized();
        const Eigen::Vector3f n = Eigen::AngleAxisf(static_cast<float>(theta), axis) * -ray;
        for (int k = 0; k < 3; ++k) frame.normal.at(x, y, k) = n[k];
      }
    }
    const ImageF32 out = ApplyDepthSensorModel(options, frame, rays, SE3d(), 0);
    int dropped = 0;
    for (float v : out.data) dropped += v == 0.0f;
    return static_cast<double>(dropped) / static_cast<double>(out.data.size());
  };
  const double deg = std::numbers::pi / 180.0;
  EXPECT_EQ(dropped_fraction(60 * deg), 0.0);
  double previous = 0.0;
  for (double angle : {74.0, 78.0, 82.0}) {
    const double s = (angle * deg - options.dropout_start_angle) /
                     (options.dropout_full_angle - options.dropout_start_angle);
    const double fraction = dropped_fraction(angle * deg);
    EXPECT_NEAR(fraction, s * s, kFractionTolerance) << angle << " deg";
    EXPECT_GT(fraction, previous);
    previous = fraction;
  }
  EXPECT_EQ(dropped_fraction(87 * deg), 1.0);
}

TEST(SensorDepthTest, NoneModelPassesDepthThrough) {
  const CameraModel camera = TestCamera();
  const Frame frame = FlatFrame(camera, 2.5f);
  EXPECT_EQ(ApplyDepthSensorModel(SensorModelOptions{}, frame, RayTable::Build(camera), SE3d(), 0),
            frame.depth_z);
}

TEST(SensorDepthTest, OptionsAreValidatedAndDescribed) {
  SensorModelOptions options = Kinect();
  std::string why;
  EXPECT_TRUE(options.IsValid(&why)) << why;
  options.model = "kinect_v2";
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_EQ(why, "model: 'kinect_v2' is not none, kinect_v1 or icl_nuim");
  EXPECT_THROW(ParseDepthNoiseModel("kinect_v2"), InputError);
  options = Kinect();
  options.min_depth = 9.0;
  EXPECT_FALSE(options.IsValid(&why));

  EXPECT_EQ(SensorModelOptions{}.Describe(),
            (std::vector<std::pair<std::string, std::string>>{{"model", "none"}}));
  const auto described = Kinect().Describe();
  ASSERT_GE(described.size(), 3u);
  EXPECT_EQ(described[0], (std::pair<std::string, std::string>{"model", "kinect_v1"}));
  EXPECT_EQ(described[1], (std::pair<std::string, std::string>{"min_depth", "0.4"}));
  EXPECT_EQ(described[3], (std::pair<std::string, std::string>{"axial_base", "0.0012"}));
  EXPECT_EQ(described.back(), (std::pair<std::string, std::string>{"seed", "42"}));
}

}  // namespace
}  // namespace simslam
