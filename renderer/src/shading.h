// Shading building blocks of the renderer backends: sRGB transfer curves, the
// filmic tone curve, mip-mapped linear textures, the BRDF and light sampling.
// The sensor models re-encode with the same curve (ToneMapToSrgb8).
// Conventions: Lambert diffuse is albedo / pi, so a plane of albedo rho facing
// a point light of intensity I at distance d reflects L = rho / pi * I / d^2.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "simslam/core/image.h"
#include "simslam/scenes/scene.h"

namespace simslam::shading {

inline constexpr float kPi = std::numbers::pi_v<float>;

// The IEC 61966-2-1 curves on [0, 1] (inputs are clamped).
float SrgbToLinear(float srgb);
float LinearToSrgb(float linear);
// Decodes one 8-bit sRGB value (table lookup).
float SrgbByteToLinear(uint8_t srgb);
// Display-linear [0, 1] value -> 8-bit sRGB, rounded: the exact curve
// sampled at 64 Ki points over [0, 1] (within 0.05 of a code value), held
// as the first sample index of each code so the lookup stays in L1 cache.
inline uint8_t LinearToSrgbByte(float linear);
inline constexpr int kEncodeSamples = 65536;
inline constexpr int kEncodeBucketShift = 6;  // coarse buckets of 64 samples
struct SrgbEncodeSteps {
  uint32_t first_sample[257];                                 // of code k; [256] = past the end
  uint8_t bucket_code[kEncodeSamples >> kEncodeBucketShift];  // code at each bucket's first sample
};
const SrgbEncodeSteps& EncodeSteps();

// ACES filmic curve fitted by Narkowicz (2015): 0 -> 0, monotonic, saturates
// to 1 at x ~ 7.24 (clamped there), so highlights roll off instead of clipping.
inline float FilmicToneCurve(float x) {
  if (!(x > 0.f)) return 0.f;
  const float y = (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
  return y < 1.f ? y : 1.f;
}

// A texture decoded to linear RGB with its box-filtered mip chain, built once
// at scene upload. Texture coordinates follow the OpenGL/OBJ convention:
// (0, 0) is the bottom-left corner of the image, and they repeat outside [0, 1].
class MipTexture {
 public:
  explicit MipTexture(const ImageRgb8& srgb);

  // Trilinear lookup; `lod` is log2 of the footprint in level-0 texels
  // (<= 0 = the full-resolution level, clamped at the 1x1 level).
  Eigen::Vector3f Sample(const Eigen::Vector2f& uv, float lod) const;
  // Bilinear lookup in one level.
  Eigen::Vector3f SampleLevel(const Eigen::Vector2f& uv, int level) const {
    return Bilinear(uv, levels_[std::clamp(level, 0, levels() - 1)]).head<3>().matrix();
  }
  int levels() const { return static_cast<int>(levels_.size()); }
  // Geometric mean of the level-0 width and height, the texel count per unit
  // of texture coordinate used to convert a footprint into a level.
  float texels_per_uv() const { return texels_per_uv_; }

 private:
  struct Level {
    int width = 0;
    int height = 0;
    float inv_width = 1.f, inv_height = 1.f;
    // Row-major, row 0 = image top; RGB and a zero, so a texel is one
    // aligned 4-float load and the filter runs on all channels at once.
    std::vector<Eigen::Array4f> texels;
  };
  static Eigen::Array4f Bilinear(const Eigen::Vector2f& uv, const Level& l);
  std::vector<Level> levels_;
  float texels_per_uv_ = 1.f;
};

// GGX microfacet specular (Smith height-correlated visibility, Schlick
// Fresnel) plus Lambert diffuse, times cos(theta_i): the factor that turns
// irradiance-per-cosine from a light into reflected radiance. `n`, `wo`
// (towards the viewer) and `wi` (towards the light) are unit vectors.
struct SurfaceParams {
  Eigen::Vector3f albedo{0.8f, 0.8f, 0.8f};  // linear diffuse reflectance
  float alpha = 0.64f;  // GGX alpha = roughness^2 (clamped so highlights stay resolvable)
  float f0 = 0.04f;     // specular reflectance at normal incidence
};
SurfaceParams MakeSurface(const Eigen::Vector3f& albedo, float roughness, float specular);
inline Eigen::Vector3f BrdfCos(const SurfaceParams& surface, const Eigen::Vector3f& n,
                               const Eigen::Vector3f& wo, const Eigen::Vector3f& wi);

// A scene light with what sampling needs precomputed once.
struct LightShape {
  explicit LightShape(const Light& light);
  Light::Type type;
  Eigen::Vector3f position;   // point, spot, area centre
  Eigen::Vector3f direction;  // unit: spot axis, area normal, sun travel direction
  Eigen::Vector3f area_u, area_v;
  Eigen::Vector3f radiant;                 // colour x intensity
  float area = 0.f;                        // area lights: 4 |u x v|
  float cos_inner = 1.f, cos_outer = 0.f;  // spot cone
};

// One sample of a light seen from a surface point: the unit direction and
// distance to sample (infinite for the sun), and the irradiance it delivers on
// a plane facing it (before the surface cosine and shadowing). Zero irradiance
// means the point is outside the light's cone or behind its emitting side.
struct LightSample {
  Eigen::Vector3f wi = Eigen::Vector3f::Zero();
  float distance = 0.f;
  Eigen::Vector3f irradiance = Eigen::Vector3f::Zero();
};
// (s, t) in [0, 1)^2 picks the point on an area light (centre at 0.5, 0.5);
// other light types ignore it. Area lights emit from the side their
// direction points to; each sample carries the whole light's irradiance, so
// the caller averages several.
inline LightSample SampleLight(const LightShape& light, const Eigen::Vector3f& p_world, float s, float t);

// Cell `index` of a stratified pattern of `count` points in the unit square
// (a cols x rows grid, cols = ceil(sqrt(count))), jittered by (ju, jv) in
// [0, 1): the pattern for supersampling, area lights and ambient occlusion.
Eigen::Vector2f StratifiedPoint(int index, int count, float ju, float jv);

// Cosine-weighted direction around unit `n` for (s, t) in [0, 1)^2.
Eigen::Vector3f CosineHemisphere(const Eigen::Vector3f& n, float s, float t);

// Inline definitions of the per-sample hot paths.

inline uint8_t LinearToSrgbByte(float linear) {
  // The negated comparison also sends NaN to 0.
  if (!(linear > 0.f)) return 0;
  if (linear >= 1.f) return 255;
  const auto sample = static_cast<uint32_t>(linear * (kEncodeSamples - 1) + 0.5f);
  const SrgbEncodeSteps& steps = EncodeSteps();
  // A bucket spans at most a few codes (the curve is steepest near 0).
  int code = steps.bucket_code[sample >> kEncodeBucketShift];
  while (sample >= steps.first_sample[code + 1]) ++code;
  return static_cast<uint8_t>(code);
}

inline Eigen::Vector3f BrdfCos(const SurfaceParams& surface, const Eigen::Vector3f& n,
                               const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) {
  const float n_dot_l = n.dot(wi);
  if (n_dot_l <= 0.f) return Eigen::Vector3f::Zero();
  Eigen::Vector3f result = surface.albedo * (n_dot_l / kPi);
  const float n_dot_v = std::max(n.dot(wo), 1e-4f);
  if (surface.f0 > 0.f) {
    const Eigen::Vector3f h_unnormalised = wo + wi;
    const float h_norm = h_unnormalised.norm();
    if (h_norm > 1e-6f) {
      const float inv_h_norm = 1.f / h_norm;
      const float n_dot_h = std::max(n.dot(h_unnormalised) * inv_h_norm, 0.f);
      const float v_dot_h = std::max(wo.dot(h_unnormalised) * inv_h_norm, 0.f);
      const float a2 = surface.alpha * surface.alpha;
      const float denom = n_dot_h * n_dot_h * (a2 - 1.f) + 1.f;
      // Height-correlated Smith visibility, G / (4 n.l n.v), Heitz 2014.
      const float lambda_v = n_dot_l * std::sqrt(n_dot_v * n_dot_v * (1.f - a2) + a2);
      const float lambda_l = n_dot_v * std::sqrt(n_dot_l * n_dot_l * (1.f - a2) + a2);
      // D * V = a2 / (pi denom^2) * 0.5 / (lambda_v + lambda_l), one division.
      const float d_vis = 0.5f * a2 / (kPi * denom * denom * (lambda_v + lambda_l));
      const float one_minus = 1.f - v_dot_h;
      const float one_minus2 = one_minus * one_minus;
      const float fresnel = surface.f0 + (1.f - surface.f0) * one_minus2 * one_minus2 * one_minus;
      result.array() += d_vis * fresnel * n_dot_l;
    }
  }
  return result;
}

inline LightSample SampleLight(const LightShape& light, const Eigen::Vector3f& p_world, float s, float t) {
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

inline Eigen::Array4f MipTexture::Bilinear(const Eigen::Vector2f& uv, const Level& l) {
  // Texel centres sit at half-integers; v = 0 is the bottom row.
  const float w = static_cast<float>(l.width), h = static_cast<float>(l.height);
  const float fx = uv.x() * w - 0.5f;
  const float fy = (1.f - uv.y()) * h - 0.5f;
  const float x_floor = std::floor(fx), y_floor = std::floor(fy);
  const float ax = fx - x_floor, ay = fy - y_floor;
  // Repeat addressing in float (an integer modulo per lookup costs more than
  // the rest of the filter).
  const int x0 =
      std::clamp(static_cast<int>(x_floor - w * std::floor(x_floor * l.inv_width)), 0, l.width - 1);
  const int y0 =
      std::clamp(static_cast<int>(y_floor - h * std::floor(y_floor * l.inv_height)), 0, l.height - 1);
  const int x1 = x0 + 1 == l.width ? 0 : x0 + 1, y1 = y0 + 1 == l.height ? 0 : y0 + 1;
  const Eigen::Array4f* row0 = &l.texels[static_cast<size_t>(y0) * l.width];
  const Eigen::Array4f* row1 = &l.texels[static_cast<size_t>(y1) * l.width];
  return (1.f - ay) * ((1.f - ax) * row0[x0] + ax * row0[x1]) + ay * ((1.f - ax) * row1[x0] + ax * row1[x1]);
}

inline Eigen::Vector3f MipTexture::Sample(const Eigen::Vector2f& uv, float lod) const {
  if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) return levels_.back().texels[0].head<3>().matrix();
  const float max_lod = static_cast<float>(levels() - 1);
  const float clamped = std::isfinite(lod) ? std::clamp(lod, 0.f, max_lod) : max_lod;
  const int l0 = static_cast<int>(clamped);
  const float a = clamped - static_cast<float>(l0);
  const Level& fine = levels_[static_cast<size_t>(l0)];
  if (a == 0.f) return Bilinear(uv, fine).head<3>().matrix();
  const Level& coarse = levels_[static_cast<size_t>(l0 + 1)];
  return ((1.f - a) * Bilinear(uv, fine) + a * Bilinear(uv, coarse)).head<3>().matrix();
}

}  // namespace simslam::shading
