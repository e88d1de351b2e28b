// Motion blur and rolling shutter, built from several renders at poses
// interpolated across the exposure or readout interval.
#include <cmath>
#include <vector>

#include "simslam/core/error.h"
#include "simslam/renderer/sensor.h"

namespace simslam {
namespace {

constexpr int kMaxShutterRenders = 1024;  // catches a typo before it costs hours

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

template <typename T>
void CopyRow(const Image<T>& source, int y, Image<T>* target) {
  if (source.empty()) return;
  SIMSLAM_CHECK(source.width == target->width && source.height == target->height &&
                source.channels == target->channels);
  const size_t row_values = static_cast<size_t>(source.width) * source.channels;
  std::copy_n(source.data.begin() + y * row_values, row_values, target->data.begin() + y * row_values);
}

}  // namespace

bool MotionBlurOptions::IsValid(std::string* why) const {
  if (samples < 1 || samples > kMaxShutterRenders) {
    return Fail(why, "samples: must be in [1, " + std::to_string(kMaxShutterRenders) + "]");
  }
  return true;
}

bool RollingShutterOptions::IsValid(std::string* why) const {
  if (time_samples < 2 || time_samples > kMaxShutterRenders) {
    return Fail(why, "time_samples: must be in [2, " + std::to_string(kMaxShutterRenders) + "]");
  }
  return true;
}

Frame RenderMotionBlur(const RenderFunction& render, const SE3d& T_world_camera_open,
                       const SE3d& T_world_camera_close, const MotionBlurOptions& options) {
  return RenderMotionBlur(
      render, [&](double u) { return Interpolate(T_world_camera_open, T_world_camera_close, u); }, options);
}

Frame RenderMotionBlur(const RenderFunction& render, const PoseAtFunction& T_world_camera_at,
                       const MotionBlurOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("motion_blur." + why);
  const int n = options.samples;
  std::vector<double> sum;
  Frame middle;
  uint64_t rays = 0;
  for (int i = 0; i < n; ++i) {
    Frame sub = render(T_world_camera_at((i + 0.5) / n));
    if (sum.empty()) sum.assign(sub.rgb_linear.data.size(), 0.0);
    SIMSLAM_CHECK(sub.rgb_linear.data.size() == sum.size());
    for (size_t j = 0; j < sum.size(); ++j) sum[j] += sub.rgb_linear.data[j];
    rays += sub.rays_traced;
    if (n % 2 == 1 && i == n / 2) middle = std::move(sub);
  }
  if (n % 2 == 0) {
    middle = render(T_world_camera_at(0.5));
    rays += middle.rays_traced;
    SIMSLAM_CHECK(middle.rgb_linear.data.size() == sum.size());
  }
  // Exact for a static pose: n equal floats sum exactly in double and
  // dividing by n gives the float back.
  for (size_t j = 0; j < sum.size(); ++j) middle.rgb_linear.data[j] = static_cast<float>(sum[j] / n);
  if (!middle.rgb_linear.empty()) middle.rgb = ToneMapToSrgb8(middle.rgb_linear, options.tone_map);
  middle.rays_traced = rays;
  return middle;
}

Frame RenderRollingShutter(const RenderFunction& render, const SE3d& T_world_camera_first_row,
                           const SE3d& T_world_camera_last_row, const RollingShutterOptions& options) {
  return RenderRollingShutter(
      [&](double u) { return render(Interpolate(T_world_camera_first_row, T_world_camera_last_row, u)); },
      options);
}

Frame RenderRollingShutter(const RenderAtFunction& render_at, const RollingShutterOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("rolling_shutter." + why);
  const int k_count = options.time_samples;
  std::vector<Frame> renders;
  uint64_t rays = 0;
  double back_face_sum = 0.0;
  for (int k = 0; k < k_count; ++k) {
    renders.push_back(render_at(static_cast<double>(k) / (k_count - 1)));
    rays += renders.back().rays_traced;
    back_face_sum += renders.back().back_face_fraction;
  }
  Frame out = renders.front();
  const int height = out.depth_z.height;
  for (int y = 0; y < height; ++y) {
    const double u = height > 1 ? static_cast<double>(y) / (height - 1) : 0.0;
    const Frame& source = renders[static_cast<size_t>(std::lround(u * (k_count - 1)))];
    CopyRow(source.rgb_linear, y, &out.rgb_linear);
    CopyRow(source.rgb, y, &out.rgb);
    CopyRow(source.depth_z, y, &out.depth_z);
    CopyRow(source.range, y, &out.range);
    CopyRow(source.normal, y, &out.normal);
    CopyRow(source.instance, y, &out.instance);
    CopyRow(source.semantic, y, &out.semantic);
  }
  out.rays_traced = rays;
  out.back_face_fraction = static_cast<float>(back_face_sum / k_count);
  return out;
}

}  // namespace simslam
