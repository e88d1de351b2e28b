// The osmesa rasterizer against answers written down by hand: planes and
// boxes at known places, the pixel-centre convention, ids, normals, and the
// radiance of a Lambertian plane under a point light.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "simslam/core/error.h"
#include "simslam/renderer/renderer.h"

namespace simslam {
namespace {

// Perspective-correct interpolation in float: a few ulps of the depth.
constexpr double kDepthTolerance = 1e-5;  // metres, at depths of 2-4 m
// Float shading arithmetic and the sRGB-free linear readback.
constexpr double kRadianceRelTolerance = 1e-4;
constexpr double kNormalTolerance = 1e-6;
// Half a code of rounding plus the shared encoder's table error (0.05 code).
constexpr double kSrgbCodeTolerance = 0.55;

CameraModel SmallCamera() {
  CameraModel camera;
  camera.width = 160;
  camera.height = 120;
  camera.fx = 100.0;
  camera.fy = 100.0;
  camera.cx = 79.5;
  camera.cy = 59.5;
  return camera;
}

// Axis-aligned box with outward, right-handed triangles (no vertex normals:
// the renderer uses face normals).
Mesh BoxMesh(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, uint16_t instance,
             SemanticClass semantic) {
  Mesh mesh;
  mesh.name = "box_" + std::to_string(instance);
  for (int i = 0; i < 8; ++i) {
    mesh.positions.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  }
  // Each face as a quad (a, b, c, d) counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.triangles.emplace_back(q[0], q[1], q[2]);
    mesh.triangles.emplace_back(q[0], q[2], q[3]);
  }
  mesh.instance_id = instance;
  mesh.semantic = semantic;
  return mesh;
}

// Quad in the plane z = z0 covering [x0, x1] x [y0, y1], normal towards -z.
Mesh QuadAtZ(float x0, float x1, float y0, float y1, float z0, uint16_t instance) {
  Mesh mesh;
  mesh.name = "quad_" + std::to_string(instance);
  mesh.positions = {{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0}};
  mesh.triangles = {{0, 3, 2}, {0, 2, 1}};
  mesh.instance_id = instance;
  mesh.semantic = SemanticClass::kWall;
  return mesh;
}

Scene SceneOf(std::vector<Mesh> meshes) {
  Scene scene;
  scene.name = "test";
  Material material;
  material.name = "grey";
  material.specular = 0.0f;
  scene.materials.push_back(material);
  scene.meshes = std::move(meshes);
  scene.ambient = 0.1f;
  return scene;
}

std::unique_ptr<Renderer> Osmesa(const Scene& scene, const std::string& preset = "fast") {
  return CreateRenderer("osmesa", scene, RenderOptions::Preset(preset));
}

TEST(OsmesaRendererTest, PlaneTwoMetresAheadHasDepthTwoEverywhere) {
  const CameraModel camera = SmallCamera();
  auto renderer = Osmesa(SceneOf({QuadAtZ(-10, 10, -10, 10, 2.0f, 7)}));
  const Frame frame = renderer->Render(camera, SE3d());
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      ASSERT_NEAR(frame.depth_z.at(x, y), 2.0, kDepthTolerance) << x << "," << y;
      const Eigen::Vector3d ray((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
      ASSERT_NEAR(frame.range.at(x, y), 2.0 * ray.norm(), kDepthTolerance) << x << "," << y;
      ASSERT_EQ(frame.instance.at(x, y), 7);
      ASSERT_EQ(frame.semantic.at(x, y), static_cast<uint16_t>(SemanticClass::kWall));
      ASSERT_NEAR(frame.normal.at(x, y, 2), -1.0, kNormalTolerance);
    }
  }
  EXPECT_EQ(frame.back_face_fraction, 0.0f);
}

// Analytic depth_z of the ray through pixel (x, y) of a camera at
// T_world_camera against an axis-aligned box (slab method); 0 on a miss.
double BoxDepth(const CameraModel& camera, const SE3d& T_world_camera, const Eigen::Vector3d& lo,
                const Eigen::Vector3d& hi, int x, int y) {
  const Eigen::Vector3d d_camera((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
  const Eigen::Vector3d d_world = T_world_camera.rotation() * d_camera;
  const Eigen::Vector3d o_world = T_world_camera.translation();
  double t_near = 0.0, t_far = 1e9;
  for (int k = 0; k < 3; ++k) {
    const double t0 = (lo[k] - o_world[k]) / d_world[k];
    const double t1 = (hi[k] - o_world[k]) / d_world[k];
    t_near = std::max(t_near, std::min(t0, t1));
    t_far = std::min(t_far, std::max(t0, t1));
  }
  return t_near <= t_far ? t_near : 0.0;  // d_camera.z = 1, so t is depth_z
}

TEST(OsmesaRendererTest, UnitCubeFromAnObliquePoseHasAnalyticDepthAndIds) {
  const CameraModel camera = SmallCamera();
  const Eigen::Vector3f lo(-0.5f, -0.5f, -0.5f), hi(0.5f, 0.5f, 0.5f);
  auto renderer = Osmesa(SceneOf({BoxMesh(lo, hi, 3, SemanticClass::kBox)}));
  const SE3d T_world_camera = LookAt(Eigen::Vector3d(2.2, 1.3, 0.9), Eigen::Vector3d(0.1, -0.05, 0.0));
  const Frame frame = renderer->Render(camera, T_world_camera);
  int hits = 0;
  for (int y = 0; y < camera.height; y += 3) {
    for (int x = 0; x < camera.width; x += 3) {
      const double expected = BoxDepth(camera, T_world_camera, lo.cast<double>(), hi.cast<double>(), x, y);
      // Pixels whose neighbours disagree about hitting sit on a silhouette,
      // where a rasterizer and an analytic ray may differ by one pixel.
      bool silhouette = false;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          silhouette |= (BoxDepth(camera, T_world_camera, lo.cast<double>(), hi.cast<double>(), x + dx,
                                  y + dy) > 0.0) != (expected > 0.0);
        }
      }
      if (silhouette) continue;
      ASSERT_NEAR(frame.depth_z.at(x, y), expected, kDepthTolerance) << x << "," << y;
      ASSERT_EQ(frame.instance.at(x, y), expected > 0.0 ? 3 : 0) << x << "," << y;
      ASSERT_EQ(frame.semantic.at(x, y), expected > 0.0 ? static_cast<uint16_t>(SemanticClass::kBox) : 0);
      hits += expected > 0.0;
    }
  }
  EXPECT_GT(hits, 100);  // the cube fills a good part of the image
  EXPECT_EQ(frame.back_face_fraction, 0.0f);
}

TEST(OsmesaRendererTest, NormalsFaceTheCameraAndInsideViewsAreBackFaces) {
  const CameraModel camera = SmallCamera();
  const Eigen::Vector3f lo(-0.5f, -0.5f, -0.5f), hi(0.5f, 0.5f, 0.5f);
  auto renderer = Osmesa(SceneOf({BoxMesh(lo, hi, 3, SemanticClass::kBox)}));
  // Looking at the +x face head-on from x = 3: depth 2.5, normal +x.
  const Frame outside = renderer->Render(camera, LookAt(Eigen::Vector3d(3, 0, 0), Eigen::Vector3d::Zero()));
  EXPECT_NEAR(outside.depth_z.at(80, 60), 2.5, kDepthTolerance);
  EXPECT_NEAR(outside.normal.at(80, 60, 0), 1.0, kNormalTolerance);
  EXPECT_EQ(outside.back_face_fraction, 0.0f);
  // From the centre every visible face is seen from behind; the reported
  // normal still faces the camera (-x for the +x face ahead).
  const Frame inside = renderer->Render(camera, LookAt(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0)));
  EXPECT_NEAR(inside.depth_z.at(80, 60), 0.5, kDepthTolerance);
  EXPECT_NEAR(inside.normal.at(80, 60, 0), -1.0, kNormalTolerance);
  EXPECT_EQ(inside.back_face_fraction, 1.0f);
}

TEST(OsmesaRendererTest, PixelCentresSitAtIntegerCoordinates) {
  // A half-pixel square spanning u in [79.75, 80.25], v in [59.75, 60.25]
  // covers the centre of pixel (80, 60) only; sampling half a pixel off in
  // either direction, or flipping rows, would cover no pixel or another one.
  const CameraModel camera = SmallCamera();
  const float z = 2.0f;
  auto x_at = [&](double u) { return static_cast<float>((u - camera.cx) / camera.fx) * z; };
  auto y_at = [&](double v) { return static_cast<float>((v - camera.cy) / camera.fy) * z; };
  auto renderer = Osmesa(SceneOf({QuadAtZ(x_at(79.75), x_at(80.25), y_at(59.75), y_at(60.25), z, 5)}));
  const Frame frame = renderer->Render(camera, SE3d());
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const bool centre = x == 80 && y == 60;
      ASSERT_EQ(frame.instance.at(x, y), centre ? 5 : 0) << x << "," << y;
      ASSERT_EQ(frame.depth_z.at(x, y) > 0.0f, centre) << x << "," << y;
    }
  }
}

TEST(OsmesaRendererTest, BoxInTheUpperHalfAppearsInTheTopRows) {
  // Camera y points down, so y < 0 is the top of the image: v = fy y / z + cy
  // puts the front face (y in [-1.0, -0.2] at z = 3) in rows 26.2 .. 52.8,
  // and the bottom face seen from below (y = -0.2, z up to 3.5) reaches 53.8.
  const CameraModel camera = SmallCamera();
  auto renderer =
      Osmesa(SceneOf({BoxMesh({-0.5f, -1.0f, 3.0f}, {0.5f, -0.2f, 3.5f}, 9, SemanticClass::kBox)}));
  const Frame frame = renderer->Render(camera, SE3d());
  for (int y = 0; y < camera.height; ++y) {
    const bool expected = y >= 27 && y <= 53;
    EXPECT_EQ(frame.instance.at(80, y), expected ? 9 : 0) << "row " << y;
  }
}

TEST(OsmesaRendererTest, LambertPlaneUnderAPointLightHasTheClosedFormRadiance) {
  // Albedo rho facing a point light of intensity I at the camera, distance
  // d: L = rho / pi * I / d^2 (cos = 1 at the centre) + rho * ambient.
  const CameraModel camera = SmallCamera();
  Scene scene = SceneOf({QuadAtZ(-10, 10, -10, 10, 2.0f, 1)});
  scene.materials[0].base_color = {0.5f, 0.25f, 0.8f};
  Light light;
  light.type = Light::Type::kPoint;
  light.position = Eigen::Vector3f::Zero();
  light.intensity = 8.0f;
  scene.lights.push_back(light);
  RenderOptions options = RenderOptions::Preset("fast");
  options.tone_map = false;
  auto renderer = CreateRenderer("osmesa", scene, options);
  // Off the axis by angle a the plane is 2 / cos(a) away and lit at cos(a):
  // E = I cos^3(a) / 4.
  const Frame frame = renderer->Render(camera, SE3d());
  const double cos_a = 1.0 / std::hypot((80 - camera.cx) / camera.fx, (60 - camera.cy) / camera.fy, 1.0);
  for (int k = 0; k < 3; ++k) {
    const double rho = scene.materials[0].base_color[k];
    const double expected = rho / std::numbers::pi * 8.0 * std::pow(cos_a, 3) / 4.0 + rho * scene.ambient;
    EXPECT_NEAR(frame.rgb_linear.at(80, 60, k), expected, kRadianceRelTolerance * expected)
        << "channel " << k;
  }
  // tone_map = false is a clamp then sRGB: 8-bit value of the linear one.
  const double srgb = 1.055 * std::pow(std::min(frame.rgb_linear.at(80, 60, 0), 1.0f), 1.0 / 2.4) - 0.055;
  EXPECT_NEAR(frame.rgb.at(80, 60, 0), srgb * 255.0, kSrgbCodeTolerance);
}

TEST(OsmesaRendererTest, SupersampledColourKeepsExactGroundTruth) {
  const CameraModel camera = SmallCamera();
  auto renderer = Osmesa(SceneOf({QuadAtZ(-10, 10, -10, 10, 2.0f, 7)}), "quality");
  const Frame frame = renderer->Render(camera, SE3d());
  EXPECT_NEAR(frame.depth_z.at(10, 100), 2.0, kDepthTolerance);
  EXPECT_EQ(frame.instance.at(10, 100), 7);
  // Flat plane, ambient only: every MSAA sample has the same radiance.
  EXPECT_NEAR(frame.rgb_linear.at(10, 100, 0), 0.8 * 0.1, kRadianceRelTolerance);
}

TEST(OsmesaRendererTest, GtOnlySkipsColour) {
  RenderOptions options = RenderOptions::Preset("fast");
  options.gt_only = true;
  auto renderer = CreateRenderer("osmesa", SceneOf({QuadAtZ(-10, 10, -10, 10, 2.0f, 7)}), options);
  const Frame frame = renderer->Render(SmallCamera(), SE3d());
  EXPECT_TRUE(frame.rgb.empty());
  EXPECT_TRUE(frame.rgb_linear.empty());
  EXPECT_NEAR(frame.depth_z.at(0, 0), 2.0, kDepthTolerance);
}

TEST(OsmesaRendererTest, DistortedCameraIsRejected) {
  auto renderer = Osmesa(SceneOf({QuadAtZ(-10, 10, -10, 10, 2.0f, 7)}));
  CameraModel camera = SmallCamera();
  camera.distortion = DistortionModel::kRadTan;
  camera.coeffs = {-0.1, 0.01, 0.0, 0.0, 0.0};
  EXPECT_THROW(renderer->Render(camera, SE3d()), InputError);
}

}  // namespace
}  // namespace simslam
