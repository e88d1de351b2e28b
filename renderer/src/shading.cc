// Tone curve, sRGB tables, mip chains, BRDF and light sampling (see shading.h).
#include "shading.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace simslam::shading {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
// Below this GGX alpha a point light's highlight is smaller than a pixel and
// flickers between frames; the clamp trades a little sharpness for stability.
constexpr float kMinAlpha = 0.02f;
constexpr int kEncodeTableSize = 65536;

const std::array<float, 256>& DecodeTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = SrgbToLinear(static_cast<float>(i) / 255.f);
    return t;
  }();
  return table;
}

const std::vector<uint8_t>& EncodeTable() {
  static const std::vector<uint8_t> table = [] {
    std::vector<uint8_t> t(kEncodeTableSize);
    for (int i = 0; i < kEncodeTableSize; ++i) {
      const double linear = static_cast<double>(i) / (kEncodeTableSize - 1);
      const double srgb = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
      t[i] = static_cast<uint8_t>(std::lround(std::clamp(srgb, 0.0, 1.0) * 255.0));
    }
    return t;
  }();
  return table;
}

}  // namespace

float SrgbToLinear(float srgb) {
  const float c = std::clamp(srgb, 0.f, 1.f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float LinearToSrgb(float linear) {
  const float c = std::clamp(linear, 0.f, 1.f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}

float SrgbByteToLinear(uint8_t srgb) { return DecodeTable()[srgb]; }

uint8_t LinearToSrgbByte(float linear) {
  // The negated comparison also sends NaN to 0.
  if (!(linear > 0.f)) return 0;
  if (linear >= 1.f) return 255;
  return EncodeTable()[static_cast<size_t>(linear * (kEncodeTableSize - 1) + 0.5f)];
}

float FilmicToneCurve(float x) {
  if (!(x > 0.f)) return 0.f;
  const float y = (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
  return std::min(y, 1.f);
}

MipTexture::MipTexture(const ImageRgb8& srgb) {
  Level base;
  base.width = std::max(srgb.width, 1);
  base.height = std::max(srgb.height, 1);
  base.texels.assign(static_cast<size_t>(base.width) * base.height, Eigen::Vector3f::Ones());
  // Scene::IsValid guarantees 3 channels; an empty image stays white.
  if (!srgb.empty()) {
    for (size_t i = 0; i < base.texels.size(); ++i) {
      const uint8_t* px = &srgb.data[3 * i];
      base.texels[i] =
          Eigen::Vector3f(SrgbByteToLinear(px[0]), SrgbByteToLinear(px[1]), SrgbByteToLinear(px[2]));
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
}

Eigen::Vector3f MipTexture::SampleLevel(const Eigen::Vector2f& uv, int level) const {
  const Level& l = levels_[std::clamp(level, 0, levels() - 1)];
  // Texel centres sit at half-integers; v = 0 is the bottom row.
  const float fx = uv.x() * static_cast<float>(l.width) - 0.5f;
  const float fy = (1.f - uv.y()) * static_cast<float>(l.height) - 0.5f;
  const float x_floor = std::floor(fx), y_floor = std::floor(fy);
  const float ax = fx - x_floor, ay = fy - y_floor;
  // Repeat addressing in float (an integer modulo per lookup costs more than
  // the rest of the filter).
  const float w = static_cast<float>(l.width), h = static_cast<float>(l.height);
  const int x0 = std::clamp(static_cast<int>(x_floor - w * std::floor(x_floor / w)), 0, l.width - 1);
  const int y0 = std::clamp(static_cast<int>(y_floor - h * std::floor(y_floor / h)), 0, l.height - 1);
  const int x1 = x0 + 1 == l.width ? 0 : x0 + 1, y1 = y0 + 1 == l.height ? 0 : y0 + 1;
  const auto at = [&l](int x, int y) -> const Eigen::Vector3f& {
    return l.texels[static_cast<size_t>(y) * l.width + x];
  };
  return (1.f - ay) * ((1.f - ax) * at(x0, y0) + ax * at(x1, y0)) +
         ay * ((1.f - ax) * at(x0, y1) + ax * at(x1, y1));
}

Eigen::Vector3f MipTexture::Sample(const Eigen::Vector2f& uv, float lod) const {
  if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) return levels_.back().texels[0];
  const float max_lod = static_cast<float>(levels() - 1);
  const float clamped = std::isfinite(lod) ? std::clamp(lod, 0.f, max_lod) : max_lod;
  const int l0 = static_cast<int>(clamped);
  const float a = clamped - static_cast<float>(l0);
  if (a == 0.f) return SampleLevel(uv, l0);
  return (1.f - a) * SampleLevel(uv, l0) + a * SampleLevel(uv, l0 + 1);
}

SurfaceParams MakeSurface(const Eigen::Vector3f& albedo, float roughness, float specular) {
  SurfaceParams s;
  s.albedo = albedo;
  const float r = std::clamp(roughness, 0.f, 1.f);
  s.alpha = std::max(r * r, kMinAlpha);
  s.f0 = std::clamp(specular, 0.f, 1.f);
  return s;
}

Eigen::Vector3f BrdfCos(const SurfaceParams& surface, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                        const Eigen::Vector3f& wi) {
  const float n_dot_l = n.dot(wi);
  if (n_dot_l <= 0.f) return Eigen::Vector3f::Zero();
  Eigen::Vector3f result = surface.albedo * (n_dot_l / kPi);
  const float n_dot_v = std::max(n.dot(wo), 1e-4f);
  if (surface.f0 > 0.f) {
    const Eigen::Vector3f h_unnormalised = wo + wi;
    const float h_norm = h_unnormalised.norm();
    if (h_norm > 1e-6f) {
      const Eigen::Vector3f h = h_unnormalised / h_norm;
      const float n_dot_h = std::max(n.dot(h), 0.f);
      const float v_dot_h = std::max(wo.dot(h), 0.f);
      const float a2 = surface.alpha * surface.alpha;
      const float denom = n_dot_h * n_dot_h * (a2 - 1.f) + 1.f;
      const float d = a2 / (kPi * denom * denom);
      // Height-correlated Smith visibility, G / (4 n.l n.v), Heitz 2014.
      const float lambda_v = n_dot_l * std::sqrt(n_dot_v * n_dot_v * (1.f - a2) + a2);
      const float lambda_l = n_dot_v * std::sqrt(n_dot_l * n_dot_l * (1.f - a2) + a2);
      const float vis = 0.5f / (lambda_v + lambda_l);
      const float one_minus = 1.f - v_dot_h;
      const float one_minus2 = one_minus * one_minus;
      const float fresnel = surface.f0 + (1.f - surface.f0) * one_minus2 * one_minus2 * one_minus;
      result.array() += d * vis * fresnel * n_dot_l;
    }
  }
  return result;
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

LightSample SampleLight(const LightShape& light, const Eigen::Vector3f& p_world, float s, float t) {
  LightSample out;
  if (light.type == Light::Type::kSun) {
    out.wi = -light.direction;
    out.distance = std::numeric_limits<float>::infinity();
    out.irradiance = light.radiant;
    return out;
  }
  Eigen::Vector3f p_light = light.position;
  if (light.type == Light::Type::kArea)
    p_light += (2.f * s - 1.f) * light.area_u + (2.f * t - 1.f) * light.area_v;
  const Eigen::Vector3f to_light = p_light - p_world;
  const float d2 = to_light.squaredNorm();
  if (!(d2 > 1e-12f)) return out;
  out.distance = std::sqrt(d2);
  out.wi = to_light / out.distance;
  switch (light.type) {
    case Light::Type::kPoint:
      out.irradiance = light.radiant / d2;
      break;
    case Light::Type::kSpot: {
      const float cos_axis = -out.wi.dot(light.direction);
      const float x = std::clamp(
          (cos_axis - light.cos_outer) / std::max(light.cos_inner - light.cos_outer, 1e-6f), 0.f, 1.f);
      out.irradiance = light.radiant * (x * x * (3.f - 2.f * x) / d2);  // smoothstep edge
      break;
    }
    case Light::Type::kArea: {
      // Radiance L over area A: E = L A cos_light / d^2 per sample.
      const float cos_light = -out.wi.dot(light.direction);
      if (cos_light <= 0.f) return out;
      out.irradiance = light.radiant * (light.area * cos_light / d2);
      break;
    }
    case Light::Type::kSun:
      break;
  }
  return out;
}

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
