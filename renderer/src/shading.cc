// Tone curve, sRGB tables, mip chains, BRDF and light sampling (see shading.h).
#include "shading.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace simslam::shading {
namespace {

// Below this GGX alpha a point light's highlight is smaller than a pixel and
// flickers between frames; the clamp trades a little sharpness for stability.
constexpr float kMinAlpha = 0.02f;
const std::array<float, 256>& DecodeTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = SrgbToLinear(static_cast<float>(i) / 255.f);
    return t;
  }();
  return table;
}

}  // namespace

const SrgbEncodeSteps& EncodeSteps() {
  static const SrgbEncodeSteps steps = [] {
    SrgbEncodeSteps t{};
    std::vector<uint8_t> code(kEncodeSamples);
    for (int i = 0; i < kEncodeSamples; ++i) {
      const double linear = static_cast<double>(i) / (kEncodeSamples - 1);
      const double srgb = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
      code[i] = static_cast<uint8_t>(std::lround(std::clamp(srgb, 0.0, 1.0) * 255.0));
    }
    // Codes are non-decreasing in the sample index.
    for (int k = 0, i = 0; k <= 256; ++k) {
      while (i < kEncodeSamples && code[i] < k) ++i;
      t.first_sample[k] = k == 256 ? static_cast<uint32_t>(kEncodeSamples) : static_cast<uint32_t>(i);
    }
    for (int b = 0; b < (kEncodeSamples >> kEncodeBucketShift); ++b)
      t.bucket_code[b] = code[b << kEncodeBucketShift];
    return t;
  }();
  return steps;
}

float SrgbToLinear(float srgb) {
  const float c = std::clamp(srgb, 0.f, 1.f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float LinearToSrgb(float linear) {
  const float c = std::clamp(linear, 0.f, 1.f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}

float SrgbByteToLinear(uint8_t srgb) { return DecodeTable()[srgb]; }

MipTexture::MipTexture(const ImageRgb8& srgb) {
  Level base;
  base.width = std::max(srgb.width, 1);
  base.height = std::max(srgb.height, 1);
  base.texels.assign(static_cast<size_t>(base.width) * base.height, Eigen::Array4f(1.f, 1.f, 1.f, 0.f));
  // Scene::IsValid guarantees 3 channels; an empty image stays white.
  if (!srgb.empty()) {
    for (size_t i = 0; i < base.texels.size(); ++i) {
      const uint8_t* px = &srgb.data[3 * i];
      base.texels[i] =
          Eigen::Array4f(SrgbByteToLinear(px[0]), SrgbByteToLinear(px[1]), SrgbByteToLinear(px[2]), 0.f);
    }
  }
  texels_per_uv_ = std::sqrt(static_cast<float>(base.width) * static_cast<float>(base.height));
  levels_.push_back(std::move(base));
  // Box filter in linear space (filtering sRGB values would darken edges);
  // odd sizes drop their last row/column, a bias of at most one texel.
  while (levels_.back().width > 1 || levels_.back().height > 1) {
    const Level& fine = levels_.back();
    Level coarse;
    coarse.width = std::max(fine.width / 2, 1);
    coarse.height = std::max(fine.height / 2, 1);
    coarse.texels.resize(static_cast<size_t>(coarse.width) * coarse.height);
    for (int y = 0; y < coarse.height; ++y) {
      const int y0 = std::min(2 * y, fine.height - 1), y1 = std::min(2 * y + 1, fine.height - 1);
      for (int x = 0; x < coarse.width; ++x) {
        const int x0 = std::min(2 * x, fine.width - 1), x1 = std::min(2 * x + 1, fine.width - 1);
        const auto at = [&fine](int xx, int yy) {
          return fine.texels[static_cast<size_t>(yy) * fine.width + xx];
        };
        coarse.texels[static_cast<size_t>(y) * coarse.width + x] =
            0.25f * (at(x0, y0) + at(x1, y0) + at(x0, y1) + at(x1, y1));
      }
    }
    levels_.push_back(std::move(coarse));
  }
  for (Level& level : levels_) {
    level.inv_width = 1.f / static_cast<float>(level.width);
    level.inv_height = 1.f / static_cast<float>(level.height);
  }
}

SurfaceParams MakeSurface(const Eigen::Vector3f& albedo, float roughness, float specular) {
  SurfaceParams s;
  s.albedo = albedo;
  const float r = std::clamp(roughness, 0.f, 1.f);
  s.alpha = std::max(r * r, kMinAlpha);
  s.f0 = std::clamp(specular, 0.f, 1.f);
  return s;
}

LightShape::LightShape(const Light& light)
    : type(light.type),
      position(light.position),
      direction(light.direction.squaredNorm() > 0.f ? Eigen::Vector3f(light.direction.normalized())
                                                    : Eigen::Vector3f(0.f, 0.f, -1.f)),
      area_u(light.area_u),
      area_v(light.area_v),
      radiant(light.color * light.intensity),
      area(4.f * light.area_u.cross(light.area_v).norm()),
      cos_inner(std::cos(light.spot_inner_rad)),
      cos_outer(std::cos(light.spot_outer_rad)) {}

Eigen::Vector2f StratifiedPoint(int index, int count, float ju, float jv) {
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<float>(count)) - 1e-4f));
  const int rows = (count + cols - 1) / cols;
  const int cx = index % cols, cy = index / cols;
  return {(static_cast<float>(cx) + ju) / static_cast<float>(cols),
          (static_cast<float>(cy) + jv) / static_cast<float>(rows)};
}

Eigen::Vector3f CosineHemisphere(const Eigen::Vector3f& n, float s, float t) {
  // Orthonormal basis without a branch on the axis (Duff et al. 2017).
  const float sign = std::copysign(1.f, n.z());
  const float a = -1.f / (sign + n.z());
  const float b = n.x() * n.y() * a;
  const Eigen::Vector3f b1(1.f + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
  const Eigen::Vector3f b2(b, sign + n.y() * n.y() * a, -n.y());
  const float r = std::sqrt(s);
  const float phi = 2.f * kPi * t;
  const float z = std::sqrt(std::max(0.f, 1.f - s));
  return r * std::cos(phi) * b1 + r * std::sin(phi) * b2 + z * n;
}

}  // namespace simslam::shading
