// Render option presets and validation, and the errors CreateRenderer and
// Render report for bad names, options and cameras.
#include <gtest/gtest.h>

#include <cmath>

#include "embree_test_scenes.h"
#include "simslam/core/error.h"
#include "simslam/core/pose.h"
#include "simslam/renderer/renderer.h"

namespace simslam {
namespace {

TEST(EmbreeOptionsTest, PresetsSetSamplingBudgets) {
  const RenderOptions fast = RenderOptions::Preset("fast");
  EXPECT_EQ(fast.preset, "fast");
  EXPECT_EQ(fast.samples_per_pixel, 1);
  EXPECT_EQ(fast.area_light_samples, 1);
  EXPECT_EQ(fast.ao_samples, 0);
  EXPECT_TRUE(fast.IsValid(nullptr));
  const RenderOptions quality = RenderOptions::Preset("quality");
  EXPECT_EQ(quality.preset, "quality");
  EXPECT_GE(quality.samples_per_pixel, 4);
  EXPECT_GE(quality.area_light_samples, 4);
  EXPECT_GT(quality.ao_samples, 0);
  EXPECT_TRUE(quality.IsValid(nullptr));
  EXPECT_THROW(RenderOptions::Preset("ultra"), InputError);
}

TEST(EmbreeOptionsTest, IsValidRejectsOutOfRangeFieldsWithTheirName) {
  const auto why_invalid = [](auto mutate) {
    RenderOptions options;
    mutate(options);
    std::string why;
    EXPECT_FALSE(options.IsValid(&why));
    return why;
  };
  EXPECT_NE(why_invalid([](RenderOptions& o) { o.samples_per_pixel = 0; }).find("samples_per_pixel"),
            std::string::npos);
  EXPECT_NE(why_invalid([](RenderOptions& o) { o.area_light_samples = 0; }).find("area_light_samples"),
            std::string::npos);
  EXPECT_NE(why_invalid([](RenderOptions& o) { o.ao_samples = -1; }).find("ao_samples"), std::string::npos);
  EXPECT_NE(why_invalid([](RenderOptions& o) { o.ao_distance = 0.f; }).find("ao_distance"),
            std::string::npos);
  EXPECT_NE(why_invalid([](RenderOptions& o) { o.exposure = std::nanf(""); }).find("exposure"),
            std::string::npos);
  EXPECT_NE(why_invalid([](RenderOptions& o) { o.band_rows = 0; }).find("band_rows"), std::string::npos);
  EXPECT_NE(why_invalid([](RenderOptions& o) { o.preset = "ultra"; }).find("preset"), std::string::npos);
}

TEST(EmbreeOptionsTest, CreateRendererRejectsUnknownNamesAndInvalidOptions) {
  Scene scene = testing::EmptyScene();
  scene.materials.push_back(testing::Matte({0.5f, 0.5f, 0.5f}));
  EXPECT_THROW(CreateRenderer("povray", scene, RenderOptions{}), InputError);
  RenderOptions bad;
  bad.samples_per_pixel = -3;
  EXPECT_THROW(CreateRenderer("embree", scene, bad), InputError);
  Scene broken = scene;
  broken.meshes.push_back(testing::UnitCube(/*material=*/5, 1));
  EXPECT_THROW(CreateRenderer("embree", broken, RenderOptions{}), InputError);
  EXPECT_EQ(CreateRenderer("embree", scene, RenderOptions{})->name(), "embree");
}

TEST(EmbreeOptionsTest, RenderRejectsAnInvalidCamera) {
  Scene scene = testing::EmptyScene();
  scene.materials.push_back(testing::Matte({0.5f, 0.5f, 0.5f}));
  auto renderer = CreateRenderer("embree", scene, RenderOptions::Preset("fast"));
  CameraModel camera = testing::SmallCamera();
  camera.fx = -1.0;
  EXPECT_THROW(renderer->Render(camera, SE3d()), InputError);
}

TEST(EmbreeOptionsTest, BandHeightsThatDoNotDivideTheImageCoverEveryPixel) {
  Scene scene = testing::EmptyScene();
  scene.materials.push_back(testing::Matte({0.5f, 0.5f, 0.5f}));
  scene.meshes.push_back(testing::Quad({0.f, 0.f, 3.f}, {1.f, 0.f, 0.f}, {0.f, -1.f, 0.f}, 50.f, 0, 4));
  for (const int rows : {1, 7, 16, 100}) {
    RenderOptions options = RenderOptions::Preset("fast");
    options.band_rows = rows;
    const Frame frame = CreateRenderer("embree", scene, options)->Render(testing::SmallCamera(), SE3d());
    for (const uint16_t id : frame.instance.data) ASSERT_EQ(id, 4) << "band_rows " << rows;
  }
}

}  // namespace
}  // namespace simslam
