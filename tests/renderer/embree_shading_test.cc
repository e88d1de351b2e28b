// RGB of the Embree backend against known answers: the radiance of a lit
// Lambertian plane, emission, texture mip selection by distance, the sRGB
// and tone curves, and soft shadows from area lights.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "../../renderer/src/shading.h"
#include "embree_test_scenes.h"
#include "simslam/core/pose.h"
#include "simslam/renderer/renderer.h"

namespace simslam {
namespace {

using testing::EmptyScene;
using testing::Matte;
using testing::Quad;
using testing::SmallCamera;

constexpr double kRadianceRelTol = 1e-4;  // float shading arithmetic
// Jittered supersamples see the cos^3 falloff across the pixel:
// 1.5 * (0.5 px / fx)^2 = 2.3e-4 at fx = 40.
constexpr double kSupersampleRelTol = 5e-4;
constexpr double kCurveTol = 1e-5;  // float evaluation of the transfer curves

// The camera at the origin looking along +x at a wall 2 m away (front face
// towards the camera) of the given material.
Scene WallScene(const Material& material) {
  Scene scene = EmptyScene();
  scene.materials.push_back(material);
  scene.meshes.push_back(Quad({2.f, 0.f, 0.f}, {0.f, -1.f, 0.f}, {0.f, 0.f, 1.f}, 50.f, 0, 1));
  return scene;
}
SE3d FacingWallPose() { return LookAt({0.0, 0.0, 0.0}, {2.0, 0.0, 0.0}); }

// Convention: Lambert diffuse is albedo / pi and a point light of intensity I
// delivers irradiance I cos / d^2, so the on-axis pixel reads
// exposure * albedo / pi * I / d^2.
TEST(EmbreeShadingTest, PointLightOnLambertianPlaneGivesAlbedoOverPiTimesIOverDSquared) {
  const float albedo = 0.5f, intensity = 10.f, distance = 2.f, exposure = 1.5f;
  Scene scene = WallScene(Matte({albedo, albedo, albedo}));
  Light light;
  light.type = Light::Type::kPoint;
  light.position = Eigen::Vector3f::Zero();
  light.intensity = intensity;
  scene.lights.push_back(light);
  const double expected = exposure * albedo / std::numbers::pi * intensity / (distance * distance);
  for (const char* preset : {"fast", "quality"}) {
    RenderOptions options = RenderOptions::Preset(preset);
    options.exposure = exposure;
    const Frame frame = CreateRenderer("embree", scene, options)->Render(SmallCamera(), FacingWallPose());
    const double tol = (options.samples_per_pixel == 1 ? kRadianceRelTol : kSupersampleRelTol) * expected;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(frame.rgb_linear.at(32, 24, k), expected, tol) << preset;
    const uint8_t srgb = shading::LinearToSrgbByte(shading::FilmicToneCurve(frame.rgb_linear.at(32, 24, 0)));
    EXPECT_EQ(frame.rgb.at(32, 24, 0), srgb);
  }
}

TEST(EmbreeShadingTest, EmissionAndAmbientAddUp) {
  Material material = Matte({0.4f, 0.5f, 0.6f});
  material.emission = {0.3f, 0.2f, 0.1f};
  Scene scene = WallScene(material);
  scene.ambient = 0.5f;
  // Open space in front of the wall: ambient occlusion rays all escape.
  const Frame frame = CreateRenderer("embree", scene, RenderOptions::Preset("quality"))
                          ->Render(SmallCamera(), FacingWallPose());
  const Eigen::Vector3f expected = material.emission + scene.ambient * material.base_color;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(frame.rgb_linear.at(10, 40, k), expected[k], kRadianceRelTol);
}

TEST(EmbreeShadingTest, ToneAndSrgbCurvesHitKnownValues) {
  EXPECT_EQ(shading::FilmicToneCurve(0.f), 0.f);
  EXPECT_NEAR(shading::FilmicToneCurve(1.f), 2.54 / 3.16, kCurveTol);
  EXPECT_NEAR(shading::FilmicToneCurve(0.18f),
              0.18 * (2.51 * 0.18 + 0.03) / (0.18 * (2.43 * 0.18 + 0.59) + 0.14), kCurveTol);
  EXPECT_EQ(shading::FilmicToneCurve(100.f), 1.f);
  EXPECT_NEAR(shading::LinearToSrgb(0.5f), 0.735357, kCurveTol);
  EXPECT_NEAR(shading::LinearToSrgb(0.001f), 0.01292, kCurveTol);
  EXPECT_NEAR(shading::SrgbToLinear(0.5f), 0.214041, kCurveTol);
  EXPECT_NEAR(shading::SrgbToLinear(0.02f), 0.02 / 12.92, kCurveTol);
  EXPECT_EQ(shading::LinearToSrgbByte(0.5f), 188);
  EXPECT_EQ(shading::LinearToSrgbByte(0.2f), 124);
  EXPECT_EQ(shading::LinearToSrgbByte(-1.f), 0);
  EXPECT_EQ(shading::LinearToSrgbByte(std::nanf("")), 0);
  EXPECT_EQ(shading::LinearToSrgbByte(2.f), 255);
  // Decoding then encoding every 8-bit value gives it back.
  for (int b = 0; b < 256; ++b) {
    EXPECT_EQ(shading::LinearToSrgbByte(shading::SrgbByteToLinear(static_cast<uint8_t>(b))), b);
  }
  // Across [0, 1] the encoder is the exact curve (in double) rounded to the
  // nearest code: every float near each code boundary, and a sweep.
  const auto exact = [](float x) {
    const double c = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(static_cast<double>(x), 1.0 / 2.4) - 0.055;
    return static_cast<int>(std::lround(255.0 * c));
  };
  for (int k = 1; k < 256; ++k) {
    // The linear value where the curve crosses code k - 0.5.
    const double srgb = (k - 0.5) / 255.0;
    const double boundary = srgb <= 0.04045 ? srgb / 12.92 : std::pow((srgb + 0.055) / 1.055, 2.4);
    float x = std::nextafter(static_cast<float>(boundary), 0.f);
    for (int step = 0; step < 8; ++step, x = std::nextafter(x, 2.f))
      ASSERT_EQ(shading::LinearToSrgbByte(x), exact(x)) << x;
  }
  for (int i = 0; i <= 100000; ++i) {
    const float x = static_cast<float>(i) / 100000.f;
    ASSERT_EQ(shading::LinearToSrgbByte(x), exact(x)) << x;
  }
  // 16 at a time, out-of-range values clamped (NaN to 0).
  std::vector<float> values = {std::nanf(""), -1.f, 0.f, 1.f, 2.f, 1e-30f, 0.99999994f};
  for (int i = 0; i < 100000; ++i) values.push_back(static_cast<float>(i) / 99999.f * 1.2f - 0.1f);
  while (values.size() % 16 != 0) values.push_back(0.5f);
  for (size_t i = 0; i < values.size(); i += 16) {
    uint8_t codes[16];
    shading::LinearToSrgbBytes(shading::Lanes<16>(&values[i], std::experimental::element_aligned), codes);
    for (int k = 0; k < 16; ++k) {
      const float x = values[i + k];
      ASSERT_EQ(codes[k], std::isnan(x) ? 0 : exact(std::clamp(x, 0.f, 1.f))) << x;
    }
  }
}

// Normal incidence and normal light: GGX D = 1 / (pi alpha^2), Smith
// V = 1 / 4, Fresnel = f0, so BRDF * cos = albedo / pi + f0 / (4 pi alpha^2).
TEST(EmbreeShadingTest, BrdfAtNormalIncidenceHasTheClosedForm) {
  const Eigen::Vector3f z = Eigen::Vector3f::UnitZ();
  const shading::SurfaceParams surface = shading::MakeSurface({0.5f, 0.25f, 0.125f}, 0.5f, 0.04f);
  const double alpha = 0.25;  // roughness^2
  const Eigen::Vector3f value = shading::BrdfCos(surface, z, z, z);
  const Eigen::Vector3f albedo(0.5f, 0.25f, 0.125f);
  for (int k = 0; k < 3; ++k) {
    const double expected = albedo[k] / std::numbers::pi + 0.04 / (4.0 * std::numbers::pi * alpha * alpha);
    EXPECT_NEAR(value[k], expected, kRadianceRelTol * expected);
  }
  // Light from behind the surface reflects nothing.
  EXPECT_EQ(shading::BrdfCos(surface, z, z, -z), Eigen::Vector3f::Zero());
}

TEST(EmbreeShadingTest, Log2MatchesTheLibraryFromTexelsToMegatexels) {
  constexpr double kLog2Tol = 3e-5;  // the mantissa polynomial's fit
  using Lanes4 = shading::Lanes<4>;
  double worst = 0.0;
  for (double x = 1e-8; x < 1e7; x *= 1.0173) {
    const float xs[4] = {static_cast<float>(x), static_cast<float>(x * 1.25), static_cast<float>(x * 1.5),
                         static_cast<float>(x * 1.999)};
    const Lanes4 log2 = shading::Log2(Lanes4(xs, std::experimental::element_aligned));
    for (int i = 0; i < 4; ++i)
      worst = std::max(worst, std::abs(log2[i] - std::log2(static_cast<double>(xs[i]))));
  }
  EXPECT_LT(worst, kLog2Tol);
  // Powers of two are exact, so mip levels switch where they should.
  for (const float x : {0.125f, 1.f, 2.f, 1024.f}) EXPECT_EQ(shading::Log2(Lanes4(x))[0], std::log2(x));
}

TEST(EmbreeShadingTest, ToneMapOffClampsLinearValues) {
  Scene scene = WallScene(Matte({0.5f, 0.5f, 0.5f}));
  scene.ambient = 4.f;  // radiance 2: clipped to white without the curve
  RenderOptions options = RenderOptions::Preset("fast");
  options.tone_map = false;
  const Frame frame = CreateRenderer("embree", scene, options)->Render(SmallCamera(), FacingWallPose());
  EXPECT_EQ(frame.rgb.at(5, 5, 0), 255);
  scene.ambient = 0.4f;  // radiance 0.2 -> sRGB 124 with no curve
  const Frame dim = CreateRenderer("embree", scene, options)->Render(SmallCamera(), FacingWallPose());
  EXPECT_EQ(dim.rgb.at(5, 5, 0), 124);
}

// A one-texel black/white checkerboard under pure ambient light: near, each
// pixel resolves texels; far, the mip chain averages them to the linear mean
// 0.5 (averaging sRGB codes would give 0.21, and point-sampling level 0 would
// alias with the near image's variance).
TEST(EmbreeShadingTest, MipMapsAverageADistantCheckerboardAndKeepANearOneSharp) {
  constexpr int kTexels = 64;
  constexpr double kFarMeanTol = 0.02;
  constexpr double kFarVarianceMax = 1e-3;
  // Bilinear magnification of a checker is 0.5 + 0.5 tri(x) tri(y) with
  // triangle waves in [-1, 1]: variance 0.25 / 9 = 0.028.
  constexpr double kNearVarianceMin = 0.02;
  Texture texture;
  texture.name = "checker";
  texture.image = ImageRgb8(kTexels, kTexels, 3);
  for (int y = 0; y < kTexels; ++y) {
    for (int x = 0; x < kTexels; ++x) {
      for (int k = 0; k < 3; ++k) texture.image.at(x, y, k) = (x + y) % 2 ? 255 : 0;
    }
  }
  const auto render_at = [&](float distance, float texels_per_metre) {
    Scene scene = EmptyScene();
    scene.ambient = 1.f;
    Material material = Matte({1.f, 1.f, 1.f});
    material.texture = 0;
    scene.materials.push_back(material);
    scene.textures.push_back(texture);
    const float half_size = 50.f;
    const float repeat = 2.f * half_size * texels_per_metre / kTexels;
    scene.meshes.push_back(
        Quad({distance, 0.f, 0.f}, {0.f, -1.f, 0.f}, {0.f, 0.f, 1.f}, half_size, 0, 1, repeat));
    return CreateRenderer("embree", scene, RenderOptions::Preset("fast"))
        ->Render(SmallCamera(), FacingWallPose());
  };
  const auto stats = [](const Frame& frame) {
    double sum = 0.0, sum2 = 0.0;
    const int n = frame.rgb_linear.width * frame.rgb_linear.height;
    for (int i = 0; i < n; ++i) {
      const double v = frame.rgb_linear.data[3 * i];
      sum += v;
      sum2 += v * v;
    }
    const double mean = sum / n;
    return std::pair{mean, sum2 / n - mean * mean};
  };
  // Near: 1 m away, 40 px per metre on the wall at fx = 40 and 4 texels per
  // metre: 10 px per texel.
  const double near_variance = stats(render_at(1.f, 4.f)).second;
  EXPECT_GT(near_variance, kNearVarianceMin);
  // Far: 8 m away, 5 px per metre and 200 texels per metre: 40 texels per px.
  const auto [far_mean, far_variance] = stats(render_at(8.f, 200.f));
  EXPECT_NEAR(far_mean, 0.5, kFarMeanTol);
  EXPECT_LT(far_variance, kFarVarianceMax);
}

// Most packets lie on one triangle, and shading reads that triangle once for
// all 16 lanes; packets over several triangles read each lane's own. The
// same textured, vertex-coloured wall under a point light, as 2 triangles
// (every packet on one) and as a 37x37 grid of cells that do not line up
// with the 4x4 pixel blocks (most packets over several), must look alike:
// only the float rounding of the interpolation differs.
TEST(EmbreeShadingTest, PacketsOnOneTriangleShadeAsPacketsOverMany) {
  constexpr double kPathRelTol = 1e-3;
  constexpr int kCells = 37;
  constexpr float kHalfSize = 2.5f, kRepeat = 5.f;  // the wall fills the view
  Texture texture;
  texture.name = "noise";
  texture.image = ImageRgb8(16, 16, 3);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      for (int k = 0; k < 3; ++k)
        texture.image.at(x, y, k) = static_cast<uint8_t>((x * 37 + y * 91 + k * 53) % 256);
    }
  }
  const auto render = [&](const Mesh& wall) {
    Scene scene = EmptyScene();
    Material material = Matte({1.f, 1.f, 1.f});
    material.texture = 0;
    material.specular = 0.5f;
    material.roughness = 0.4f;
    scene.materials.push_back(material);
    scene.textures.push_back(texture);
    scene.meshes.push_back(wall);
    scene.meshes.back().colors.assign(wall.positions.size(), {200, 150, 90});
    Light light;
    light.type = Light::Type::kPoint;
    light.position = {1.f, 0.3f, 0.2f};
    light.intensity = 2.f;
    scene.lights.push_back(light);
    return CreateRenderer("embree", scene, RenderOptions::Preset("fast"))
        ->Render(SmallCamera(), FacingWallPose());
  };
  const Mesh quad = Quad({2.f, 0.f, 0.f}, {0.f, -1.f, 0.f}, {0.f, 0.f, 1.f}, kHalfSize, 0, 1, kRepeat);
  ASSERT_EQ(quad.triangles.size(), 2u);
  Mesh grid = quad;
  grid.positions.clear();
  grid.uvs.clear();
  grid.triangles.clear();
  for (int j = 0; j <= kCells; ++j) {
    for (int i = 0; i <= kCells; ++i) {
      const float a = static_cast<float>(i) / kCells, b = static_cast<float>(j) / kCells;
      grid.positions.push_back((1.f - a) * (1.f - b) * quad.positions[0] + a * (1.f - b) * quad.positions[1] +
                               a * b * quad.positions[2] + (1.f - a) * b * quad.positions[3]);
      grid.uvs.emplace_back(a * kRepeat, b * kRepeat);
    }
  }
  for (int j = 0; j < kCells; ++j) {
    for (int i = 0; i < kCells; ++i) {
      const int v0 = j * (kCells + 1) + i, v1 = v0 + 1, v2 = v1 + kCells + 1, v3 = v0 + kCells + 1;
      grid.triangles.push_back({v0, v1, v2});
      grid.triangles.push_back({v0, v2, v3});
    }
  }
  const Frame one = render(quad), many = render(grid);
  double worst = 0.0;
  for (size_t i = 0; i < one.rgb_linear.data.size(); ++i) {
    const double a = one.rgb_linear.data[i], b = many.rgb_linear.data[i];
    worst = std::max(worst, std::abs(a - b) / std::max(a, 1e-3));
  }
  EXPECT_LT(worst, kPathRelTol);
}

// A 0.6 m card 1 m above the floor under a 0.6 m area light 2 m up: the
// penumbra spans 0.3 m < |x| < 0.9 m. One light sample (the centre) gives a
// hard shadow, so each floor pixel is either fully lit or black; 16 samples
// give partial values there. Measured as the ratio to the same render
// without the card (same seed, so the same light samples).
TEST(EmbreeShadingTest, AreaLightSamplesSoftenTheShadowEdge) {
  constexpr double kHardTol = 1e-6;
  constexpr int kMinPenumbraPixels = 50;
  Scene scene = EmptyScene();
  scene.materials.push_back(Matte({0.5f, 0.5f, 0.5f}));
  scene.meshes.push_back(Quad({0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, 20.f, 0, 1));
  Light light;
  light.type = Light::Type::kArea;
  light.position = {0.f, 0.f, 2.f};
  light.direction = {0.f, 0.f, -1.f};
  light.area_u = {0.3f, 0.f, 0.f};
  light.area_v = {0.f, 0.3f, 0.f};
  light.intensity = 5.f;
  scene.lights.push_back(light);
  Scene with_card = scene;
  with_card.meshes.push_back(Quad({0.f, 0.f, 1.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, 0.3f, 0, 2));
  // Looking straight down from 0.9 m (under the card) at x = 0.9: image rows
  // span x in [0.39, 1.41], across the hard edge (0.6) and the penumbra.
  const SE3d T_world_camera = LookAt({0.9, 0.0, 0.9}, {0.9, 0.0, 0.0});
  const auto ratios = [&](int samples) {
    RenderOptions options = RenderOptions::Preset("fast");
    options.area_light_samples = samples;
    const Frame open = CreateRenderer("embree", scene, options)->Render(SmallCamera(), T_world_camera);
    const Frame shadowed =
        CreateRenderer("embree", with_card, options)->Render(SmallCamera(), T_world_camera);
    std::vector<double> out;
    for (int y = 0; y < open.rgb_linear.height; ++y) {
      for (int x = 0; x < open.rgb_linear.width; ++x) {
        if (shadowed.instance.at(x, y) != 1) continue;
        out.push_back(shadowed.rgb_linear.at(x, y, 0) / open.rgb_linear.at(x, y, 0));
      }
    }
    return out;
  };
  int hard_shadowed = 0;
  for (const double r : ratios(1)) {
    EXPECT_TRUE(std::abs(r) < kHardTol || std::abs(r - 1.0) < kHardTol) << r;
    hard_shadowed += r < 0.5;
  }
  EXPECT_GT(hard_shadowed, kMinPenumbraPixels);
  int partial = 0;
  for (const double r : ratios(16)) partial += r > 0.05 && r < 0.95;
  EXPECT_GT(partial, kMinPenumbraPixels);
}

}  // namespace
}  // namespace simslam
