// The MAOMaps-compatible mode on a small fixed case whose answer is bounded
// in closed form: a GT wall and an estimated wall 4 voxels behind it, seen
// from exact poses, and the mirrored frustum their field-of-view test has.
#include "simslam/eval/maomaps_metric.h"

#include <gtest/gtest.h>

#include "simslam/core/error.h"

namespace simslam {
namespace {

constexpr double kVoxel = 0.05;
constexpr double kShift = 4 * kVoxel;  // the estimated wall lies this far behind the GT one
constexpr double kHalfExtent = 1.0;    // walls span |y|, |z| <= this

// A wall x = x0 sampled at 1 cm: every voxel of its slab is occupied.
std::vector<Eigen::Vector3f> Wall(float x0) {
  std::vector<Eigen::Vector3f> points;
  for (float y = -kHalfExtent; y <= kHalfExtent; y += 0.01f) {
    for (float z = -kHalfExtent; z <= kHalfExtent; z += 0.01f) points.emplace_back(x0, y, z);
  }
  return points;
}

// 320x240 with a 90 deg horizontal field of view: their constants 1 and 0.75.
CameraModel HabitatCamera() {
  CameraModel camera;
  camera.width = 320;
  camera.height = 240;
  camera.fx = camera.fy = 160.0;
  camera.cx = 159.5;
  camera.cy = 119.5;
  return camera;
}

TEST(MaoMapsMetricTest, WallBehindTheTruthScoresItsOffsetPlusAtMostTheVoxelGeometry) {
  // Walls at x = 5.01 (GT) and 5.21 (estimate): slabs [5.00, 5.05) and
  // [5.20, 5.25), voxel centres 5.025 and 5.225. Each estimated voxel's GT
  // correspondence is the first GT voxel on the ray from the camera through
  // it: 0.2 m nearer along x, and off the ray laterally by at most half a
  // voxel per axis plus the ray's own drift across the 0.2 m
  // (|y| * 0.2 / 5.225 <= 0.04 m here).
  const std::vector<SE3d> poses = {SE3d(R_world_cvcamera_looking_x(), Eigen::Vector3d::Zero())};
  const MaoMapsResult r = EvaluateMaoMapsMetric(Wall(5.01f), Wall(5.21f), poses, poses, HabitatCamera());
  ASSERT_GT(r.est_voxels, 1000u);
  EXPECT_EQ(r.not_visible, 0u);  // 1 m at 5 m is well inside the 90 deg view
  const double lateral_max = std::sqrt(2.0) * (0.5 * kVoxel + kHalfExtent * kShift / 5.225 + 1e-3);
  for (const MaoMapsValues* v : {&r.first, &r.last, &r.nearest, &r.all}) {
    EXPECT_EQ(v->pairs, r.est_voxels - r.no_correspondence);
    EXPECT_GE(v->abs_mean, kShift - 1e-4);
    EXPECT_LE(v->abs_mean, std::hypot(kShift, lateral_max));
    // Exact poses: the camera-frame distance is the world-frame one.
    EXPECT_NEAR(v->rel_mean, v->abs_mean, 1e-5);
  }
}

TEST(MaoMapsMetricTest, TheirFieldOfViewAlsoAcceptsTheMirroredFrustumBehindTheCamera) {
  // Their code divides the camera-frame point by its depth before testing
  // the depth's sign, so a wall straight behind the camera is "in view".
  // Compatibility means reproducing it (docs/eval.md).
  const std::vector<SE3d> poses = {SE3d(R_world_cvcamera_looking_x(), Eigen::Vector3d::Zero())};
  const MaoMapsResult r = EvaluateMaoMapsMetric(Wall(-5.01f), Wall(-5.21f), poses, poses, HabitatCamera());
  EXPECT_EQ(r.not_visible, 0u);
  EXPECT_GT(r.all.pairs, 1000u);
  EXPECT_GE(r.all.abs_mean, kShift - 1e-4);
}

TEST(MaoMapsMetricTest, BadInputIsAnInputError) {
  const std::vector<SE3d> poses = {SE3d()};
  EXPECT_THROW(EvaluateMaoMapsMetric(Wall(5.0f), Wall(5.2f), poses, {}, HabitatCamera()), InputError);
  EXPECT_THROW(EvaluateMaoMapsMetric({}, Wall(5.2f), poses, poses, HabitatCamera()), InputError);
  MaoMapsOptions bad;
  bad.resolution_m = 0.0;
  EXPECT_THROW(EvaluateMaoMapsMetric(Wall(5.0f), Wall(5.2f), poses, poses, HabitatCamera(), bad), InputError);
}

}  // namespace
}  // namespace simslam
