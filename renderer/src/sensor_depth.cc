// Depth-camera models on a rendered depth_z image: Kinect v1 axial and
// lateral noise (Nguyen et al. 2012), the ICL-NUIM disparity model, holes at
// depth discontinuities, dropout at grazing incidence and range limits.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>

#include "simslam/core/error.h"
#include "simslam/core/rng.h"
#include "simslam/renderer/sensor.h"

namespace simslam {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2.0;
// theta / (pi/2 - theta) diverges at grazing incidence; capping theta a
// milliradian short keeps sigmas finite (such pixels mostly drop out anyway).
constexpr double kMaxIncidence = kHalfPi - 1e-3;
constexpr int kMaxEdgeHoleRadius = 16;

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

bool FiniteNonNegative(double value) { return std::isfinite(value) && value >= 0.0; }

// Shortest text that reads back as the same double, with a '.' in the
// mantissa of exponent forms ("1.0e-04", not "1e-04") because YAML 1.1
// readers (PyYAML) take the latter for a string.
std::string Number(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  std::string text(buffer, result.ptr);
  const size_t e = text.find('e');
  if (e != std::string::npos && text.find('.') == std::string::npos) text.insert(e, ".0");
  return text;
}

// True when a pixel within `radius` (square window) has no depth or a depth
// differing from z by more than ratio * z: the sensor's correlation window
// straddles a discontinuity there and returns nothing.
bool NearDiscontinuity(const ImageF32& depth, int x, int y, int radius, double ratio) {
  const float z = depth.at(x, y);
  const double jump = ratio * z;
  for (int v = std::max(y - radius, 0); v <= std::min(y + radius, depth.height - 1); ++v) {
    for (int u = std::max(x - radius, 0); u <= std::min(x + radius, depth.width - 1); ++u) {
      const float q = depth.at(u, v);
      if (q <= 0.0f || std::abs(q - z) > jump) return true;
    }
  }
  return false;
}

// Depth at a shifted position, bilinear over the four neighbours when all
// have depth; otherwise the nearest one (blending across an edge would
// invent points between the surfaces).
float SampleBilinear(const ImageF32& depth, double x, double y) {
  x = std::clamp(x, 0.0, depth.width - 1.0);
  y = std::clamp(y, 0.0, depth.height - 1.0);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, depth.width - 1), y1 = std::min(y0 + 1, depth.height - 1);
  const double ax = x - x0, ay = y - y0;
  const float z00 = depth.at(x0, y0), z10 = depth.at(x1, y0), z01 = depth.at(x0, y1), z11 = depth.at(x1, y1);
  if (z00 > 0.0f && z10 > 0.0f && z01 > 0.0f && z11 > 0.0f) {
    return static_cast<float>((1.0 - ay) * ((1.0 - ax) * z00 + ax * z10) +
                              ay * ((1.0 - ax) * z01 + ax * z11));
  }
  return depth.at(ax < 0.5 ? x0 : x1, ay < 0.5 ? y0 : y1);
}

float SampleNearest(const ImageF32& depth, double x, double y) {
  const int u = std::clamp(static_cast<int>(std::lround(x)), 0, depth.width - 1);
  const int v = std::clamp(static_cast<int>(std::lround(y)), 0, depth.height - 1);
  return depth.at(u, v);
}

}  // namespace

DepthNoiseModel ParseDepthNoiseModel(const std::string& name) {
  if (name == "none") return DepthNoiseModel::kNone;
  if (name == "kinect_v1") return DepthNoiseModel::kKinectV1;
  if (name == "icl_nuim") return DepthNoiseModel::kIclNuim;
  throw InputError("sensor model '" + name + "': unknown (expected none, kinect_v1 or icl_nuim)");
}

bool SensorModelOptions::IsValid(std::string* why) const {
  if (model != "none" && model != "kinect_v1" && model != "icl_nuim") {
    return Fail(why, "model: '" + model + "' is not none, kinect_v1 or icl_nuim");
  }
  if (!FiniteNonNegative(min_depth) || !std::isfinite(max_depth) || !(min_depth < max_depth)) {
    return Fail(why, "min_depth, max_depth: need 0 <= min_depth < max_depth < inf");
  }
  for (const auto& [name, value] : {std::pair{"axial_base", axial_base},
                                    {"axial_quadratic", axial_quadratic},
                                    {"axial_offset", axial_offset},
                                    {"axial_angle_coeff", axial_angle_coeff},
                                    {"lateral_base", lateral_base},
                                    {"lateral_angle_coeff", lateral_angle_coeff},
                                    {"pixel_shift_sigma", pixel_shift_sigma},
                                    {"disparity_sigma", disparity_sigma}}) {
    if (!FiniteNonNegative(value)) return Fail(why, std::string(name) + ": must be >= 0 and finite");
  }
  if (!(focal_baseline > 0.0) || !std::isfinite(focal_baseline)) {
    return Fail(why, "focal_baseline: must be > 0 and finite");
  }
  if (!(disparity_step > 0.0) || !std::isfinite(disparity_step)) {
    return Fail(why, "disparity_step: must be > 0 and finite");
  }
  if (edge_hole_radius < 0 || edge_hole_radius > kMaxEdgeHoleRadius) {
    return Fail(why, "edge_hole_radius: must be in [0, " + std::to_string(kMaxEdgeHoleRadius) + "]");
  }
  if (!(edge_jump_ratio > 0.0) || !std::isfinite(edge_jump_ratio)) {
    return Fail(why, "edge_jump_ratio: must be > 0 and finite");
  }
  if (!FiniteNonNegative(dropout_start_angle))
    return Fail(why, "dropout_start_angle: must be >= 0 and finite");
  if (dropout_start_angle < kHalfPi &&
      !(dropout_start_angle < dropout_full_angle && dropout_full_angle <= kHalfPi)) {
    return Fail(why, "dropout_full_angle: must be in (dropout_start_angle, pi/2]");
  }
  return true;
}

std::vector<std::pair<std::string, std::string>> SensorModelOptions::Describe() const {
  std::vector<std::pair<std::string, std::string>> out = {{"model", model}};
  const DepthNoiseModel kind = ParseDepthNoiseModel(model);
  if (kind == DepthNoiseModel::kNone) return out;
  auto add = [&out](const char* key, double value) { out.emplace_back(key, Number(value)); };
  add("min_depth", min_depth);
  add("max_depth", max_depth);
  if (kind == DepthNoiseModel::kKinectV1) {
    add("axial_base", axial_base);
    add("axial_quadratic", axial_quadratic);
    add("axial_offset", axial_offset);
    add("axial_angle_coeff", axial_angle_coeff);
    add("lateral_base", lateral_base);
    add("lateral_angle_coeff", lateral_angle_coeff);
  } else {
    add("pixel_shift_sigma", pixel_shift_sigma);
    add("focal_baseline", focal_baseline);
    add("disparity_step", disparity_step);
    add("disparity_sigma", disparity_sigma);
  }
  out.emplace_back("edge_hole_radius", std::to_string(edge_hole_radius));
  add("edge_jump_ratio", edge_jump_ratio);
  add("dropout_start_angle", dropout_start_angle);
  add("dropout_full_angle", dropout_full_angle);
  out.emplace_back("seed", std::to_string(seed));
  return out;
}

ImageF32 ApplyDepthSensorModel(const SensorModelOptions& options, const Frame& frame, const RayTable& rays,
                               const SE3d& T_world_camera, uint64_t frame_index) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("sensor_model." + why);
  const ImageF32& depth = frame.depth_z;
  const DepthNoiseModel kind = ParseDepthNoiseModel(options.model);
  if (kind == DepthNoiseModel::kNone) return depth;
  SIMSLAM_CHECK(rays.width == depth.width && rays.height == depth.height);
  const bool has_normals = !frame.normal.empty();
  SIMSLAM_CHECK(!has_normals || (frame.normal.width == depth.width && frame.normal.height == depth.height &&
                                 frame.normal.channels == 3));
  const Eigen::Matrix3f R_camera_world = T_world_camera.rotation().transpose().cast<float>();
  const bool dropout = options.dropout_start_angle < kHalfPi;

  ImageF32 out(depth.width, depth.height, 1);
  const Rng frame_rng = Rng(options.seed).Fork(frame_index);
  tbb::parallel_for(0, depth.height, [&](int y) {
    Rng rng = frame_rng.Fork(static_cast<uint64_t>(y));
    for (int x = 0; x < depth.width; ++x) {
      const float z = depth.at(x, y);
      if (z <= 0.0f) continue;
      if (options.edge_hole_radius > 0 &&
          NearDiscontinuity(depth, x, y, options.edge_hole_radius, options.edge_jump_ratio)) {
        continue;
      }
      double theta = 0.0;  // incidence: angle between the pixel ray and the surface normal
      if (has_normals) {
        const Eigen::Vector3f n_world(frame.normal.at(x, y, 0), frame.normal.at(x, y, 1),
                                      frame.normal.at(x, y, 2));
        if (n_world.squaredNorm() > 0.0f) {
          const double cos_theta = std::abs((R_camera_world * n_world).normalized().dot(rays.at(x, y)));
          theta = std::min(std::acos(std::min(cos_theta, 1.0)), kMaxIncidence);
        }
      }
      if (dropout && theta > options.dropout_start_angle) {
        const double s = (theta - options.dropout_start_angle) /
                         (options.dropout_full_angle - options.dropout_start_angle);
        if (rng.Uniform() < std::min(s * s, 1.0)) continue;
      }
      double noisy = 0.0;
      if (kind == DepthNoiseModel::kKinectV1) {
        const double grazing = theta / (kHalfPi - theta);
        const double sigma_lateral = options.lateral_base + options.lateral_angle_coeff * grazing;
        const float z_seen =
            SampleNearest(depth, x + rng.Normal(0.0, sigma_lateral), y + rng.Normal(0.0, sigma_lateral));
        if (z_seen <= 0.0f) continue;
        const double offset = z_seen - options.axial_offset;
        const double sigma_axial = options.axial_base + options.axial_quadratic * offset * offset +
                                   options.axial_angle_coeff / std::sqrt(z_seen) * grazing * grazing;
        noisy = z_seen + rng.Normal(0.0, sigma_axial);
      } else {
        const float z_seen = SampleBilinear(depth, x + rng.Normal(0.0, options.pixel_shift_sigma),
                                            y + rng.Normal(0.0, options.pixel_shift_sigma));
        if (z_seen <= 0.0f) continue;
        const double disparity = options.focal_baseline / z_seen + rng.Normal(0.0, options.disparity_sigma);
        const double quantised = std::round(disparity / options.disparity_step) * options.disparity_step;
        if (quantised <= 0.0) continue;  // beyond the farthest disparity step: no reading
        noisy = options.focal_baseline / quantised;
      }
      if (noisy < options.min_depth || noisy > options.max_depth) continue;
      out.at(x, y) = static_cast<float>(noisy);
    }
  });
  return out;
}

}  // namespace simslam
