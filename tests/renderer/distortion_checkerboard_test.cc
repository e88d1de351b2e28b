// Lens distortion of the Embree backend against OpenCV: a planar
// checkerboard rendered through radtan and equidistant cameras, its inner
// corners found by cv::findChessboardCorners + cornerSubPix and undistorted
// with OpenCV's own models, has straight rows and columns that land on the
// pinhole projections of the true corners (issue 3: "a rendered
// checkerboard, undistorted with undistortPoints, has straight lines").
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "embree_test_scenes.h"
#include "simslam/core/pose.h"
#include "simslam/renderer/renderer.h"

namespace simslam {
namespace {

using testing::EmptyScene;
using testing::Quad;

// In pixels of the undistorted pinhole image. The 0.1 px bounds the
// RMS residual of each row's and column's line fit; single corners carry
// the detector's own noise (~0.04 px RMS here, worst ~0.09 px over render
// seeds), so they get a looser bound.
constexpr double kLineRmsTolerancePx = 0.1;
constexpr double kLineMaxTolerancePx = 0.15;
// Undistorted corners against the pinhole projections of the true corners.
constexpr double kCornerRmsTolerancePx = 0.1;
constexpr double kCornerMaxTolerancePx = 0.2;
// The distorted corners must bow by more than this, or the test could not fail.
constexpr double kMinDistortedBowPx = 1.0;

// Board geometry: kSquaresX x kSquaresY squares of kSquareSize metres,
// kDistance metres in front of the camera, so the 9 x 7 inner corners reach
// out to ~0.8 of the pinhole half-diagonal, where the distortion is strong
// (rows bow by ~5 px).
constexpr int kSquaresX = 10;
constexpr int kSquaresY = 8;
constexpr float kSquareSize = 0.13f;
constexpr float kDistance = 1.f;
// Emitted radiance of the white wall and the black squares.
constexpr float kWhite = 0.9f;
constexpr float kBlack = 0.02f;
// Jittered supersamples per pixel: edge pixels then hold their area
// coverage to ~1/16. At 1 spp (aliased edges) lines fit to ~0.4 px RMS, at
// 4 spp to ~0.11 px.
constexpr int kSamplesPerPixel = 16;
// cornerSubPix on a box-filtered edge one pixel wide is biased by the
// corner's sub-pixel phase; a little optical-like blur first halves the error.
constexpr double kBlurSigmaPx = 1.5;
constexpr int kSubPixHalfWindow = 7;

CameraModel BoardCamera(DistortionModel distortion, std::vector<double> coeffs) {
  CameraModel camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 400.0;
  camera.fy = 400.0;
  camera.cx = 319.5;
  camera.cy = 239.5;
  camera.distortion = distortion;
  camera.coeffs = std::move(coeffs);
  return camera;
}

// Camera at the origin looking along +x: its x axis is -y_world, its y axis -z_world.
SE3d BoardPose() { return LookAt({0.0, 0.0, 0.0}, {kDistance, 0.0, 0.0}); }

// Inner corner (i, j) in the world, i along the camera's x, j along its y.
Eigen::Vector3d InnerCorner(int i, int j) {
  const double x = (i + 1 - 0.5 * kSquaresX) * kSquareSize;
  const double y = (j + 1 - 0.5 * kSquaresY) * kSquareSize;
  return {kDistance, -x, -y};
}

// Emissive black squares in front of an emissive white wall: no lights, so
// the image is two flat levels and every edge is a polygon edge.
Scene CheckerboardScene() {
  Scene scene = EmptyScene();
  Material white, black;
  white.emission = Eigen::Vector3f::Constant(kWhite);
  black.emission = Eigen::Vector3f::Constant(kBlack);
  white.base_color = black.base_color = Eigen::Vector3f::Zero();
  scene.materials = {white, black};
  // Front faces u x v = (0,-1,0) x (0,0,1) = (-1,0,0), towards the camera.
  const Eigen::Vector3f u(0.f, -1.f, 0.f), v(0.f, 0.f, 1.f);
  scene.meshes.push_back(Quad({kDistance + 0.01f, 0.f, 0.f}, u, v, 20.f, 0, 1));
  for (int j = 0; j < kSquaresY; ++j) {
    for (int i = 0; i < kSquaresX; ++i) {
      if ((i + j) % 2) continue;
      const float x = (i + 0.5f - 0.5f * kSquaresX) * kSquareSize;
      const float y = (j + 0.5f - 0.5f * kSquaresY) * kSquareSize;
      scene.meshes.push_back(Quad({kDistance, -x, -y}, u, v, 0.5f * kSquareSize, 1, 2));
    }
  }
  return scene;
}

// 8-bit grey proportional to linear radiance, black to white. Frame::rgb
// would not do: its filmic and sRGB curves bend the ramp across an edge
// pixel (a third black reads 216 of 229), which moves the corners 0.2-0.7 px
// wherever they are not on a pixel boundary.
cv::Mat LinearGray(const ImageF32& rgb_linear) {
  cv::Mat gray(rgb_linear.height, rgb_linear.width, CV_8UC1);
  for (int y = 0; y < rgb_linear.height; ++y) {
    for (int x = 0; x < rgb_linear.width; ++x) {
      const float t = (rgb_linear.at(x, y, 0) - kBlack) / (kWhite - kBlack);
      gray.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(255.f * t);
    }
  }
  return gray;
}

// Inner corners of the rendered board at sub-pixel accuracy, row-major
// (kSquaresX - 1 per row); empty when the detector fails.
std::vector<cv::Point2f> DetectCorners(const Frame& frame) {
  const cv::Mat gray = LinearGray(frame.rgb_linear);
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(gray, cv::Size(kSquaresX - 1, kSquaresY - 1), corners)) return {};
  cv::Mat smooth;
  cv::GaussianBlur(gray, smooth, cv::Size(0, 0), kBlurSigmaPx);
  cv::cornerSubPix(smooth, corners, cv::Size(kSubPixHalfWindow, kSubPixHalfWindow), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  return corners;
}

struct Residual {
  double rms = 0.0;
  double max = 0.0;
};

// Perpendicular distances of the points from their total least-squares line.
Residual LineFit(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector2d& p : points) scatter += (p - mean) * (p - mean).transpose();
  // The line's normal is the eigenvector of the smaller eigenvalue (the first).
  const Eigen::Vector2d normal =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvectors().col(0);
  Residual r;
  double sum_sq = 0.0;
  for (const Eigen::Vector2d& p : points) {
    const double d = std::abs(normal.dot(p - mean));
    sum_sq += d * d;
    r.max = std::max(r.max, d);
  }
  r.rms = std::sqrt(sum_sq / static_cast<double>(points.size()));
  return r;
}

// The worst RMS and the worst single residual over every row and column.
Residual WorstRowOrColumn(const std::vector<cv::Point2f>& corners) {
  const int nx = kSquaresX - 1, ny = kSquaresY - 1;
  const auto point = [&](int i, int j) {
    return Eigen::Vector2d(corners[j * nx + i].x, corners[j * nx + i].y);
  };
  Residual worst;
  const auto take = [&](const std::vector<Eigen::Vector2d>& line) {
    const Residual r = LineFit(line);
    worst.rms = std::max(worst.rms, r.rms);
    worst.max = std::max(worst.max, r.max);
  };
  for (int j = 0; j < ny; ++j) {
    std::vector<Eigen::Vector2d> row;
    for (int i = 0; i < nx; ++i) row.push_back(point(i, j));
    take(row);
  }
  for (int i = 0; i < nx; ++i) {
    std::vector<Eigen::Vector2d> column;
    for (int j = 0; j < ny; ++j) column.push_back(point(i, j));
    take(column);
  }
  return worst;
}

// Distances from the undistorted corners to the nearest pinhole projection
// of a true corner (the detector may number the grid from either end).
Residual CornerErrors(const std::vector<cv::Point2f>& corners, const CameraModel& pinhole) {
  const SE3d T_camera_world = BoardPose().Inverse();
  std::vector<Eigen::Vector2d> truth;
  for (int j = 0; j < kSquaresY - 1; ++j) {
    for (int i = 0; i < kSquaresX - 1; ++i)
      truth.push_back(*pinhole.Project(T_camera_world * InnerCorner(i, j)));
  }
  Residual r;
  double sum_sq = 0.0;
  for (const cv::Point2f& c : corners) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2d& t : truth)
      nearest = std::min(nearest, (t - Eigen::Vector2d(c.x, c.y)).norm());
    sum_sq += nearest * nearest;
    r.max = std::max(r.max, nearest);
  }
  r.rms = std::sqrt(sum_sq / static_cast<double>(corners.size()));
  return r;
}

void ExpectStraightAfterUndistortion(const CameraModel& camera) {
  RenderOptions options = RenderOptions::Preset("fast");
  options.samples_per_pixel = kSamplesPerPixel;
  const Frame frame = CreateRenderer("embree", CheckerboardScene(), options)->Render(camera, BoardPose());
  const std::vector<cv::Point2f> distorted = DetectCorners(frame);
  ASSERT_EQ(distorted.size(), static_cast<size_t>((kSquaresX - 1) * (kSquaresY - 1)))
      << "checkerboard not detected";

  // Back to the pinhole image of the same K (P = K), as a user of the
  // dataset's calibration.yaml would.
  const cv::Matx33d K(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
  std::vector<cv::Point2f> undistorted;
  if (camera.distortion == DistortionModel::kEquidistant) {
    cv::fisheye::undistortPoints(distorted, undistorted, K, camera.coeffs, cv::noArray(), K);
  } else {
    cv::undistortPoints(distorted, undistorted, K, camera.coeffs, cv::noArray(), K);
  }
  CameraModel pinhole = camera;
  pinhole.distortion = DistortionModel::kNone;
  pinhole.coeffs.clear();

  const Residual bow = WorstRowOrColumn(distorted);
  const Residual straight = WorstRowOrColumn(undistorted);
  const Residual corner = CornerErrors(undistorted, pinhole);
  EXPECT_GT(bow.max, kMinDistortedBowPx);
  EXPECT_LT(straight.rms, kLineRmsTolerancePx);
  EXPECT_LT(straight.max, kLineMaxTolerancePx);
  EXPECT_LT(corner.rms, kCornerRmsTolerancePx);
  EXPECT_LT(corner.max, kCornerMaxTolerancePx);
  ::testing::Test::RecordProperty("distorted_line_max_px", std::to_string(bow.max));
  ::testing::Test::RecordProperty("undistorted_line_rms_px", std::to_string(straight.rms));
  ::testing::Test::RecordProperty("undistorted_line_max_px", std::to_string(straight.max));
  ::testing::Test::RecordProperty("corner_rms_px", std::to_string(corner.rms));
  ::testing::Test::RecordProperty("corner_max_px", std::to_string(corner.max));
}

TEST(DistortionCheckerboardTest, RadTanCornersAreStraightAfterOpenCvUndistortPoints) {
  ExpectStraightAfterUndistortion(BoardCamera(DistortionModel::kRadTan, {-0.25, 0.08, 1e-3, -5e-4, 0.0}));
}

TEST(DistortionCheckerboardTest, EquidistantCornersAreStraightAfterOpenCvFisheyeUndistortPoints) {
  ExpectStraightAfterUndistortion(BoardCamera(DistortionModel::kEquidistant, {0.05, -0.02, 0.004, -0.001}));
}

}  // namespace
}  // namespace simslam
