// Depth providers by name: gt/sensor pass the sequence's depth through, mono
// follows the focal-length rule, and the guided filter keeps edges.
#include "simslam/depth/depth_provider.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_support.h"

namespace simslam {
namespace {

// Float arithmetic of exp(y) * f / f_ref: a few ulps.
constexpr double kRelativeTolerance = 1e-5;

const std::string kModel = std::string(SIMSLAM_SOURCE_DIR) + "/depth/models/fastdepth_sim.onnx";

CameraModel Camera(int w, int h, double f) {
  CameraModel c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = (w - 1) / 2.0;
  c.cy = (h - 1) / 2.0;
  return c;
}

// A room-like test card: a bright left wall, a darker right one, a floor.
ImageRgb8 TestImage(int w, int h) {
  ImageRgb8 rgb(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint8_t v = y > 2 * h / 3 ? 90 : (x < w / 2 ? 200 : 140);
      for (int c = 0; c < 3; ++c) rgb.at(x, y, c) = static_cast<uint8_t>(v + 10 * c + (x * 7 + y * 3) % 9);
    }
  }
  return rgb;
}

TEST(DepthProvider, SequenceSourcesPassTheDepthThrough) {
  const CameraModel camera = Camera(8, 6, 5.0);
  ImageF32 depth(8, 6, 1, 2.5f);
  depth.at(3, 2) = 0.0f;
  for (const char* name : {"gt", "sensor"}) {
    const auto provider = CreateDepthProvider(name, camera);
    EXPECT_STREQ(provider->Name(), name);
    EXPECT_TRUE(provider->UsesSequenceDepth());
    EXPECT_EQ(provider->Depth(ImageRgb8(8, 6, 3), depth), depth);
  }
}

TEST(DepthProvider, DepthOfAnotherSizeIsOneLine) {
  const auto provider = CreateDepthProvider("gt", Camera(8, 6, 5.0));
  EXPECT_EQ(test::InputErrorMessage([&] { provider->Depth(ImageRgb8(8, 6, 3), ImageF32(4, 3, 1)); }),
            "the depth image is 4x3, the camera is 8x6");
}

TEST(DepthProvider, MonoWithoutAModelNamesTheOption) {
  EXPECT_EQ(test::InputErrorMessage([] { CreateDepthProvider("mono", Camera(8, 6, 5.0)); }),
            "--depth mono: needs --depth-model PATH (simslam ships depth/models/fastdepth_sim.onnx)");
}

TEST(DepthProvider, UnknownNameAndBadOptions) {
  EXPECT_EQ(test::InputErrorMessage([] { CreateDepthProvider("lidar", Camera(8, 6, 5.0)); }),
            "depth source: unknown 'lidar' (gt, sensor or mono)");
  DepthProviderOptions options;
  options.threads = 0;
  EXPECT_EQ(test::InputErrorMessage([&] { CreateDepthProvider("gt", Camera(8, 6, 5.0), options); }),
            "depth provider options: threads must be >= 1");
}

// The focal rule: the same image through a lens of twice the focal length
// shows everything twice as far away, at every pixel.
TEST(DepthProvider, MonoDepthScalesWithTheFocalLength) {
  DepthProviderOptions options;
  options.model_path = kModel;
  const ImageRgb8 rgb = TestImage(320, 240);
  const ImageF32 wide = CreateDepthProvider("mono", Camera(320, 240, 160.0), options)->Depth(rgb, {});
  const ImageF32 tele = CreateDepthProvider("mono", Camera(320, 240, 320.0), options)->Depth(rgb, {});
  ASSERT_EQ(wide.width, 320);
  ASSERT_EQ(wide.height, 240);
  int compared = 0;
  for (size_t i = 0; i < wide.data.size(); ++i) {
    if (wide.data[i] <= 0.0f || tele.data[i] <= 0.0f) continue;  // beyond the model's range
    EXPECT_NEAR(tele.data[i], 2.0f * wide.data[i], kRelativeTolerance * tele.data[i]) << i;
    ++compared;
  }
  EXPECT_GT(compared, static_cast<int>(wide.data.size()) / 2);
}

TEST(DepthProvider, MonoRunsAtTheCamerasResolution) {
  DepthProviderOptions options;
  options.model_path = kModel;
  const auto provider = CreateDepthProvider("mono", Camera(640, 480, 517.3), options);
  EXPECT_FALSE(provider->UsesSequenceDepth());
  const ImageF32 depth = provider->Depth(TestImage(640, 480), {});
  ASSERT_EQ(depth.width, 640);
  ASSERT_EQ(depth.height, 480);
  for (float d : depth.data) ASSERT_TRUE(d >= 0.0f && d <= 10.0f) << d;
  EXPECT_EQ(test::InputErrorMessage([&] { provider->Depth(TestImage(320, 240), {}); }),
            "the RGB image is 320x240, the camera is 640x480");
}

TEST(GuidedFilter, KeepsAStepTheGuideShares) {
  // Depth 1 | 2 with the image's edge in the same column: the filter must
  // not blur across it, whatever it does inside the halves.
  constexpr int kW = 40, kH = 20, kEdge = 20, kRadius = 4;
  constexpr double kEps = 1e-3, kStepTolerance = 0.05;
  ImageRgb8 guide(kW, kH, 3, 40);
  ImageF32 input(kW, kH, 1, 1.0f);
  for (int y = 0; y < kH; ++y) {
    for (int x = kEdge; x < kW; ++x) {
      input.at(x, y) = 2.0f;
      for (int c = 0; c < 3; ++c) guide.at(x, y, c) = 200;
    }
  }
  const ImageF32 out = GuidedFilter(guide, input, kRadius, kEps);
  for (int y = 0; y < kH; ++y) {
    EXPECT_NEAR(out.at(kEdge - 1, y), 1.0, kStepTolerance);
    EXPECT_NEAR(out.at(kEdge, y), 2.0, kStepTolerance);
  }
}

TEST(GuidedFilter, SmoothsNoiseOnAFlatImageAndKeepsOffsets) {
  constexpr int kW = 64, kH = 48, kRadius = 4;
  constexpr double kEps = 1e-3, kOffset = 0.7, kOffsetTolerance = 1e-4, kMinNoiseReduction = 3.0;
  const ImageRgb8 guide(kW, kH, 3, 120);
  ImageF32 input(kW, kH, 1);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  for (float& v : input.data) v = 1.0f + noise(rng);
  ImageF32 shifted = input;
  for (float& v : shifted.data) v += static_cast<float>(kOffset);
  const ImageF32 out = GuidedFilter(guide, input, kRadius, kEps);
  const ImageF32 out_shifted = GuidedFilter(guide, shifted, kRadius, kEps);
  auto stddev = [](const ImageF32& image) {
    double sum = 0.0, sum2 = 0.0;
    for (float v : image.data) sum += v, sum2 += static_cast<double>(v) * v;
    const double n = static_cast<double>(image.data.size());
    return std::sqrt(sum2 / n - (sum / n) * (sum / n));
  };
  EXPECT_GT(stddev(input) / stddev(out), kMinNoiseReduction);
  // In log depth an offset is a scale: refinement must not change it.
  for (size_t i = 0; i < out.data.size(); ++i) {
    ASSERT_NEAR(out_shifted.data[i] - out.data[i], kOffset, kOffsetTolerance);
  }
}

}  // namespace
}  // namespace simslam
