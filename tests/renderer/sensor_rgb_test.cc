// RGB sensor models on synthetic linear images: noise variance, vignetting
// at a corner, auto-exposure gains and the shared tone curve.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "simslam/renderer/sensor.h"

namespace simslam {
namespace {

// 3 x 76800 samples estimate a variance to ~0.5 %.
constexpr double kVarianceRelTolerance = 0.10;
constexpr double kFactorTolerance = 1e-6;  // float image times a double factor
constexpr double kGainTolerance = 1e-6;    // the images hold float luminances

CameraModel TestCamera() {
  CameraModel camera;
  camera.width = 320;
  camera.height = 240;
  camera.fx = camera.fy = 250.0;
  camera.cx = 159.5;
  camera.cy = 119.5;
  return camera;
}

TEST(SensorRgbTest, PoissonGaussianVarianceIsShotTimesValuePlusRead) {
  const CameraModel camera = TestCamera();
  RgbNoiseOptions options;
  options.enabled = true;
  for (double y : {0.05, 0.5}) {
    ImageF32 image(camera.width, camera.height, 3, static_cast<float>(y));
    AddRgbNoise(options, 1, 0, &image);
    double sum = 0.0, sum2 = 0.0;
    for (float v : image.data) sum += v, sum2 += v * v;
    const double n = static_cast<double>(image.data.size());
    const double variance = sum2 / n - (sum / n) * (sum / n);
    const double expected = options.shot_gain * y + options.read_variance;
    EXPECT_NEAR(variance, expected, kVarianceRelTolerance * expected) << "y = " << y;
  }
}

TEST(SensorRgbTest, NoiseIsSeededAndThreadIndependent) {
  RgbNoiseOptions options;
  options.enabled = true;
  const ImageF32 clean(64, 48, 3, 0.3f);
  ImageF32 a = clean, b = clean, c = clean, d = clean;
  AddRgbNoise(options, 5, 2, &a);
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    AddRgbNoise(options, 5, 2, &b);
  }
  AddRgbNoise(options, 6, 2, &c);
  AddRgbNoise(options, 5, 3, &d);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_NE(a, d);
  ImageF32 off = clean;
  AddRgbNoise(RgbNoiseOptions{}, 5, 2, &off);
  EXPECT_EQ(off, clean);
}

TEST(SensorRgbTest, VignettingAtTheCornerHasTheKnownFalloff) {
  const CameraModel camera = TestCamera();
  // Corner pixel (0, 0): tan^2 of its angle is (cx/fx)^2 + (cy/fy)^2.
  const double r2 = std::pow(camera.cx / camera.fx, 2) + std::pow(camera.cy / camera.fy, 2);
  ImageF32 image(camera.width, camera.height, 3, 1.0f);
  VignettingOptions cos4;
  cos4.model = "cos4";
  ApplyVignetting(cos4, camera, &image);
  EXPECT_NEAR(image.at(0, 0, 1), 1.0 / ((1.0 + r2) * (1.0 + r2)), kFactorTolerance);
  EXPECT_NEAR(VignettingFactor(cos4, camera, camera.cx, camera.cy), 1.0, kFactorTolerance);

  VignettingOptions polynomial;
  polynomial.model = "polynomial";
  polynomial.coefficients = {-0.3, 0.05};
  EXPECT_NEAR(VignettingFactor(polynomial, camera, 0, 0), 1.0 - 0.3 * r2 + 0.05 * r2 * r2, kFactorTolerance);
  std::string why;
  polynomial.model = "cos3";
  EXPECT_FALSE(polynomial.IsValid(&why));
  EXPECT_EQ(why, "model: 'cos3' is not none, cos4 or polynomial");
}

TEST(SensorRgbTest, AutoExposureReachesTheTargetAndSmoothsChanges) {
  AutoExposureOptions options;
  options.enabled = true;
  AutoExposure exposure(options);
  ImageF32 dark(8, 8, 3, 0.05f);                                    // luminance 0.05 (grey): wanted gain 3.6
  EXPECT_NEAR(exposure.Apply(&dark), 0.18 / 0.05, kGainTolerance);  // the first frame jumps
  EXPECT_NEAR(dark.at(3, 3, 0), 0.18, 1e-6);
  ImageF32 bright(8, 8, 3, 0.36f);  // wanted gain 0.5: a log-space step of 0.3
  const double expected = std::exp(0.7 * std::log(3.6) + 0.3 * std::log(0.5));
  EXPECT_NEAR(exposure.Apply(&bright), expected, kGainTolerance);
  ImageF32 black(8, 8, 3, 0.0f);
  const double towards_max = std::exp(0.7 * std::log(expected) + 0.3 * std::log(options.max_gain));
  EXPECT_NEAR(exposure.Apply(&black), towards_max, kGainTolerance);
}

TEST(SensorRgbTest, ToneMapMatchesTheFilmicCurveAndSrgb) {
  ImageF32 linear(3, 1, 3, 0.0f);
  linear.at(1, 0, 0) = 0.18f;
  linear.at(2, 0, 0) = 100.0f;
  const ImageRgb8 mapped = ToneMapToSrgb8(linear, true);
  EXPECT_EQ(mapped.at(0, 0, 0), 0);
  // ACES fit at 0.18: 0.18 (2.51 0.18 + 0.03) / (0.18 (2.43 0.18 + 0.59) + 0.14) = 0.2669 -> sRGB 0.5514.
  EXPECT_EQ(mapped.at(1, 0, 0), 141);
  EXPECT_EQ(mapped.at(2, 0, 0), 255);
  EXPECT_EQ(ToneMapToSrgb8(linear, false).at(1, 0, 0), 118);  // sRGB(0.18) = 0.4614
}

}  // namespace
}  // namespace simslam
