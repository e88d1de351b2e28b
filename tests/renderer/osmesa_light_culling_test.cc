// Light culling in the rasterizer: a mesh that no light-grid cell around it
// links to a light is not lit by it (the rasterizer has no shadows, so
// without culling the light would shine through the occluder).
#include <gtest/gtest.h>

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

constexpr float kAmbient = 0.1f;
constexpr float kAlbedo = 0.5f;
// The lit value is several times this above the ambient-only one.
constexpr float kTolerance = 1e-4f;

// A point light sealed inside the unit cube, and a floor far from it in the
// camera's view: every segment from the floor to the light crosses the cube.
Scene SealedLight() {
  Scene scene = EmptyScene();
  scene.ambient = kAmbient;
  scene.materials.push_back(Matte({kAlbedo, kAlbedo, kAlbedo}));
  scene.meshes.push_back(Quad({6.f, 0.5f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, 1.f, 0, 1));
  scene.meshes.push_back(UnitCube(0, 2));
  Light point;
  point.position = {0.5f, 0.5f, 0.5f};
  point.intensity = 400.f;
  scene.lights.push_back(point);
  return scene;
}

// Radiance of the image centre, looking down at the floor.
float CentreRadiance(bool light_culling) {
  RenderOptions options = RenderOptions::Preset("fast");
  options.light_culling = light_culling;
  options.tone_map = false;
  const CameraModel camera = SmallCamera();
  const Frame frame = CreateRenderer("osmesa", SealedLight(), options)
                          ->Render(camera, LookAt({6.0, -1.0, 2.0}, {6.0, 0.5, 0.0}));
  EXPECT_EQ(frame.instance.at(camera.width / 2, camera.height / 2), 1);
  return frame.rgb_linear.at(camera.width / 2, camera.height / 2, 0);
}

TEST(OsmesaLightCullingTest, SealedLightDoesNotReachTheFloor) {
  EXPECT_NEAR(CentreRadiance(true), kAmbient * kAlbedo, kTolerance);
}

TEST(OsmesaLightCullingTest, WithoutCullingTheLightShinesThroughTheCube) {
  EXPECT_GT(CentreRadiance(false), 2.f * kAmbient * kAlbedo);
}

}  // namespace
}  // namespace simslam
