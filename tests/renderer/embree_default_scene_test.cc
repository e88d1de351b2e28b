// The Embree backend on the procedural default apartment: back-projected
// depth lands on the mesh (checked against a brute-force ray cast in double
// precision, independent of Embree), and light culling and the shadow atlas
// change (almost) no pixel.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "simslam/core/pose.h"
#include "simslam/renderer/renderer.h"
#include "simslam/scenes/scene_config.h"

namespace simslam {
namespace {

constexpr double kSurfaceTol = 1e-3;        // metres: back-projected point to the true hit
constexpr double kMinOnSurface = 0.999;     // share of pixels within kSurfaceTol
constexpr int kPixelStride = 4;             // brute force on every 4th pixel per axis
constexpr double kMinCullingExact = 0.999;  // share of pixels culling leaves bit-identical
// Share of pixels the shadow atlas leaves bit-identical, and the mean
// |difference| of linear radiance it may cause. Hard shadows: only shadow
// features narrower than a patch can be lost. Soft shadows: a patch that sees
// the centre and corners of an area light counts as seeing all of it, so
// penumbrae cast through gaps smaller than the light (door frames) may be
// missed, by about a percent of the pixel's radiance.
constexpr double kMinAtlasExactHard = 0.999;
constexpr double kMinAtlasExactSoft = 0.9;
constexpr double kMaxAtlasMeanDiff = 1e-3;

const Scene& Apartment() {
  static const Scene scene = DefaultScene();
  return scene;
}

// 1.2 m high near a corner of a room, looking across it.
SE3d RoomView(const Room& room) {
  const Eigen::Vector2d lo = room.min.cast<double>(), hi = room.max.cast<double>();
  const Eigen::Vector2d from = lo + 0.15 * (hi - lo), to = lo + 0.9 * (hi - lo);
  return LookAt({from.x(), from.y(), 1.2}, {to.x(), to.y(), 0.9});
}

SE3d LivingRoomView(const Scene& scene) {
  const auto it = std::find_if(scene.rooms.begin(), scene.rooms.end(),
                               [](const Room& room) { return room.name == "living"; });
  return RoomView(it != scene.rooms.end() ? *it : scene.rooms.front());
}

// Nearest ray-triangle hit over the whole scene (Moller-Trumbore, double).
std::optional<double> BruteForceHit(const Scene& scene, const Eigen::Vector3d& origin,
                                    const Eigen::Vector3d& dir) {
  double best = std::numeric_limits<double>::infinity();
  for (const Mesh& mesh : scene.meshes) {
    for (const Eigen::Vector3i& tri : mesh.triangles) {
      const Eigen::Vector3d a = mesh.positions[tri[0]].cast<double>();
      const Eigen::Vector3d e1 = mesh.positions[tri[1]].cast<double>() - a;
      const Eigen::Vector3d e2 = mesh.positions[tri[2]].cast<double>() - a;
      const Eigen::Vector3d p = dir.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-15) continue;
      const Eigen::Vector3d s = origin - a;
      const double u = s.dot(p) / det;
      if (u < 0.0 || u > 1.0) continue;
      const Eigen::Vector3d q = s.cross(e1);
      const double v = dir.dot(q) / det;
      if (v < 0.0 || u + v > 1.0) continue;
      const double t = e2.dot(q) / det;
      if (t > 0.0 && t < best) best = t;
    }
  }
  if (!std::isfinite(best)) return std::nullopt;
  return best;
}

TEST(EmbreeDefaultSceneTest, BackProjectedDepthLandsOnTheMesh) {
  const Scene& scene = Apartment();
  RenderOptions options = RenderOptions::Preset("fast");
  options.gt_only = true;
  const CameraModel camera;  // 640x480
  const SE3d T_world_camera = LivingRoomView(scene);
  const Frame frame = CreateRenderer("embree", scene, options)->Render(camera, T_world_camera);
  int checked = 0, on_surface = 0;
  for (int y = 0; y < camera.height; y += kPixelStride) {
    for (int x = 0; x < camera.width; x += kPixelStride) {
      const Eigen::Vector3d ray_camera = camera.Unproject(Eigen::Vector2d(x, y));
      const Eigen::Vector3d dir = (T_world_camera.rotation() * ray_camera).normalized();
      const auto t = BruteForceHit(scene, T_world_camera.translation(), dir);
      ++checked;
      if (!t) {
        on_surface += frame.depth_z.at(x, y) == 0.f;
        continue;
      }
      const Eigen::Vector3d p_world = T_world_camera * (frame.depth_z.at(x, y) * ray_camera);
      const Eigen::Vector3d truth = T_world_camera.translation() + *t * dir;
      on_surface += (p_world - truth).norm() < kSurfaceTol;
    }
  }
  EXPECT_GE(static_cast<double>(on_surface) / checked, kMinOnSurface) << on_surface << " of " << checked;
  // The view is inside a room: every pixel hits something.
  EXPECT_EQ(std::count(frame.depth_z.data.begin(), frame.depth_z.data.end(), 0.f), 0);
  EXPECT_LT(frame.back_face_fraction, 0.01f);
}

// The culling grid must be conservative: a light it skips would have been
// occluded anyway, so the image is the reference image.
TEST(EmbreeDefaultSceneTest, LightCullingLeavesTheImageAsTheReference) {
  const Scene& scene = Apartment();
  CameraModel camera = CameraModel::FromHfov(160, 120, 1.2);
  const SE3d T_world_camera = LivingRoomView(scene);
  RenderOptions options = RenderOptions::Preset("fast");
  options.shadow_patch_size = 0.f;  // the atlas would take the shadow rays culling saves
  const Frame culled = CreateRenderer("embree", scene, options)->Render(camera, T_world_camera);
  options.light_culling = false;
  const Frame reference = CreateRenderer("embree", scene, options)->Render(camera, T_world_camera);
  EXPECT_LT(culled.rays_traced, reference.rays_traced);
  int exact = 0;
  const int pixels = camera.width * camera.height;
  for (int i = 0; i < pixels; ++i) {
    exact += culled.rgb_linear.data[3 * i] == reference.rgb_linear.data[3 * i] &&
             culled.rgb_linear.data[3 * i + 1] == reference.rgb_linear.data[3 * i + 1] &&
             culled.rgb_linear.data[3 * i + 2] == reference.rgb_linear.data[3 * i + 2];
  }
  EXPECT_GE(static_cast<double>(exact) / pixels, kMinCullingExact) << exact << " of " << pixels;
}

// The atlas against a shadow ray for every light sample, from a corner of
// every room, with hard shadows (fast) and with soft area-light shadows.
TEST(EmbreeDefaultSceneTest, ShadowAtlasMatchesTracedShadows) {
  const Scene& scene = Apartment();
  const CameraModel camera = CameraModel::FromHfov(160, 120, 1.2);
  uint64_t atlas_rays = 0, reference_rays = 0;
  for (const int area_samples : {1, 4}) {
    RenderOptions options = RenderOptions::Preset("fast");
    options.area_light_samples = area_samples;
    const auto atlas = CreateRenderer("embree", scene, options);
    options.shadow_patch_size = 0.f;
    const auto reference = CreateRenderer("embree", scene, options);
    for (const Room& room : scene.rooms) {
      SCOPED_TRACE(room.name + ", area_light_samples " + std::to_string(area_samples));
      const Frame a = atlas->Render(camera, RoomView(room));
      const Frame r = reference->Render(camera, RoomView(room));
      EXPECT_LE(a.rays_traced, r.rays_traced);
      atlas_rays += a.rays_traced;
      reference_rays += r.rays_traced;
      int exact = 0;
      double diff = 0.0;
      const int pixels = camera.width * camera.height;
      for (int i = 0; i < pixels; ++i) {
        bool same = true;
        for (int k = 0; k < 3; ++k) {
          same &= a.rgb_linear.data[3 * i + k] == r.rgb_linear.data[3 * i + k];
          diff += std::abs(a.rgb_linear.data[3 * i + k] - r.rgb_linear.data[3 * i + k]);
        }
        exact += same;
      }
      EXPECT_GE(static_cast<double>(exact) / pixels,
                area_samples == 1 ? kMinAtlasExactHard : kMinAtlasExactSoft)
          << exact << " of " << pixels;
      EXPECT_LE(diff / (3.0 * pixels), kMaxAtlasMeanDiff);
    }
  }
  EXPECT_LT(atlas_rays, reference_rays);
}

}  // namespace
}  // namespace simslam
