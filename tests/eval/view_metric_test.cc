// The view-based metric on a wall with known shifts and pose errors, the
// visibility rules, and both GT raycasters.
#include "simslam/eval/view_metric.h"

#include <gtest/gtest.h>

#include <cmath>

#include "simslam/core/error.h"

namespace simslam {
namespace {

constexpr double kFloatTolerance = 1e-5;  // float rays over ~5 m
constexpr double kVoxelTolerance = 0.01;  // centroid projection on an oblique ray, 5 cm voxels

// GT: a wall x = 5, |y| <= 2, |z| <= 2, as two triangles.
PlyData WallMesh() {
  PlyData mesh;
  mesh.positions = {{5, -2, -2}, {5, 2, -2}, {5, 2, 2}, {5, -2, 2}};
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

// An OpenCV camera at `position` looking along +x.
SE3d LookingX(const Eigen::Vector3d& position) { return SE3d(R_world_cvcamera_looking_x(), position); }

TEST(ViewMetricTest, PositionErrorShowsInAmeNotInRme) {
  // The estimated camera is 0.1 m off to the side and the map is exact: the
  // true camera's ray through the same pixel hits the wall 0.1 m away from
  // the point, at the same range. AME sees the drift; RME (both forms) does not.
  const auto gt = CreateMeshRaycaster(WallMesh());
  std::vector<Eigen::Vector3f> map;
  for (int i = -5; i <= 5; ++i) {
    for (int j = -5; j <= 5; ++j) map.emplace_back(5.0f, 0.1f * i, 0.1f * j);
  }
  const std::vector<SE3d> truth = {LookingX({0, 0, 0}), LookingX({1, 0.2, 0})};
  const std::vector<SE3d> est = {LookingX({0, 0.1, 0}), LookingX({1, 0.3, 0})};
  const ViewMetricResult r = EvaluateViewMetric(map, est, truth, CameraModel{}, *gt);
  EXPECT_EQ(r.never_seen, 0u);
  EXPECT_EQ(r.no_hit, 0u);
  EXPECT_EQ(r.correspondences, 2 * map.size());
  for (const ViewMetricValues* v : {&r.first, &r.last, &r.closest, &r.all}) {
    EXPECT_EQ(v->n, map.size());
    EXPECT_NEAR(v->ame, 0.1, kFloatTolerance);
    EXPECT_NEAR(v->rme, 0.0, kFloatTolerance);
    EXPECT_NEAR(v->rme_literal, 0.0, kFloatTolerance);
  }
}

TEST(ViewMetricTest, MapShiftedBehindTheWallAndTheFourPicks) {
  // One point d behind the wall, off-axis by 1 m, seen from x = 0 and x = 2:
  // along each ray the error is d / cos(theta_t).
  const auto gt = CreateMeshRaycaster(WallMesh());
  const float d = 0.04f;
  const std::vector<Eigen::Vector3f> map = {{5.0f + d, 1.0f, 0.0f}};
  const std::vector<SE3d> poses = {LookingX({0, 0, 0}), LookingX({2, 0, 0})};
  const ViewMetricResult r = EvaluateViewMetric(map, poses, poses, CameraModel{}, *gt);
  const double far = d * std::hypot(5.0 + d, 1.0) / (5.0 + d);   // from x = 0
  const double near = d * std::hypot(3.0 + d, 1.0) / (3.0 + d);  // from x = 2
  EXPECT_NEAR(r.first.ame, far, kFloatTolerance);
  EXPECT_NEAR(r.last.ame, near, kFloatTolerance);
  EXPECT_NEAR(r.closest.ame, near, kFloatTolerance);
  EXPECT_NEAR(r.all.ame, 0.5 * (far + near), kFloatTolerance);
  // True poses: the error lies along the ray, so every form agrees.
  EXPECT_NEAR(r.all.rme, 0.5 * (far + near), kFloatTolerance);
  EXPECT_NEAR(r.all.rme_literal, 0.5 * (far + near), kFloatTolerance);
}

TEST(ViewMetricTest, RotationErrorSeparatesTheRmeForms) {
  // The estimated camera is yawed by a where the truth is not, and the map
  // point lies on the estimated optical axis at range 4 (the wall at x = 5
  // from a camera at x = 1). The true camera looks through that pixel along
  // +x and hits the wall at range 4 too: the default RME (error along the
  // pixel ray) is 0. The literal form compares world-frame offsets rotated by
  // the true orientation: |R_a (0,0,4) - (0,0,4)| = 8 sin(a/2).
  const auto gt = CreateMeshRaycaster(WallMesh());
  const double a = 0.1;
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const SE3d truth = LookingX({1, 0, 0});
  const SE3d est(yaw * R_world_cvcamera_looking_x(), Eigen::Vector3d(1, 0, 0));
  const Eigen::Vector3f m = (est * Eigen::Vector3d(0, 0, 4)).cast<float>();
  const ViewMetricResult r = EvaluateViewMetric({m}, {est}, {truth}, CameraModel{}, *gt);
  ASSERT_EQ(r.all.n, 1u);
  EXPECT_NEAR(r.all.rme, 0.0, kFloatTolerance);
  EXPECT_NEAR(r.all.rme_literal, 8.0 * std::sin(a / 2), kFloatTolerance);
  EXPECT_NEAR(r.all.ame, 8.0 * std::sin(a / 2), kFloatTolerance);
}

TEST(ViewMetricTest, OccludedOutOfRangeAndNoHitPointsAreCountedApart) {
  const auto gt = CreateMeshRaycaster(WallMesh());
  const std::vector<Eigen::Vector3f> map = {
      {3.0f, 0.0f, 0.0f},   // seen; its ray hits the wall 2 m further on
      {5.0f, 0.0f, 0.0f},   // hidden behind the first point
      {5.0f, 2.5f, 0.0f},   // seen, but the wall ends at y = 2: no hit
      {20.0f, 0.0f, 0.0f},  // beyond the 10 m range
      {-1.0f, 0.0f, 0.0f},  // behind the camera
  };
  const std::vector<SE3d> poses = {LookingX({0, 0, 0})};
  // Five scattered points have no spacing of their own: declare the voxel.
  ViewMetricOptions options;
  options.map_voxel_m = 0.05;
  const ViewMetricResult r = EvaluateViewMetric(map, poses, poses, CameraModel{}, *gt, options);
  EXPECT_EQ(r.never_seen, 3u);
  EXPECT_EQ(r.no_hit, 1u);
  EXPECT_EQ(r.ray_misses, 1u);
  EXPECT_EQ(r.correspondences, 1u);
  ASSERT_EQ(r.all.n, 1u);
  EXPECT_NEAR(r.all.ame, 2.0, kFloatTolerance);
}

// Map points just outside the image were left out of the z-buffer, so a wall
// point at the border pixel behind such an occluder counted as seen and its
// ray, blocked by the occluder, scored metres of error.
TEST(ViewMetricTest, OccluderJustOutsideTheImageHidesTheBorderPixel) {
  const auto gt = CreateMeshRaycaster(WallMesh());
  const CameraModel camera;  // 640 x 480, fx = 525, cx = 319.5
  // Camera at x = 2 looking along +x; camera-frame x is world -y.
  const auto world_y_at = [&](double u, double depth) { return -(u - camera.cx) / camera.fx * depth; };
  const std::vector<Eigen::Vector3f> map = {
      {5.0f, static_cast<float>(world_y_at(639.0, 3.0)), 0.0f},  // on the wall, last column
      {3.0f, static_cast<float>(world_y_at(640.4, 1.0)), 0.0f},  // 0.4 px right of the image, 1 m away
  };
  const std::vector<SE3d> poses = {LookingX({2, 0, 0})};
  ViewMetricOptions options;
  options.map_voxel_m = 0.05;  // two points have no spacing of their own
  const ViewMetricResult r = EvaluateViewMetric(map, poses, poses, camera, *gt, options);
  EXPECT_EQ(r.never_seen, 2u);
  EXPECT_EQ(r.correspondences, 0u);
}

TEST(ViewMetricTest, MismatchedPoseCountsAreInputErrors) {
  const auto gt = CreateMeshRaycaster(WallMesh());
  EXPECT_THROW(EvaluateViewMetric({{5, 0, 0}}, {SE3d()}, {}, CameraModel{}, *gt), InputError);
  PlyData no_faces = WallMesh();
  no_faces.faces.clear();
  EXPECT_THROW(CreateMeshRaycaster(no_faces), InputError);
}

TEST(RaycasterTest, MeshAndVoxelsAgreeOnAWall) {
  std::vector<Eigen::Vector3f> cloud;
  for (int i = -100; i <= 100; ++i) {
    for (int j = -100; j <= 100; ++j) cloud.emplace_back(5.0f, 0.01f * i, 0.01f * j);
  }
  const auto mesh = CreateMeshRaycaster(WallMesh());
  const auto voxels = CreateVoxelRaycaster(cloud, 0.05);
  const Eigen::Vector3f origin(0.0f, 0.2f, 0.3f);
  const std::optional<float> straight_mesh = mesh->Cast(origin, Eigen::Vector3f::UnitX());
  const std::optional<float> straight_voxels = voxels->Cast(origin, Eigen::Vector3f::UnitX());
  ASSERT_TRUE(straight_mesh && straight_voxels);
  EXPECT_NEAR(*straight_mesh, 5.0, kFloatTolerance);
  EXPECT_NEAR(*straight_voxels, 5.0, kFloatTolerance);
  const Eigen::Vector3f oblique = Eigen::Vector3f(5.0f, 0.5f, -0.7f).normalized();
  const double expected = 5.0 / oblique.x();
  EXPECT_NEAR(*mesh->Cast(origin, oblique), expected, kFloatTolerance);
  EXPECT_NEAR(*voxels->Cast(origin, oblique), expected, kVoxelTolerance);
  // Away from the wall, and beside the cloud's extent: nothing.
  EXPECT_FALSE(mesh->Cast(origin, -Eigen::Vector3f::UnitX()).has_value());
  EXPECT_FALSE(voxels->Cast(origin, -Eigen::Vector3f::UnitX()).has_value());
  EXPECT_FALSE(voxels->Cast(origin, Eigen::Vector3f(1.0f, 1.0f, 0.0f).normalized()).has_value());
}

}  // namespace
}  // namespace simslam
