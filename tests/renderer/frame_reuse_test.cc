// Renderer::Render into a reused Frame: the result is the same bytes as a
// fresh render, whatever the frame held before (hits where the new view
// misses, colour channels before a GT-only render, another image size).
#include <gtest/gtest.h>

#include <string>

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

// A floor and a cube under a point light, seen whole from kDown and mostly
// missed (sky) from kUp.
Scene FloorAndCube() {
  Scene scene = EmptyScene();
  scene.ambient = 0.1f;
  scene.materials.push_back(Matte({0.8f, 0.8f, 0.8f}));
  scene.meshes.push_back(Quad({0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, 5.f, 0, 1, 1.f));
  scene.meshes.push_back(UnitCube(0, 2));
  Light point;
  point.position = {2.f, -1.f, 1.5f};
  point.intensity = 3.f;
  scene.lights.push_back(point);
  return scene;
}

const SE3d kDown = LookAt({2.5, -2.0, 1.6}, {0.5, 0.5, 0.3});
const SE3d kUp = LookAt({2.5, -2.0, 1.6}, {0.5, 0.5, 3.0});

void ExpectSameBytes(const Frame& a, const Frame& b) {
  EXPECT_TRUE(a.rgb == b.rgb);
  EXPECT_TRUE(a.rgb_linear == b.rgb_linear);
  EXPECT_TRUE(a.depth_z == b.depth_z);
  EXPECT_TRUE(a.range == b.range);
  EXPECT_TRUE(a.normal == b.normal);
  EXPECT_TRUE(a.instance == b.instance);
  EXPECT_TRUE(a.semantic == b.semantic);
  EXPECT_EQ(a.rays_traced, b.rays_traced);
  EXPECT_EQ(a.back_face_fraction, b.back_face_fraction);
}

class FrameReuseTest : public ::testing::TestWithParam<std::string> {};

TEST_P(FrameReuseTest, ReusedFrameMatchesAFreshRender) {
  auto renderer = CreateRenderer(GetParam(), FloorAndCube(), RenderOptions::Preset("fast"));
  Frame reused;
  renderer->Render(SmallCamera(), kDown, &reused);
  renderer->Render(SmallCamera(), kUp, &reused);
  const Frame fresh = renderer->Render(SmallCamera(), kUp);
  ASSERT_FALSE(fresh.depth_z.empty());
  ExpectSameBytes(reused, fresh);
}

TEST_P(FrameReuseTest, GtOnlyRenderClearsStaleColour) {
  RenderOptions options = RenderOptions::Preset("fast");
  Frame reused = CreateRenderer(GetParam(), FloorAndCube(), options)->Render(SmallCamera(), kDown);
  ASSERT_FALSE(reused.rgb.empty());
  options.gt_only = true;
  auto renderer = CreateRenderer(GetParam(), FloorAndCube(), options);
  renderer->Render(SmallCamera(), kDown, &reused);
  EXPECT_TRUE(reused.rgb.empty());
  EXPECT_TRUE(reused.rgb_linear.empty());
  ExpectSameBytes(reused, renderer->Render(SmallCamera(), kDown));
}

TEST_P(FrameReuseTest, ReusedFrameTakesANewImageSize) {
  auto renderer = CreateRenderer(GetParam(), FloorAndCube(), RenderOptions::Preset("fast"));
  CameraModel half = SmallCamera();
  half.width /= 2;
  half.height /= 2;
  half.fx /= 2;
  half.fy /= 2;
  half.cx /= 2;
  half.cy /= 2;
  Frame reused;
  renderer->Render(SmallCamera(), kDown, &reused);
  renderer->Render(half, kDown, &reused);
  ExpectSameBytes(reused, renderer->Render(half, kDown));
}

INSTANTIATE_TEST_SUITE_P(Backends, FrameReuseTest, ::testing::Values("embree", "osmesa"));

}  // namespace
}  // namespace simslam
