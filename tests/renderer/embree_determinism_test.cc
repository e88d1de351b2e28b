// Determinism of the Embree backend: the same scene, pose and seed give the
// same bytes on every call and with one or two threads; the seed matters.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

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

// Everything the sampler touches: a textured floor, a cube casting soft
// shadows from an area light, a point light, ambient occlusion, jitter.
Scene BusyScene() {
  Scene scene = EmptyScene();
  scene.ambient = 0.2f;
  Texture texture;
  texture.name = "noise";
  texture.image = ImageRgb8(16, 16, 3);
  for (size_t i = 0; i < texture.image.data.size(); ++i)
    texture.image.data[i] = static_cast<uint8_t>(i * 37 % 251);
  scene.textures.push_back(texture);
  Material floor = Matte({0.8f, 0.8f, 0.8f});
  floor.texture = 0;
  scene.materials.push_back(floor);
  Material shiny = Matte({0.3f, 0.5f, 0.7f});
  shiny.specular = 0.04f;
  shiny.roughness = 0.3f;
  scene.materials.push_back(shiny);
  scene.meshes.push_back(Quad({0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, 5.f, 0, 1, 8.f));
  scene.meshes.push_back(UnitCube(1, 2));
  Light area;
  area.type = Light::Type::kArea;
  area.position = {0.5f, 0.5f, 2.5f};
  area.area_u = {0.4f, 0.f, 0.f};
  area.area_v = {0.f, 0.4f, 0.f};
  area.intensity = 8.f;
  scene.lights.push_back(area);
  Light point;
  point.position = {2.f, -1.f, 1.5f};
  point.intensity = 3.f;
  scene.lights.push_back(point);
  return scene;
}

const SE3d kPose = LookAt({2.5, -2.0, 1.6}, {0.5, 0.5, 0.3});

Frame RenderBusy(uint64_t seed) {
  RenderOptions options = RenderOptions::Preset("quality");
  options.seed = seed;
  return CreateRenderer("embree", BusyScene(), options)->Render(SmallCamera(), kPose);
}

void ExpectSameBytes(const Frame& a, const Frame& b) {
  EXPECT_TRUE(a.rgb == b.rgb);
  EXPECT_TRUE(a.rgb_linear == b.rgb_linear);
  EXPECT_TRUE(a.depth_z == b.depth_z);
  EXPECT_TRUE(a.range == b.range);
  EXPECT_TRUE(a.normal == b.normal);
  EXPECT_TRUE(a.instance == b.instance);
  EXPECT_TRUE(a.semantic == b.semantic);
  EXPECT_EQ(a.rays_traced, b.rays_traced);
}

TEST(EmbreeDeterminismTest, SameSeedSameBytesOnRepeatedRenders) {
  auto renderer = CreateRenderer("embree", BusyScene(), RenderOptions::Preset("quality"));
  const Frame first = renderer->Render(SmallCamera(), kPose);
  const Frame second = renderer->Render(SmallCamera(), kPose);
  ExpectSameBytes(first, second);
  ExpectSameBytes(first, RenderBusy(0));
}

TEST(EmbreeDeterminismTest, OneAndTwoThreadsGiveTheSameBytes) {
  Frame single, dual;
  {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
    single = RenderBusy(5);
  }
  {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, 2);
    dual = RenderBusy(5);
  }
  ExpectSameBytes(single, dual);
}

TEST(EmbreeDeterminismTest, AnotherSeedChangesTheSamplesButNotTheGroundTruth) {
  const Frame a = RenderBusy(1), b = RenderBusy(2);
  EXPECT_FALSE(a.rgb_linear == b.rgb_linear);
  EXPECT_TRUE(a.depth_z == b.depth_z);
  EXPECT_TRUE(a.normal == b.normal);
  EXPECT_TRUE(a.instance == b.instance);
}

}  // namespace
}  // namespace simslam
