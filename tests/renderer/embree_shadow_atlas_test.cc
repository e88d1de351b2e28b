// The shadow atlas against known answers: a 0.6 m card 1 m above the floor
// under a point light 2 m up casts a shadow of exactly |x|, |y| < 0.6 m, so
// floor patches well inside it are dark, well outside lit, and those on its
// edge left to shadow rays.
#include "../../renderer/src/embree_shadow_atlas.h"

#include <gtest/gtest.h>

#include "../../renderer/src/embree_light_grid.h"
#include "../../renderer/src/embree_mesh.h"
#include "embree_test_scenes.h"

namespace simslam {
namespace {

using testing::EmptyScene;
using testing::Matte;
using testing::Quad;

constexpr float kPatch = 0.05f;
constexpr float kShadowHalfWidth = 0.6f;  // the card's half size x (light height / card distance)
// Lattice points reach 2 patches beyond a patch's corners, and patches are
// up to a patch diagonal wide: points this far from the edge get a verdict.
constexpr float kDecidedBeyond = 4.f * kPatch;

class ShadowAtlasTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = EmptyScene();
    scene_.materials.push_back(Matte({0.5f, 0.5f, 0.5f}));
    scene_.meshes.push_back(Quad({0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, 5.f, 0, 1));
    scene_.meshes.push_back(Quad({0.f, 0.f, 1.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, 0.3f, 0, 2));
    Light light;
    light.type = Light::Type::kPoint;
    light.position = {0.f, 0.f, 2.f};
    light.intensity = 5.f;
    scene_.lights.push_back(light);
    for (const Light& l : scene_.lights) lights_.emplace_back(l);

    device_ = rtcNewDevice(nullptr);
    rtc_scene_ = rtcNewScene(device_);
    for (size_t g = 0; g < scene_.meshes.size(); ++g) {
      RTCGeometry geometry = NewTriangleGeometry(device_, scene_.meshes[g]);
      rtcCommitGeometry(geometry);
      rtcAttachGeometryByID(rtc_scene_, geometry, static_cast<unsigned>(g));
      rtcReleaseGeometry(geometry);
    }
    rtcCommitScene(rtc_scene_);
    atlas_ = ShadowAtlas(rtc_scene_, ~0u, scene_, lights_, LightGrid(), false, kPatch);
  }
  void TearDown() override {
    rtcReleaseScene(rtc_scene_);
    rtcReleaseDevice(device_);
  }

  // The atlas entry of the first surface straight below (x, y, z).
  ShadowAtlas::Visibility Below(float x, float y, float z = 0.5f) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit hit{};
    hit.ray.org_x = x;
    hit.ray.org_y = y;
    hit.ray.org_z = z;
    hit.ray.dir_z = -1.f;
    hit.ray.tfar = 10.f;
    hit.ray.mask = ~0u;
    hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc_scene_, &context, &hit);
    EXPECT_NE(hit.hit.geomID, RTC_INVALID_GEOMETRY_ID);
    return atlas_.At(hit.hit.geomID, hit.hit.primID, hit.hit.u, hit.hit.v);
  }

  Scene scene_;
  std::vector<shading::LightShape> lights_;
  RTCDevice device_ = nullptr;
  RTCScene rtc_scene_ = nullptr;
  ShadowAtlas atlas_;
};

TEST_F(ShadowAtlasTest, FloorPatchesAreLitOutsideTheShadowAndDarkInside) {
  ASSERT_FALSE(atlas_.empty());
  for (const float y : {-0.31f, 0.f, 0.17f}) {
    for (float x = -2.f; x <= 2.f; x += 0.013f) {
      SCOPED_TRACE("x " + std::to_string(x) + ", y " + std::to_string(y));
      const ShadowAtlas::Visibility v = Below(x, y);
      EXPECT_FALSE(v.lit & v.dark);
      const float outside = std::abs(x) - kShadowHalfWidth;
      if (outside > kDecidedBeyond) {
        EXPECT_EQ(v.lit, 1u);
      }
      if (outside < -kDecidedBeyond) {
        EXPECT_EQ(v.dark, 1u);
      }
      // No verdict may be wrong, however close to the edge.
      if (outside < 0.f) {
        EXPECT_EQ(v.lit, 0u);
      }
      if (outside > 0.f) {
        EXPECT_EQ(v.dark, 0u);
      }
    }
  }
  // The edge itself is left to shadow rays.
  const ShadowAtlas::Visibility edge = Below(kShadowHalfWidth, 0.f);
  EXPECT_EQ(edge.lit | edge.dark, 0u);
}

// The card's top sees the light; seen from below, the floor-facing side is
// never lit by it, which shading knows from the normal, not the atlas.
TEST_F(ShadowAtlasTest, TheCardTopIsLit) {
  const ShadowAtlas::Visibility top = Below(0.1f, 0.1f, 1.5f);
  EXPECT_EQ(top.lit, 1u);
  EXPECT_EQ(top.dark, 0u);
}

// Patches pack their bits in 16-, 32- or 64-bit fields, by the number of
// lights: with n copies of the light, the bits of all n agree in every field
// width.
TEST_F(ShadowAtlasTest, EveryLightCountKeepsEachLightsBits) {
  for (const size_t n : {16u, 17u, 32u, 33u, 64u}) {
    SCOPED_TRACE("lights " + std::to_string(n));
    const std::vector<shading::LightShape> copies(n, lights_.front());
    atlas_ = ShadowAtlas(rtc_scene_, ~0u, scene_, copies, LightGrid(), false, kPatch);
    const uint64_t all = n == 64 ? ~0ull : (1ull << n) - 1;
    const ShadowAtlas::Visibility shadow = Below(0.f, 0.f), open = Below(2.f, 0.f);
    EXPECT_EQ(shadow.dark, all);
    EXPECT_EQ(shadow.lit, 0u);
    EXPECT_EQ(open.lit, all);
    EXPECT_EQ(open.dark, 0u);
  }
}

// Without a patch size, or with more lights than a mask holds, no atlas.
TEST_F(ShadowAtlasTest, NoPatchSizeOrTooManyLightsGiveNoAtlas) {
  EXPECT_TRUE(ShadowAtlas(rtc_scene_, ~0u, scene_, lights_, LightGrid(), false, 0.f).empty());
  const std::vector<shading::LightShape> many(65, lights_.front());
  EXPECT_TRUE(ShadowAtlas(rtc_scene_, ~0u, scene_, many, LightGrid(), false, kPatch).empty());
}

}  // namespace
}  // namespace simslam
