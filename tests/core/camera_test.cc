// Known-answer and round-trip tests for the camera model: projection,
// distortion, unprojection, validation and ray tables.
#include "simslam/core/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

namespace simslam {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kPinholeRoundTripTolPx = 1e-9;
// The contract for distorted models; Newton reaches ~1e-13 px in practice.
constexpr double kDistortedRoundTripTolPx = 1e-6;
constexpr double kUndistortTol = 1e-12;
// Hand-computed answers carry ~1e-13 px of decimal round-off.
constexpr double kKnownPixelTolPx = 1e-9;
constexpr double kDirectionTol = 1e-12;
// A pixel's z = 1 ray times depth_z, in metres at a few metres' depth.
constexpr double kPointFromDepthTol = 1e-12;
// The ray table stores float32: one float ulp near 1 is 6e-8.
constexpr float kFloatDirectionTol = 1e-6f;

CameraModel Pinhole() { return CameraModel{}; }  // TUM fr1 Kinect defaults

CameraModel RadTan() {
  CameraModel camera;
  camera.fx = 500.0;
  camera.fy = 505.0;
  camera.cx = 320.0;
  camera.cy = 240.0;
  camera.distortion = DistortionModel::kRadTan;
  camera.coeffs = {-0.28, 0.07, 1e-4, -2e-4, 0.0};
  return camera;
}

CameraModel Fisheye() {
  CameraModel camera;
  camera.fx = 300.0;
  camera.fy = 300.0;
  camera.cx = 320.0;
  camera.cy = 240.0;
  camera.distortion = DistortionModel::kEquidistant;
  camera.coeffs = {0.1, -0.02, 0.005, -0.001};
  return camera;
}

// Unproject then Project over a grid covering the image including its edges.
double MaxRoundTripErrorPx(const CameraModel& camera) {
  double max_error = 0.0;
  constexpr int kSteps = 32;
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      const Eigen::Vector2d pixel(-0.5 + camera.width * j / double{kSteps},
                                  -0.5 + camera.height * i / double{kSteps});
      const std::optional<Eigen::Vector2d> back = camera.Project(camera.Unproject(pixel));
      if (!back) return INFINITY;
      max_error = std::max(max_error, (*back - pixel).norm());
    }
  }
  return max_error;
}

// Regression (issue 16): an 8000x8000 camera took 6.5 GB and ended in bad_alloc.
TEST(CameraModel, ImageSizeHasAnUpperBound) {
  CameraModel camera;
  std::string why;
  camera.width = camera.height = 4096;
  EXPECT_TRUE(camera.IsValid(&why)) << why;
  camera.width = camera.height = 8000;
  EXPECT_FALSE(camera.IsValid(&why));
  EXPECT_EQ(why,
            "image size 8000x8000 is outside the supported range: width and height in [1, 16384], at most "
            "16777216 pixels (4096x4096)");
  camera.width = 20000;
  camera.height = 10;
  EXPECT_FALSE(camera.IsValid(&why));
}

TEST(CameraModel, PinholeProjectsAWrittenDownPoint) {
  // (0.1, -0.2, 2.0): x/z = 0.05 -> 525 * 0.05 + 319.5; y/z = -0.1 -> -52.5 + 239.5.
  const std::optional<Eigen::Vector2d> pixel = Pinhole().Project(Eigen::Vector3d(0.1, -0.2, 2.0));
  ASSERT_TRUE(pixel);
  EXPECT_NEAR(pixel->x(), 345.75, kKnownPixelTolPx);
  EXPECT_NEAR(pixel->y(), 187.0, kKnownPixelTolPx);
}

TEST(CameraModel, RadTanProjectsAWrittenDownPoint) {
  // x = 0.1, y = 0.2: r2 = 0.05, radial = 1 - 0.28 * 0.05 + 0.07 * 0.0025 = 0.986175;
  // xd = 0.0986175 + 2 p1 x y + p2 (r2 + 2 x^2) = 0.0986175 + 4e-6 - 1.4e-5 = 0.0986075;
  // yd = 0.197235 + p1 (r2 + 2 y^2) + 2 p2 x y = 0.197235 + 1.3e-5 - 8e-6 = 0.19724.
  const std::optional<Eigen::Vector2d> pixel = RadTan().Project(Eigen::Vector3d(0.1, 0.2, 1.0));
  ASSERT_TRUE(pixel);
  EXPECT_NEAR(pixel->x(), 500.0 * 0.0986075 + 320.0, kKnownPixelTolPx);
  EXPECT_NEAR(pixel->y(), 505.0 * 0.19724 + 240.0, kKnownPixelTolPx);
}

TEST(CameraModel, EquidistantProjectsAWrittenDownPoint) {
  // (1, 0, 1) is 45 deg off axis: theta_d = theta (1 + k1 t^2 + ... + k4 t^8)
  // with t = pi/4 is 0.8286765313976271 (computed offline), times fx plus cx.
  const std::optional<Eigen::Vector2d> pixel = Fisheye().Project(Eigen::Vector3d(1.0, 0.0, 1.0));
  ASSERT_TRUE(pixel);
  EXPECT_NEAR(pixel->x(), 568.6029594192881, kKnownPixelTolPx);
  EXPECT_NEAR(pixel->y(), 240.0, kKnownPixelTolPx);

  // With k = 0 the image radius is exactly f * theta.
  CameraModel ideal = Fisheye();
  ideal.coeffs = {0.0, 0.0, 0.0, 0.0};
  const std::optional<Eigen::Vector2d> ideal_pixel = ideal.Project(Eigen::Vector3d(0.0, 1.0, 1.0));
  ASSERT_TRUE(ideal_pixel);
  EXPECT_NEAR(ideal_pixel->y(), 240.0 + 300.0 * kPi / 4, kKnownPixelTolPx);
}

TEST(CameraModel, PinholeRoundTripsOverTheImage) {
  EXPECT_LT(MaxRoundTripErrorPx(Pinhole()), kPinholeRoundTripTolPx);
}

TEST(CameraModel, RadTanRoundTripsOverTheImage) {
  EXPECT_LT(MaxRoundTripErrorPx(RadTan()), kDistortedRoundTripTolPx);
  CameraModel four_coeffs = RadTan();
  four_coeffs.coeffs = {-0.28, 0.07, 1e-4, -2e-4};
  EXPECT_LT(MaxRoundTripErrorPx(four_coeffs), kDistortedRoundTripTolPx);
}

TEST(CameraModel, EquidistantRoundTripsOverTheImage) {
  EXPECT_LT(MaxRoundTripErrorPx(Fisheye()), kDistortedRoundTripTolPx);
}

TEST(CameraModel, UnprojectGivesZOneRaysForRadTanAndUnitRaysForFisheye) {
  const Eigen::Vector2d pixel(17.0, 402.0);
  EXPECT_EQ(Pinhole().Unproject(pixel).z(), 1.0);
  EXPECT_EQ(RadTan().Unproject(pixel).z(), 1.0);
  EXPECT_NEAR(Fisheye().Unproject(pixel).norm(), 1.0, kDirectionTol);
  // Depth along the ray: z = 1 rays scaled by depth_z land on the point.
  const Eigen::Vector3d p_camera(-0.4, 0.3, 2.5);
  const Eigen::Vector3d ray = RadTan().Unproject(*RadTan().Project(p_camera));
  EXPECT_LT((ray * p_camera.z() - p_camera).norm(), kPointFromDepthTol);
}

TEST(CameraModel, FisheyeUnprojectsCorrectlyNearNinetyDegrees) {
  // Undistort's tan(theta) would overflow here; the unit ray must not.
  CameraModel ideal = Fisheye();
  ideal.coeffs = {0.0, 0.0, 0.0, 0.0};
  const double theta = 89.5 * kPi / 180;
  const Eigen::Vector3d ray = ideal.Unproject(Eigen::Vector2d(320.0 + 300.0 * theta, 240.0));
  EXPECT_LT((ray - Eigen::Vector3d(std::sin(theta), 0.0, std::cos(theta))).norm(), kDirectionTol);

  // With real coefficients, a ray 88 deg off axis still goes there and back.
  const Eigen::Vector3d p_camera(std::sin(88.0 * kPi / 180), 0.0, std::cos(88.0 * kPi / 180));
  const std::optional<Eigen::Vector2d> pixel = Fisheye().Project(p_camera);
  ASSERT_TRUE(pixel);
  EXPECT_LT((Fisheye().Unproject(*pixel) - p_camera).norm(), kDirectionTol);
}

TEST(CameraModel, ProjectRejectsPointsBehindTheCamera) {
  EXPECT_FALSE(Pinhole().Project(Eigen::Vector3d(0.1, 0.1, -1.0)));
  EXPECT_FALSE(Pinhole().Project(Eigen::Vector3d(0.1, 0.1, 0.0)));
  EXPECT_FALSE(RadTan().Project(Eigen::Vector3d(0.1, 0.1, -1.0)));
  EXPECT_FALSE(Fisheye().Project(Eigen::Vector3d(1.0, 0.0, 0.0)));   // theta = 90 deg
  EXPECT_FALSE(Fisheye().Project(Eigen::Vector3d(1.0, 0.0, -1.0)));  // theta = 135 deg
}

TEST(CameraModel, ProjectRejectsPointsBeyondTheDistortionFold) {
  // r (1 - 0.4 r^2) peaks at r = 1 / sqrt(1.2) = 0.9129; a point at r = 2 would
  // otherwise land at -1.2 normalised, i.e. back inside a wide image.
  CameraModel camera = RadTan();
  camera.coeffs = {-0.4, 0.0, 0.0, 0.0};
  EXPECT_TRUE(camera.Project(Eigen::Vector3d(0.9, 0.0, 1.0)));
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.93, 0.0, 1.0)));
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(2.0, 0.0, 1.0)));
  // With a positive k2 the slope rises again far out: r = 2.7 maps to 0.03,
  // next to the image centre, yet lies past the first fold at r = 0.874.
  camera.coeffs = {-0.5, 0.05, 0.0, 0.0};
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(2.7, 0.0, 1.0)));
}

TEST(CameraModel, UndistortInvertsDistort) {
  for (const CameraModel& camera : {RadTan(), Fisheye()}) {
    for (const Eigen::Vector2d& xy : {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1e-10, -3e-10),
                                      Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(-0.6, 0.45)}) {
      EXPECT_LT((camera.Undistort(camera.Distort(xy)) - xy).norm(), kUndistortTol)
          << DistortionModelName(camera.distortion) << " " << xy.transpose();
    }
  }
}

TEST(CameraModel, FromHfovPutsTheImageEdgeAtHalfTheFieldOfView) {
  const CameraModel camera = CameraModel::FromHfov(640, 480, kPi / 2);
  EXPECT_NEAR(camera.fx, 320.0, kKnownPixelTolPx);
  EXPECT_EQ(camera.fy, camera.fx);
  EXPECT_EQ(camera.cx, 319.5);
  EXPECT_EQ(camera.cy, 239.5);
  // The left edge of pixel 0 (x = -0.5) is 45 deg off axis.
  EXPECT_LT((camera.Unproject(Eigen::Vector2d(-0.5, 239.5)) - Eigen::Vector3d(-1.0, 0.0, 1.0)).norm(),
            kDirectionTol);
  EXPECT_TRUE(camera.IsValid(nullptr));
}

TEST(CameraModel, AcceptsValidModels) {
  std::string why;
  EXPECT_TRUE(Pinhole().IsValid(&why)) << why;
  EXPECT_TRUE(RadTan().IsValid(&why)) << why;
  EXPECT_TRUE(Fisheye().IsValid(&why)) << why;
  CameraModel four = RadTan();
  four.coeffs.pop_back();
  EXPECT_TRUE(four.IsValid(&why)) << why;
  CameraModel zeros = Pinhole();
  zeros.coeffs = {0.0, 0.0, 0.0, 0.0, 0.0};
  EXPECT_TRUE(zeros.IsValid(&why)) << why;
}

TEST(CameraModel, RejectsInvalidModelsWithReasons) {
  struct Case {
    const char* name;
    CameraModel camera;
    const char* reason;
  };
  CameraModel zero_width = Pinhole();
  zero_width.width = 0;
  CameraModel negative_fy = Pinhole();
  negative_fy.fy = -525.0;
  CameraModel nan_cx = Pinhole();
  nan_cx.cx = NAN;
  CameraModel three_radtan = RadTan();
  three_radtan.coeffs = {-0.28, 0.07, 1e-4};
  CameraModel five_fisheye = Fisheye();
  five_fisheye.coeffs = {0.1, -0.02, 0.005, -0.001, 0.0};
  CameraModel distorted_none = Pinhole();
  distorted_none.coeffs = {0.1};
  CameraModel infinite_k = RadTan();
  infinite_k.coeffs[0] = INFINITY;
  // Strong barrel distortion that folds back before the image corner.
  CameraModel folded = RadTan();
  folded.coeffs = {-0.9, 0.0, 0.0, 0.0};
  const Case cases[] = {
      {"zero width", zero_width, "image size must be positive, got 0x480"},
      {"negative fy", negative_fy, "fy must be a positive finite number, got -525"},
      {"nan cx", nan_cx, "principal point must be finite"},
      {"3 radtan coefficients", three_radtan,
       "radtan distortion takes 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got 3"},
      {"5 fisheye coefficients", five_fisheye, "equidistant distortion takes 4 coefficients (k1..k4), got 5"},
      {"none with coefficients", distorted_none, "distortion 'none' takes no non-zero coefficients"},
      {"infinite coefficient", infinite_k, "radtan distortion coefficients must be finite"},
      {"folded", folded, "radtan distortion folds over or cannot be inverted at pixel (-0.5, -0.5)"},
  };
  for (const Case& c : cases) {
    std::string why;
    EXPECT_FALSE(c.camera.IsValid(&why)) << c.name;
    EXPECT_NE(why.find(c.reason), std::string::npos) << c.name << ": " << why;
    EXPECT_FALSE(c.camera.IsValid(nullptr)) << c.name;
  }
}

TEST(DistortionModel, NamesRoundTripAndUnknownNamesAreRejected) {
  for (DistortionModel model :
       {DistortionModel::kNone, DistortionModel::kRadTan, DistortionModel::kEquidistant}) {
    EXPECT_EQ(ParseDistortionModel(DistortionModelName(model)), model);
  }
  EXPECT_EQ(std::string(DistortionModelName(DistortionModel::kEquidistant)), "equidistant");
  EXPECT_FALSE(ParseDistortionModel("fisheye"));
  EXPECT_FALSE(ParseDistortionModel("RadTan"));
  EXPECT_FALSE(ParseDistortionModel(""));
}

TEST(RayTable, UnitDirectionsAndTheCentrePixelLooksDownTheAxis) {
  CameraModel camera = RadTan();
  camera.width = 641;  // odd sizes put a pixel centre on (cx, cy) = (320, 240)
  camera.height = 481;
  const RayTable table = RayTable::Build(camera);
  ASSERT_EQ(table.width, 641);
  ASSERT_EQ(table.height, 481);
  ASSERT_EQ(table.directions.size(), 641u * 481u);
  ASSERT_EQ(table.z_over_range.size(), table.directions.size());
  for (size_t i = 0; i < table.directions.size(); ++i) {
    ASSERT_NEAR(table.directions[i].norm(), 1.0f, kFloatDirectionTol) << i;
    ASSERT_EQ(table.z_over_range[i], table.directions[i].z()) << i;
  }
  EXPECT_EQ(table.at(320, 240), Eigen::Vector3f(0.0f, 0.0f, 1.0f));
}

TEST(RayTable, MatchesPerPixelUnprojectionExactly) {
  // Rows are built in parallel; every entry must equal the serial answer.
  const CameraModel camera = Fisheye();
  const RayTable table = RayTable::Build(camera);
  for (int y = 0; y < camera.height; y += 7) {
    for (int x = 0; x < camera.width; x += 5) {
      const Eigen::Vector3f expected = camera.Unproject(Eigen::Vector2d(x, y)).normalized().cast<float>();
      ASSERT_EQ(table.at(x, y), expected) << x << "," << y;
    }
  }
  // range * z_over_range is depth_z: the corner ray of a pinhole camera.
  const CameraModel pinhole = Pinhole();
  const RayTable pinhole_table = RayTable::Build(pinhole);
  const Eigen::Vector3d corner_ray(-319.5 / 525.0, -239.5 / 525.0, 1.0);
  EXPECT_NEAR(pinhole_table.z_over_range[0], 1.0 / corner_ray.norm(), kFloatDirectionTol);
}

}  // namespace
}  // namespace simslam
