// RGB sensor models: vignetting, Poisson-Gaussian noise and auto-exposure on
// linear radiance, then the shared tone curve.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "simslam/core/error.h"
#include "simslam/core/rng.h"
#include "simslam/renderer/sensor.h"

namespace simslam {
namespace {

// Rec. 709 / sRGB luminance weights of linear RGB.
constexpr double kLumaR = 0.2126;
constexpr double kLumaG = 0.7152;
constexpr double kLumaB = 0.0722;
constexpr int kMaxVignettingCoefficients = 3;

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

bool FiniteNonNegative(double value) { return std::isfinite(value) && value >= 0.0; }

std::optional<VignettingModel> ParseVignettingModel(const std::string& name) {
  if (name == "none") return VignettingModel::kNone;
  if (name == "cos4") return VignettingModel::kCos4;
  if (name == "polynomial") return VignettingModel::kPolynomial;
  return std::nullopt;
}

// Prefixes a sub-struct's reason with its field name.
bool Nested(const char* field, bool valid, const std::string& reason, std::string* why) {
  return valid || Fail(why, std::string(field) + "." + reason);
}

}  // namespace

bool RgbNoiseOptions::IsValid(std::string* why) const {
  if (!FiniteNonNegative(shot_gain)) return Fail(why, "shot_gain: must be >= 0 and finite");
  if (!FiniteNonNegative(read_variance)) return Fail(why, "read_variance: must be >= 0 and finite");
  return true;
}

bool VignettingOptions::IsValid(std::string* why) const {
  if (!ParseVignettingModel(model))
    return Fail(why, "model: '" + model + "' is not none, cos4 or polynomial");
  if (coefficients.size() > static_cast<size_t>(kMaxVignettingCoefficients)) {
    return Fail(why, "coefficients: at most 3 (k1, k2, k3)");
  }
  for (double k : coefficients) {
    if (!std::isfinite(k)) return Fail(why, "coefficients: must be finite");
  }
  return true;
}

bool AutoExposureOptions::IsValid(std::string* why) const {
  if (!(target_luminance > 0.0) || !std::isfinite(target_luminance)) {
    return Fail(why, "target_luminance: must be > 0 and finite");
  }
  if (!(smoothing > 0.0 && smoothing <= 1.0)) return Fail(why, "smoothing: must be in (0, 1]");
  if (!(min_gain > 0.0) || !std::isfinite(max_gain) || min_gain > max_gain) {
    return Fail(why, "min_gain, max_gain: need 0 < min_gain <= max_gain < inf");
  }
  return true;
}

bool RgbSensorOptions::IsValid(std::string* why) const {
  std::string reason;
  return Nested("noise", noise.IsValid(&reason), reason, why) &&
         Nested("vignetting", vignetting.IsValid(&reason), reason, why) &&
         Nested("auto_exposure", auto_exposure.IsValid(&reason), reason, why);
}

double VignettingFactor(const VignettingOptions& options, const CameraModel& camera, double x, double y) {
  switch (*ParseVignettingModel(options.model)) {
    case VignettingModel::kNone:
      return 1.0;
    case VignettingModel::kCos4: {
      // The ray's angle to the optical axis, through the lens model so a
      // distorted camera darkens by where its rays really go.
      const Eigen::Vector3d ray = camera.Unproject(Eigen::Vector2d(x, y)).normalized();
      const double cos2 = ray.z() * ray.z();
      return cos2 * cos2;
    }
    case VignettingModel::kPolynomial: {
      const double dx = (x - camera.cx) / camera.fx;
      const double dy = (y - camera.cy) / camera.fy;
      const double r2 = dx * dx + dy * dy;
      double factor = 1.0;
      double r_power = 1.0;
      for (double k : options.coefficients) {
        r_power *= r2;
        factor += k * r_power;
      }
      return std::max(factor, 0.0);  // a fitted polynomial may dip below 0 far out
    }
  }
  return 1.0;
}

void ApplyVignetting(const VignettingOptions& options, const CameraModel& camera, ImageF32* rgb_linear) {
  SIMSLAM_CHECK(rgb_linear->channels == 3 && rgb_linear->width == camera.width &&
                rgb_linear->height == camera.height);
  if (*ParseVignettingModel(options.model) == VignettingModel::kNone) return;
  tbb::parallel_for(0, rgb_linear->height, [&](int y) {
    for (int x = 0; x < rgb_linear->width; ++x) {
      const auto factor = static_cast<float>(VignettingFactor(options, camera, x, y));
      for (int k = 0; k < 3; ++k) rgb_linear->at(x, y, k) *= factor;
    }
  });
}

void AddRgbNoise(const RgbNoiseOptions& options, uint64_t seed, uint64_t frame_index, ImageF32* rgb_linear) {
  if (!options.enabled) return;
  const Rng frame_rng = Rng(seed).Fork(frame_index);
  const size_t row_values = static_cast<size_t>(rgb_linear->width) * rgb_linear->channels;
  tbb::parallel_for(0, rgb_linear->height, [&](int y) {
    Rng rng = frame_rng.Fork(static_cast<uint64_t>(y));
    float* row = rgb_linear->data.data() + y * row_values;
    for (size_t i = 0; i < row_values; ++i) {
      const double value = row[i];
      const double sigma = std::sqrt(options.shot_gain * std::max(value, 0.0) + options.read_variance);
      row[i] = static_cast<float>(std::max(value + sigma * rng.Normal(), 0.0));
    }
  });
}

double AutoExposure::Apply(ImageF32* rgb_linear) {
  SIMSLAM_CHECK(rgb_linear->channels == 3);
  const size_t n = static_cast<size_t>(rgb_linear->width) * rgb_linear->height;
  std::vector<float> luminance(n);
  for (size_t i = 0; i < n; ++i) {
    const float* p = &rgb_linear->data[i * 3];
    luminance[i] = static_cast<float>(kLumaR * p[0] + kLumaG * p[1] + kLumaB * p[2]);
  }
  double measured = 0.0;
  if (n > 0 && options_.use_median) {
    std::nth_element(luminance.begin(), luminance.begin() + n / 2, luminance.end());
    measured = luminance[n / 2];
  } else if (n > 0) {
    double sum = 0.0;
    for (float l : luminance) sum += l;
    measured = sum / static_cast<double>(n);
  }
  // A black frame asks for the longest exposure the camera has.
  const double wanted =
      measured > 0.0 ? std::clamp(options_.target_luminance / measured, options_.min_gain, options_.max_gain)
                     : options_.max_gain;
  gain_ =
      first_ ? wanted
             : std::exp((1.0 - options_.smoothing) * std::log(gain_) + options_.smoothing * std::log(wanted));
  first_ = false;
  const auto gain = static_cast<float>(gain_);
  for (float& v : rgb_linear->data) v *= gain;
  return gain_;
}

void ApplyRgbSensorModel(const RgbSensorOptions& options, const CameraModel& camera, uint64_t frame_index,
                         AutoExposure* auto_exposure, Frame* frame) {
  SIMSLAM_CHECK(!frame->rgb_linear.empty());
  ApplyVignetting(options.vignetting, camera, &frame->rgb_linear);
  if (options.auto_exposure.enabled) {
    SIMSLAM_CHECK(auto_exposure != nullptr);
    auto_exposure->Apply(&frame->rgb_linear);
  }
  AddRgbNoise(options.noise, options.seed, frame_index, &frame->rgb_linear);
  frame->rgb = ToneMapToSrgb8(frame->rgb_linear, options.tone_map);
}

}  // namespace simslam
