// Depth metrics on depth maps with known answers, edges and directory input.
#include "simslam/eval/depth_metric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "simslam/core/error.h"
#include "test_support.h"

namespace simslam {
namespace {

constexpr double kFloatTolerance = 1e-6;  // depth stored as float

// Depth rising from 1 m to 3 m across the image: smooth, no discontinuity.
ImageF32 Ramp(int w, int h) {
  ImageF32 image(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x)
      image.at(x, y) = 1.0f + 2.0f * static_cast<float>(x) / static_cast<float>(w - 1);
  }
  return image;
}

ImageF32 Scaled(const ImageF32& image, float s) {
  ImageF32 out = image;
  for (float& v : out.data) v *= s;
  return out;
}

double Mean(const ImageF32& image, int power) {
  double sum = 0.0;
  for (const float v : image.data) sum += std::pow(static_cast<double>(v), power);
  return sum / static_cast<double>(image.data.size());
}

TEST(DepthMetricTest, TenPercentTooFar) {
  const ImageF32 gt = Ramp(64, 48);
  const DepthEvalResult r = EvaluateDepthImages(gt, Scaled(gt, 1.1f));
  EXPECT_EQ(r.all.n, 64u * 48u);
  EXPECT_NEAR(r.all.abs_rel, 0.1, kFloatTolerance);
  EXPECT_NEAR(r.all.sq_rel, 0.01 * Mean(gt, 1), kFloatTolerance);
  EXPECT_NEAR(r.all.rmse, 0.1 * std::sqrt(Mean(gt, 2)), kFloatTolerance);
  EXPECT_NEAR(r.all.rmse_log, std::log(1.1), kFloatTolerance);
  EXPECT_EQ(r.all.delta1, 1.0);
  EXPECT_EQ(r.all.delta3, 1.0);
  EXPECT_EQ(r.edges.n, 0u);  // a smooth ramp has no discontinuity
}

TEST(DepthMetricTest, ThirtyPercentTooNearFailsDeltaOneOnly) {
  // max(d/d*, d*/d) = 1/0.7 = 1.43: above 1.25, below 1.5625.
  const ImageF32 gt = Ramp(32, 8);
  const DepthEvalResult r = EvaluateDepthImages(gt, Scaled(gt, 0.7f));
  EXPECT_EQ(r.all.delta1, 0.0);
  EXPECT_EQ(r.all.delta2, 1.0);
  EXPECT_NEAR(r.all.abs_rel, 0.3, kFloatTolerance);
}

TEST(DepthMetricTest, InvalidGroundTruthIsSkippedAndMissingEstimatesCounted) {
  ImageF32 gt = Ramp(10, 1);
  gt.at(0, 0) = 0.0f;   // no measurement
  gt.at(1, 0) = 50.0f;  // beyond max_depth
  ImageF32 est = gt;
  est.at(2, 0) = 0.0f;  // the estimate has a hole
  est.at(3, 0) = std::nanf("");
  const DepthEvalResult r = EvaluateDepthImages(gt, est);
  EXPECT_EQ(r.all.n, 6u);
  EXPECT_EQ(r.est_missing, 2u);
  EXPECT_EQ(r.all.abs_rel, 0.0);
}

TEST(DepthMetricTest, EdgePixelsLieWithinTwoPixelsOfTheStep) {
  // Left half at 1 m, right half at 2 m: the step lies between x = 15 and
  // 16, so columns 13..18 are edge pixels. A blurred estimate errs only there.
  ImageF32 gt(32, 10, 1);
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 32; ++x) gt.at(x, y) = x < 16 ? 1.0f : 2.0f;
  }
  const std::vector<uint8_t> mask = DepthEdgeMask(gt, DepthEvalOptions{});
  for (int x = 0; x < 32; ++x) EXPECT_EQ(mask[x], x >= 13 && x <= 18 ? 1 : 0) << x;
  ImageF32 blurred = gt;
  for (int y = 0; y < 10; ++y) {
    blurred.at(15, y) = 1.5f;
    blurred.at(16, y) = 1.5f;
  }
  const DepthEvalResult r = EvaluateDepthImages(gt, blurred);
  EXPECT_EQ(r.edges.n, 6u * 10u);
  // Per row: |1.5 - 1| / 1 + |1.5 - 2| / 2 = 0.75 over 6 edge pixels, 32 pixels in all.
  EXPECT_NEAR(r.edges.abs_rel, 0.75 / 6.0, kFloatTolerance);
  EXPECT_NEAR(r.all.abs_rel, 0.75 / 32.0, kFloatTolerance);
}

TEST(DepthMetricTest, SizeMismatchIsAnInputError) {
  EXPECT_THROW(EvaluateDepthImages(Ramp(8, 8), Ramp(8, 4)), InputError);
}

class DepthDirectoryTest : public test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    std::filesystem::create_directories(dir_ / "gt");
    std::filesystem::create_directories(dir_ / "est");
  }
};

TEST_F(DepthDirectoryTest, PngsMatchedByNameAndExrByStem) {
  const ImageF32 gt = Scaled(Ramp(16, 4), 1.0f);
  WriteImage(Path("gt/0001.png"), EncodeDepth(gt));
  WriteImage(Path("gt/0002.png"), EncodeDepth(gt));
  WriteImage(Path("gt/0003.png"), EncodeDepth(gt));  // no estimate
  WriteImage(Path("est/0001.png"), EncodeDepth(Scaled(gt, 1.1f)));
  WriteImage(Path("est/0002.exr"), Scaled(gt, 1.1f));
  WriteImage(Path("est/9999.png"), EncodeDepth(gt));  // no GT: ignored
  const DepthEvalResult r = EvaluateDepthDirectories(Path("gt"), Path("est"));
  EXPECT_EQ(r.images, 2u);
  ASSERT_EQ(r.unmatched_gt.size(), 1u);
  EXPECT_NE(r.unmatched_gt[0].find("0003.png"), std::string::npos);
  EXPECT_EQ(r.all.n, 2u * 16u * 4u);
  // PNG quantisation (0.2 mm) moves AbsRel by at most 2e-4 / 1 m.
  EXPECT_NEAR(r.all.abs_rel, 0.1, 2e-4);
  EXPECT_EQ(r.all.delta1, 1.0);
}

TEST_F(DepthDirectoryTest, NothingMatchingIsAnInputError) {
  WriteImage(Path("gt/a.png"), EncodeDepth(Ramp(4, 4)));
  WriteImage(Path("est/b.png"), EncodeDepth(Ramp(4, 4)));
  EXPECT_THROW(EvaluateDepthDirectories(Path("gt"), Path("est")), InputError);
  EXPECT_THROW(EvaluateDepthDirectories(Path("missing"), Path("est")), InputError);
}

}  // namespace
}  // namespace simslam
