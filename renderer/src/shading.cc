// Tone curve, sRGB tables, mip chains, BRDF and light sampling (see shading.h).
#include "shading.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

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

const SrgbEncodeTable& EncodeTable() {
  static const SrgbEncodeTable table = [] {
    // The exact code of a linear value, with the curve in double.
    const auto code_of = [](float linear) {
      const double x = std::clamp(static_cast<double>(linear), 0.0, 1.0);
      const double srgb = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
      return static_cast<int>(std::lround(srgb * 255.0));
    };
    const auto cell_of = [](float linear) { return static_cast<int>(std::sqrt(linear) * kEncodeCells); };
    // The smallest value in [0, 1] where a predicate that only turns from
    // false to true holds: non-negative floats order as their bit patterns.
    const auto first_value = [](const auto& holds) {
      uint32_t lo = std::bit_cast<uint32_t>(0.f), hi = std::bit_cast<uint32_t>(1.f);
      if (holds(0.f)) return 0.f;
      while (hi - lo > 1) {
        const uint32_t mid = lo + (hi - lo) / 2;
        (holds(std::bit_cast<float>(mid)) ? hi : lo) = mid;
      }
      return std::bit_cast<float>(hi);
    };
    SrgbEncodeTable t{};
    for (int k = 0; k <= 255; ++k) t.first_linear[k] = first_value([&](float x) { return code_of(x) >= k; });
    t.first_linear[256] = std::numeric_limits<float>::infinity();
    for (int c = 0; c < kEncodeCells; ++c) {
      const int code = code_of(first_value([&](float x) { return cell_of(x) >= c; }));
      t.cell_code[c] = static_cast<uint8_t>(code);
      const float next_cell =
          c + 1 < kEncodeCells ? first_value([&](float x) { return cell_of(x) > c; }) : 1.f;
      if (code + 2 <= 255 && t.first_linear[code + 2] < next_cell)
        throw std::logic_error("sRGB encoder: a table cell holds two code boundaries");
    }
    return t;
  }();
  return table;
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
  // The chain is filtered in float and each level quantised on its own.
  const int base_width = std::max(srgb.width, 1), base_height = std::max(srgb.height, 1);
  std::vector<Eigen::Array4f> linear(static_cast<size_t>(base_width) * base_height,
                                     Eigen::Array4f(1.f, 1.f, 1.f, 0.f));
  // Scene::IsValid guarantees 3 channels; an empty image stays white.
  if (!srgb.empty()) {
    for (size_t i = 0; i < linear.size(); ++i) {
      const uint8_t* px = &srgb.data[3 * i];
      linear[i] =
          Eigen::Array4f(SrgbByteToLinear(px[0]), SrgbByteToLinear(px[1]), SrgbByteToLinear(px[2]), 0.f);
    }
  }
  texels_per_uv_ = std::sqrt(static_cast<float>(base_width) * static_cast<float>(base_height));
  int width = base_width, height = base_height;
  while (true) {
    levels_.push_back({width, height, texels_.size()});
    for (const Eigen::Array4f& texel : linear) {
      std::array<uint16_t, 4>& out = texels_.emplace_back();
      for (int k = 0; k < 4; ++k)
        out[k] = static_cast<uint16_t>(std::lround(std::clamp(texel[k], 0.f, 1.f) / kTexelScale));
    }
    if (width == 1 && height == 1) break;
    // Box filter in linear space (filtering sRGB values would darken edges);
    // odd sizes drop their last row/column, a bias of at most one texel.
    const int coarse_width = std::max(width / 2, 1), coarse_height = std::max(height / 2, 1);
    std::vector<Eigen::Array4f> coarse(static_cast<size_t>(coarse_width) * coarse_height);
    for (int y = 0; y < coarse_height; ++y) {
      const int y0 = std::min(2 * y, height - 1), y1 = std::min(2 * y + 1, height - 1);
      for (int x = 0; x < coarse_width; ++x) {
        const int x0 = std::min(2 * x, width - 1), x1 = std::min(2 * x + 1, width - 1);
        const auto at = [&](int xx, int yy) { return linear[static_cast<size_t>(yy) * width + xx]; };
        coarse[static_cast<size_t>(y) * coarse_width + x] =
            0.25f * (at(x0, y0) + at(x1, y0) + at(x0, y1) + at(x1, y1));
      }
    }
    linear = std::move(coarse);
    width = coarse_width;
    height = coarse_height;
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
