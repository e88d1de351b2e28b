// Ground-truth geometry of the Embree backend against answers worked out by
// hand: depth_z and range of a plane, a unit cube's depths, normals and ids,
// back-projection onto the surface, distorted cameras, inside-geometry stats.
#include <gtest/gtest.h>

#include <cmath>

#include "embree_test_scenes.h"
#include "simslam/core/pose.h"
#include "simslam/renderer/renderer.h"

namespace simslam {
namespace {

using testing::EmptyScene;
using testing::Matte;
using testing::Quad;
using testing::SmallCamera;
using testing::UnitCube;

constexpr double kDepthTol = 1e-4;   // metres; float ray distances in a few-metre scene
constexpr double kNormalTol = 1e-5;  // unit-vector components
constexpr double kPixelTol = 1e-3;   // pixels, reprojection through a distorted camera

RenderOptions GtOnly() {
  RenderOptions options = RenderOptions::Preset("fast");
  options.gt_only = true;
  return options;
}

// Camera 1.2 m high at the origin looking along +x at a wall 2 m away.
SE3d FacingWallPose() { return LookAt({0.0, 0.0, 1.2}, {2.0, 0.0, 1.2}); }

Scene WallScene() {
  Scene scene = EmptyScene();
  scene.materials.push_back(Matte({0.5f, 0.5f, 0.5f}));
  // Front face u x v = (0,-1,0) x (0,0,1) = (-1,0,0), towards the camera.
  scene.meshes.push_back(Quad({2.f, 0.f, 1.2f}, {0.f, -1.f, 0.f}, {0.f, 0.f, 1.f}, 50.f, 0, 3));
  return scene;
}

TEST(EmbreeGeometryTest, PlaneDepthIsConstantAndRangeFollowsTheRayAngle) {
  const CameraModel camera = SmallCamera();
  auto renderer = CreateRenderer("embree", WallScene(), GtOnly());
  const Frame frame = renderer->Render(camera, FacingWallPose());
  ASSERT_EQ(frame.depth_z.width, camera.width);
  ASSERT_EQ(frame.depth_z.height, camera.height);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d ray = camera.Unproject(Eigen::Vector2d(x, y));
      const double cos_angle = ray.z() / ray.norm();
      EXPECT_NEAR(frame.depth_z.at(x, y), 2.0, kDepthTol) << x << "," << y;
      EXPECT_NEAR(frame.range.at(x, y), 2.0 / cos_angle, kDepthTol) << x << "," << y;
      EXPECT_NEAR(frame.normal.at(x, y, 0), -1.0, kNormalTol);
      EXPECT_NEAR(frame.normal.at(x, y, 1), 0.0, kNormalTol);
      EXPECT_NEAR(frame.normal.at(x, y, 2), 0.0, kNormalTol);
      EXPECT_EQ(frame.instance.at(x, y), 3);
      EXPECT_EQ(frame.semantic.at(x, y), static_cast<uint16_t>(SemanticClass::kWall));
    }
  }
  EXPECT_EQ(frame.back_face_fraction, 0.f);
  EXPECT_EQ(frame.rays_traced, static_cast<uint64_t>(camera.width * camera.height));
  EXPECT_TRUE(frame.rgb.empty());
}

TEST(EmbreeGeometryTest, BackProjectedPlaneDepthLandsOnThePlane) {
  const CameraModel camera = SmallCamera();
  const SE3d T_world_camera = FacingWallPose();
  auto renderer = CreateRenderer("embree", WallScene(), GtOnly());
  const Frame frame = renderer->Render(camera, T_world_camera);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d p_camera = frame.depth_z.at(x, y) * camera.Unproject(Eigen::Vector2d(x, y));
      const Eigen::Vector3d p_world = T_world_camera * p_camera;
      EXPECT_NEAR(p_world.x(), 2.0, kDepthTol) << x << "," << y;
    }
  }
}

// Camera at (2.5, 2.5, 0.5) looking at the cube's centre height along the
// diagonal: the centre ray hits the vertical edge x = y = 1, pixels to the
// left see the face x = 1, pixels to the right the face y = 1.
TEST(EmbreeGeometryTest, UnitCubeFromAKnownPose) {
  Scene scene = EmptyScene();
  scene.materials.push_back(Matte({0.5f, 0.5f, 0.5f}));
  scene.meshes.push_back(UnitCube(0, 7));
  const CameraModel camera = SmallCamera();
  const SE3d T_world_camera = LookAt({2.5, 2.5, 0.5}, {0.5, 0.5, 0.5});
  auto renderer = CreateRenderer("embree", scene, GtOnly());
  const Frame frame = renderer->Render(camera, T_world_camera);

  // Centre pixel: the edge point (1, 1, 0.5) is 1.5 * sqrt(2) m away on axis.
  // Regression: without watertight tests this ray slipped through the crack
  // between the two faces and reported the far edge at 2.5 * sqrt(2) m.
  EXPECT_NEAR(frame.depth_z.at(32, 24), 1.5 * std::sqrt(2.0), kDepthTol);
  EXPECT_NEAR(frame.range.at(32, 24), 1.5 * std::sqrt(2.0), kDepthTol);
  EXPECT_EQ(frame.instance.at(32, 24), 7);
  EXPECT_EQ(frame.semantic.at(32, 24), static_cast<uint16_t>(SemanticClass::kBox));

  // Off-centre pixels: intersect the pixel ray with the face plane by hand.
  struct Expected {
    int x, y;
    int axis;  // the face is {p[axis] = 1}, normal +axis
  };
  for (const Expected& e :
       {Expected{26, 24, 0}, Expected{28, 30, 0}, Expected{38, 24, 1}, Expected{36, 18, 1}}) {
    const Eigen::Vector3d ray_camera = camera.Unproject(Eigen::Vector2d(e.x, e.y));
    const Eigen::Vector3d ray_world = T_world_camera.rotation() * ray_camera;
    const double s = (1.0 - T_world_camera.translation()[e.axis]) / ray_world[e.axis];
    const double depth_z = s * ray_camera.z();
    EXPECT_NEAR(frame.depth_z.at(e.x, e.y), depth_z, kDepthTol) << e.x << "," << e.y;
    EXPECT_NEAR(frame.range.at(e.x, e.y), s * ray_camera.norm(), kDepthTol);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(frame.normal.at(e.x, e.y, k), k == e.axis ? 1.0 : 0.0, kNormalTol);
    EXPECT_EQ(frame.instance.at(e.x, e.y), 7);
  }
  // The image corners look past the cube.
  for (const auto& [x, y] : {std::pair{0, 0}, std::pair{63, 47}}) {
    EXPECT_EQ(frame.depth_z.at(x, y), 0.f);
    EXPECT_EQ(frame.range.at(x, y), 0.f);
    EXPECT_EQ(frame.normal.at(x, y, 0), 0.f);
    EXPECT_EQ(frame.instance.at(x, y), 0);
    EXPECT_EQ(frame.semantic.at(x, y), 0);
  }
}

TEST(EmbreeGeometryTest, CameraInsideACubeSeesOnlyBackFacesWithNormalsFacingIt) {
  Scene scene = EmptyScene();
  scene.materials.push_back(Matte({0.5f, 0.5f, 0.5f}));
  scene.meshes.push_back(UnitCube(0, 7));
  const CameraModel camera = SmallCamera();
  // From the centre looking along +x, the centre ray hits x = 1 at 0.5 m.
  auto renderer = CreateRenderer("embree", scene, GtOnly());
  const Frame frame = renderer->Render(camera, LookAt({0.5, 0.5, 0.5}, {1.5, 0.5, 0.5}));
  EXPECT_EQ(frame.back_face_fraction, 1.f);
  EXPECT_NEAR(frame.depth_z.at(32, 24), 0.5, kDepthTol);
  EXPECT_NEAR(frame.normal.at(32, 24, 0), -1.0, kNormalTol);
}

// A tilted plane makes depth depend on the ray direction, so the check fails
// unless every pixel's ray is the distorted camera's unprojection.
TEST(EmbreeGeometryTest, RadTanRaysHitATiltedPlaneWhereProjectSays) {
  CameraModel camera = SmallCamera();
  camera.distortion = DistortionModel::kRadTan;
  camera.coeffs = {-0.25, 0.06, 0.001, -0.0015, 0.0};
  const Eigen::Vector3f n = Eigen::Vector3f(-1.f, 0.3f, 0.2f).normalized();
  const Eigen::Vector3f u = n.cross(Eigen::Vector3f::UnitZ()).normalized();
  const Eigen::Vector3f v = n.cross(u);
  const Eigen::Vector3f center(2.f, 0.f, 1.2f);
  Scene scene = EmptyScene();
  scene.materials.push_back(Matte({0.5f, 0.5f, 0.5f}));
  scene.meshes.push_back(Quad(center, u, v, 50.f, 0, 3));
  const SE3d T_world_camera = FacingWallPose();
  auto renderer = CreateRenderer("embree", scene, GtOnly());
  const Frame frame = renderer->Render(camera, T_world_camera);
  const SE3d T_camera_world = T_world_camera.Inverse();
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      ASSERT_GT(frame.depth_z.at(x, y), 0.f);
      // Unproject has z = 1 for radtan, so depth_z scales it to the point.
      const Eigen::Vector3d p_camera = frame.depth_z.at(x, y) * camera.Unproject(Eigen::Vector2d(x, y));
      const Eigen::Vector3d p_world = T_world_camera * p_camera;
      EXPECT_NEAR(n.cast<double>().dot(p_world - center.cast<double>()), 0.0, kDepthTol) << x << "," << y;
      EXPECT_NEAR(frame.range.at(x, y), p_camera.norm(), kDepthTol);
      const auto pixel = camera.Project(T_camera_world * p_world);
      ASSERT_TRUE(pixel.has_value());
      EXPECT_NEAR(pixel->x(), x, kPixelTol);
      EXPECT_NEAR(pixel->y(), y, kPixelTol);
    }
  }
}

}  // namespace
}  // namespace simslam
