// Shading building blocks of the renderer backends: sRGB transfer curves, the
// filmic tone curve, mip-mapped linear textures, the BRDF and light sampling.
// The sensor models re-encode with the same curve (ToneMapToSrgb8).
// Conventions: Lambert diffuse is albedo / pi, so a plane of albedo rho facing
// a point light of intensity I at distance d reflects L = rho / pi * I / d^2.
#pragma once

#include <emmintrin.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <experimental/simd>
#include <limits>
#include <numbers>
#include <vector>

#include "simslam/core/image.h"
#include "simslam/scenes/scene.h"

namespace simslam::shading {

namespace stdx = std::experimental;

inline constexpr float kPi = std::numbers::pi_v<float>;

// The IEC 61966-2-1 curves on [0, 1] (inputs are clamped).
float SrgbToLinear(float srgb);
float LinearToSrgb(float linear);
// Decodes one 8-bit sRGB value (table lookup).
float SrgbByteToLinear(uint8_t srgb);
// Display-linear value -> 8-bit sRGB, rounded to the nearest code of the
// exact curve (values outside [0, 1] and NaN clamp).
inline uint8_t LinearToSrgbByte(float linear);
// The encoder's table: cells evenly spaced in sqrt(linear), which spreads
// the curve's steep start out so that no cell holds more than one code
// boundary (checked when the table is built); the code at a cell's start
// plus one comparison with the next boundary is then the rounded code.
inline constexpr int kEncodeCells = 1024;
struct SrgbEncodeTable {
  uint8_t cell_code[kEncodeCells];  // code of the cell's first value
  float first_linear[257];          // smallest linear value of code k; [256] = infinity
};
const SrgbEncodeTable& EncodeTable();
// LinearToSrgbByte of N values at once, into out[0, N).
template <int N>
void LinearToSrgbBytes(const stdx::fixed_size_simd<float, N>& linear, uint8_t* out);

// Shading code generic over its number type T: float for one sample, or
// Lanes<N> (std::experimental::simd) for N samples at once, one per lane of
// a ray packet, where every lane computes what the float code would. Light
// types and material fields that are uniform across a packet stay scalar.
template <int N>
using Lanes = stdx::fixed_size_simd<float, N>;

template <class T>
struct Vec3 {
  T x, y, z;
};
template <class T>
[[gnu::always_inline]] inline Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
[[gnu::always_inline]] inline Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
[[gnu::always_inline]] inline Vec3<T> operator*(const T& s, const Vec3<T>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T>
[[gnu::always_inline]] inline Vec3<T> operator*(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x * b.x, a.y * b.y, a.z * b.z};
}
template <class T>
[[gnu::always_inline]] inline T Dot(const Vec3<T>& a, const Vec3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
[[gnu::always_inline]] inline Vec3<T> Broadcast(const Eigen::Vector3f& v) {
  return {T(v.x()), T(v.y()), T(v.z())};
}

// The operations with different spellings for float and for lanes. The
// helpers are forced inline: as calls, each would pass its 64-byte lanes
// through memory.
[[gnu::always_inline]] inline float Select(bool c, float a, float b) { return c ? a : b; }
[[gnu::always_inline]] inline float Min(float a, float b) { return std::min(a, b); }
[[gnu::always_inline]] inline float Max(float a, float b) { return std::max(a, b); }
[[gnu::always_inline]] inline float Sqrt(float a) { return std::sqrt(a); }
template <class A>
[[gnu::always_inline]] inline stdx::simd<float, A> Select(const stdx::simd_mask<float, A>& c,
                                                          const stdx::simd<float, A>& a,
                                                          const stdx::simd<float, A>& b) {
  stdx::simd<float, A> r = b;
  where(c, r) = a;
  return r;
}
template <class A>
[[gnu::always_inline]] inline stdx::simd<float, A> Min(const stdx::simd<float, A>& a,
                                                       const stdx::simd<float, A>& b) {
  return stdx::min(a, b);
}
template <class A>
[[gnu::always_inline]] inline stdx::simd<float, A> Max(const stdx::simd<float, A>& a,
                                                       const stdx::simd<float, A>& b) {
  return stdx::max(a, b);
}
template <class A>
[[gnu::always_inline]] inline stdx::simd<float, A> Sqrt(const stdx::simd<float, A>& a) {
  return stdx::sqrt(a);
}
template <class T, class C>
[[gnu::always_inline]] inline Vec3<T> Select(const C& c, const Vec3<T>& a, const Vec3<T>& b) {
  return {Select(c, a.x, b.x), Select(c, a.y, b.y), Select(c, a.z, b.z)};
}

// log2 of positive normal floats to within 3e-5: the exponent bits plus a
// least-squares quintic in the mantissa, exact at powers of two. It picks mip
// levels, where that is far below anything visible; libm's log2f lane by
// lane had been 2% of a `fast` frame.
template <int N>
[[gnu::always_inline]] inline Lanes<N> Log2(const Lanes<N>& x) {
  using I = stdx::fixed_size_simd<int, N>;
  const I bits = stdx::__proposed::simd_bit_cast<I>(x);
  const Lanes<N> exponent = stdx::static_simd_cast<Lanes<N>>((bits >> 23) - 127);
  const Lanes<N> t = stdx::__proposed::simd_bit_cast<Lanes<N>>((bits & 0x7fffff) | 0x3f800000) - 1.f;
  const Lanes<N> p =
      1.44182587f + t * (-0.708682923f + t * (0.415424722f + t * (-0.194426369f + t * 0.0458872202f)));
  return exponent + t * p;
}

// ACES filmic curve fitted by Narkowicz (2015): 0 -> 0, monotonic, saturates
// to 1 at x ~ 7.24 (clamped there), so highlights roll off instead of
// clipping; NaN and negative values map to 0.
template <class T>
[[gnu::always_inline]] inline T FilmicToneCurve(const T& x) {
  const T y = (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
  return Select(x > 0.f, Min(y, T(1.f)), T(0.f));
}

// A texture decoded to linear RGB with its box-filtered mip chain, built once
// at scene upload. Texture coordinates follow the OpenGL/OBJ convention:
// (0, 0) is the bottom-left corner of the image, and they repeat outside [0, 1].
class MipTexture {
 public:
  explicit MipTexture(const ImageRgb8& srgb);

  // Trilinear lookups of N lanes at once, of the lanes where `active` is set
  // (the others return zeros): `lod` is log2 of the footprint in level-0
  // texels (<= 0 = the full-resolution level, clamped at the 1x1 level).
  // Non-finite coordinates or levels read the 1x1 level.
  template <int N>
  Vec3<Lanes<N>> Sample(const Lanes<N>& u, const Lanes<N>& v, const Lanes<N>& lod, const bool* active) const;
  int levels() const { return static_cast<int>(levels_.size()); }
  // Geometric mean of the level-0 width and height, the texel count per unit
  // of texture coordinate used to convert a footprint into a level.
  float texels_per_uv() const { return texels_per_uv_; }

 private:
  struct Level {
    int width = 0;
    int height = 0;
    size_t offset = 0;  // of the level's first texel in texels_
  };
  // The four bilinear taps of each lane in one level: texel indices and
  // weights (the weights times `scale`).
  template <int N>
  struct Taps {
    stdx::fixed_size_simd<int, N> index[4];
    Lanes<N> weight[4];
  };
  template <int N>
  Taps<N> LevelTaps(const Lanes<N>& u, const Lanes<N>& v, const stdx::fixed_size_simd<int, N>& level,
                    const Lanes<N>& scale) const;

  static constexpr float kTexelScale = 1.f / 65535.f;
  std::vector<Level> levels_;
  // All levels, row-major, row 0 = image top; linear RGB and a zero in
  // 16-bit fixed point (a step of 1/65535, a few percent of the darkest
  // 8-bit sRGB step), so a texel is one 8-byte load and the filter runs on
  // all channels at once. Half the size of floats: textures are read from
  // beyond the L2 cache every frame.
  std::vector<std::array<uint16_t, 4>> texels_;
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
template <class T>
struct Surface {
  Vec3<T> albedo;
  T alpha, f0;
};
// What BrdfCos needs of the surface and the view alone, so that a shading
// point computes it once for all its lights.
template <class T>
struct BrdfView {
  T n_dot_v;        // clamped above 0
  T a2;             // alpha^2
  T lambda_v_root;  // sqrt(n.v^2 (1 - a2) + a2), Smith's view term without n.l
};
template <class T>
BrdfView<T> ViewTerms(const Surface<T>& surface, const Vec3<T>& n, const Vec3<T>& wo);
template <class T>
Vec3<T> BrdfCos(const Surface<T>& surface, const BrdfView<T>& view, const Vec3<T>& n, const Vec3<T>& wo,
                const Vec3<T>& wi);
template <class T>
Vec3<T> BrdfCos(const Surface<T>& surface, const Vec3<T>& n, const Vec3<T>& wo, const Vec3<T>& wi) {
  return BrdfCos(surface, ViewTerms(surface, n, wo), n, wo, wi);
}
inline Eigen::Vector3f BrdfCos(const SurfaceParams& surface, const Eigen::Vector3f& n,
                               const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) {
  const Vec3<float> r = BrdfCos(Surface<float>{Broadcast<float>(surface.albedo), surface.alpha, surface.f0},
                                Broadcast<float>(n), Broadcast<float>(wo), Broadcast<float>(wi));
  return {r.x, r.y, r.z};
}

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
template <class T>
struct LightSample {
  Vec3<T> wi;
  T distance;
  Vec3<T> irradiance;
};
// (s, t) in [0, 1)^2 picks the point on an area light (centre at 0.5, 0.5);
// other light types ignore it. Area lights emit from the side their
// direction points to; each sample carries the whole light's irradiance, so
// the caller averages several.
template <class T>
LightSample<T> SampleLight(const LightShape& light, const Vec3<T>& p_world, const T& s, const T& t);

// Cell `index` of a stratified pattern of `count` points in the unit square
// (a cols x rows grid, cols = ceil(sqrt(count))), jittered by (ju, jv) in
// [0, 1): the pattern for supersampling, area lights and ambient occlusion.
Eigen::Vector2f StratifiedPoint(int index, int count, float ju, float jv);

// Cosine-weighted direction around unit `n` for (s, t) in [0, 1)^2.
Eigen::Vector3f CosineHemisphere(const Eigen::Vector3f& n, float s, float t);

// Inline definitions of the per-sample hot paths.

template <int N>
void LinearToSrgbBytes(const stdx::fixed_size_simd<float, N>& linear, uint8_t* out) {
  using Ints = stdx::fixed_size_simd<int, N>;
  stdx::fixed_size_simd<float, N> x = stdx::min(linear, stdx::fixed_size_simd<float, N>(1.f));
  where(!(linear > 0.f), x) = 0.f;  // NaN too
  const Ints cell = stdx::min(stdx::static_simd_cast<Ints>(stdx::sqrt(x) * static_cast<float>(kEncodeCells)),
                              Ints(kEncodeCells - 1));
  alignas(64) int cells[N];
  alignas(64) float values[N];
  cell.copy_to(cells, stdx::element_aligned);
  x.copy_to(values, stdx::element_aligned);
  const SrgbEncodeTable& table = EncodeTable();
  for (int i = 0; i < N; ++i) {
    const int code = table.cell_code[cells[i]];
    out[i] = static_cast<uint8_t>(code + (values[i] >= table.first_linear[code + 1]));
  }
}

inline uint8_t LinearToSrgbByte(float linear) {
  uint8_t code;
  LinearToSrgbBytes(stdx::fixed_size_simd<float, 1>(linear), &code);
  return code;
}

template <class T>
[[gnu::always_inline]] inline BrdfView<T> ViewTerms(const Surface<T>& surface, const Vec3<T>& n,
                                                    const Vec3<T>& wo) {
  const T n_dot_v = Max(Dot(n, wo), T(1e-4f));
  const T a2 = surface.alpha * surface.alpha;
  return {n_dot_v, a2, Sqrt(n_dot_v * n_dot_v * (1.f - a2) + a2)};
}

template <class T>
[[gnu::always_inline]] inline Vec3<T> BrdfCos(const Surface<T>& surface, const BrdfView<T>& view,
                                              const Vec3<T>& n, const Vec3<T>& wo, const Vec3<T>& wi) {
  const T n_dot_l = Dot(n, wi);
  const T& n_dot_v = view.n_dot_v;
  const T diffuse = n_dot_l / kPi;
  const Vec3<T> h_unnormalised = wo + wi;
  const T h_norm = Sqrt(Dot(h_unnormalised, h_unnormalised));
  const T inv_h_norm = 1.f / Max(h_norm, T(1e-6f));
  const T n_dot_h = Max(Dot(n, h_unnormalised) * inv_h_norm, T(0.f));
  const T v_dot_h = Max(Dot(wo, h_unnormalised) * inv_h_norm, T(0.f));
  const T& a2 = view.a2;
  const T denom = n_dot_h * n_dot_h * (a2 - 1.f) + 1.f;
  // Height-correlated Smith visibility, G / (4 n.l n.v), Heitz 2014.
  const T lambda_v = n_dot_l * view.lambda_v_root;
  const T lambda_l = n_dot_v * Sqrt(n_dot_l * n_dot_l * (1.f - a2) + a2);
  // D * V = a2 / (pi denom^2) * 0.5 / (lambda_v + lambda_l), one division.
  const T d_vis = 0.5f * a2 / (kPi * denom * denom * (lambda_v + lambda_l));
  const T one_minus = 1.f - v_dot_h;
  const T one_minus2 = one_minus * one_minus;
  const T fresnel = surface.f0 + (1.f - surface.f0) * one_minus2 * one_minus2 * one_minus;
  const T specular = Select(surface.f0 > 0.f && h_norm > 1e-6f, d_vis * fresnel * n_dot_l, T(0.f));
  const Vec3<T> result = {surface.albedo.x * diffuse + specular, surface.albedo.y * diffuse + specular,
                          surface.albedo.z * diffuse + specular};
  return Select(n_dot_l > 0.f, result, Vec3<T>{T(0.f), T(0.f), T(0.f)});
}

template <class T>
[[gnu::always_inline]] inline LightSample<T> SampleLight(const LightShape& light, const Vec3<T>& p_world,
                                                         const T& s, const T& t) {
  const T zero(0.f);
  if (light.type == Light::Type::kSun) {
    return {Broadcast<T>(-light.direction), T(std::numeric_limits<float>::infinity()),
            Broadcast<T>(light.radiant)};
  }
  Vec3<T> p_light = Broadcast<T>(light.position);
  if (light.type == Light::Type::kArea) {
    const T su = 2.f * s - 1.f, tv = 2.f * t - 1.f;
    p_light = p_light + su * Broadcast<T>(light.area_u) + tv * Broadcast<T>(light.area_v);
  }
  const Vec3<T> to_light = p_light - p_world;
  const T d2 = Dot(to_light, to_light);
  const T distance = Sqrt(d2);
  const Vec3<T> wi = (1.f / Max(distance, T(1e-6f))) * to_light;
  T scale = zero;  // irradiance per unit radiant
  switch (light.type) {
    case Light::Type::kPoint:
      scale = 1.f / d2;
      break;
    case Light::Type::kSpot: {
      const T cos_axis = -Dot(wi, Broadcast<T>(light.direction));
      const T x =
          Min(Max((cos_axis - light.cos_outer) / std::max(light.cos_inner - light.cos_outer, 1e-6f), zero),
              T(1.f));
      scale = x * x * (3.f - 2.f * x) / d2;  // smoothstep edge
      break;
    }
    case Light::Type::kArea: {
      // Radiance L over area A: E = L A cos_light / d^2 per sample.
      const T cos_light = -Dot(wi, Broadcast<T>(light.direction));
      scale = Select(cos_light > 0.f, light.area * cos_light / d2, zero);
      break;
    }
    case Light::Type::kSun:
      break;
  }
  scale = Select(d2 > 1e-12f, scale, zero);
  return {wi, distance, scale * Broadcast<T>(light.radiant)};
}

template <int N>
[[gnu::flatten]] MipTexture::Taps<N> MipTexture::LevelTaps(const Lanes<N>& u, const Lanes<N>& v,
                                                           const stdx::fixed_size_simd<int, N>& level,
                                                           const Lanes<N>& scale) const {
  using F = Lanes<N>;
  using I = stdx::fixed_size_simd<int, N>;
  alignas(64) int level_lanes[N], width_lanes[N], height_lanes[N], offset_lanes[N];
  level.copy_to(level_lanes, stdx::element_aligned);
  for (int i = 0; i < N; ++i) {
    const Level& l = levels_[static_cast<size_t>(level_lanes[i])];
    width_lanes[i] = l.width;
    height_lanes[i] = l.height;
    offset_lanes[i] = static_cast<int>(l.offset);
  }
  const I width(width_lanes, stdx::element_aligned), height(height_lanes, stdx::element_aligned);
  const F w = stdx::static_simd_cast<F>(width), h = stdx::static_simd_cast<F>(height);
  // floor() for |x| < 2^31, which the clamp below guarantees (coordinates
  // that large have no sub-texel precision left anyway).
  const auto floor = [](const F& x) {
    F t = stdx::static_simd_cast<F>(stdx::static_simd_cast<I>(x));
    where(t > x, t) -= 1.f;
    return t;
  };
  constexpr float kMaxTexel = 1e9f;
  // Texel centres sit at half-integers; v = 0 is the bottom row.
  const F fx = stdx::clamp(u * w - 0.5f, F(-kMaxTexel), F(kMaxTexel));
  const F fy = stdx::clamp((1.f - v) * h - 0.5f, F(-kMaxTexel), F(kMaxTexel));
  const F x_floor = floor(fx), y_floor = floor(fy);
  const F ax = fx - x_floor, ay = fy - y_floor;
  // Repeat addressing in float (an integer modulo costs more than the rest
  // of the filter).
  const I x0 = stdx::clamp(stdx::static_simd_cast<I>(x_floor - w * floor(x_floor / w)), I(0), width - 1);
  const I y0 = stdx::clamp(stdx::static_simd_cast<I>(y_floor - h * floor(y_floor / h)), I(0), height - 1);
  I x1 = x0 + 1, y1 = y0 + 1;
  where(x1 == width, x1) = 0;
  where(y1 == height, y1) = 0;
  const I offset(offset_lanes, stdx::element_aligned);
  const I row0 = offset + y0 * width, row1 = offset + y1 * width;
  const F top = (1.f - ay) * scale, bottom = ay * scale;
  return {{row0 + x0, row0 + x1, row1 + x0, row1 + x1},
          {(1.f - ax) * top, ax * top, (1.f - ax) * bottom, ax * bottom}};
}

template <int N>
[[gnu::flatten]] Vec3<Lanes<N>> MipTexture::Sample(const Lanes<N>& u, const Lanes<N>& v, const Lanes<N>& lod,
                                                   const bool* active) const {
  using F = Lanes<N>;
  using I = stdx::fixed_size_simd<int, N>;
  const auto finite = stdx::isfinite(u) && stdx::isfinite(v);
  const float max_lod = static_cast<float>(levels() - 1);
  F clamped(max_lod);
  where(finite && stdx::isfinite(lod), clamped) = stdx::clamp(lod, F(0.f), F(max_lod));
  const I fine = stdx::static_simd_cast<I>(clamped);  // floor: clamped >= 0
  const F a = clamped - stdx::static_simd_cast<F>(fine);
  const F safe_u = Select(finite, u, F(0.5f)), safe_v = Select(finite, v, F(0.5f));
  // Where the coarser level's weight is 0 (magnified, or already at the
  // coarsest level) its taps would add +0, so they are skipped.
  bool blend[N];
  (a > 0.f).copy_to(blend, stdx::element_aligned);
  bool any_blend = false;
  for (int i = 0; i < N; ++i) any_blend |= (blend[i] &= active[i]);
  Taps<N> taps[2] = {LevelTaps(safe_u, safe_v, fine, (1.f - a) * kTexelScale)};
  if (any_blend) taps[1] = LevelTaps(safe_u, safe_v, stdx::min(fine + 1, I(levels() - 1)), a * kTexelScale);
  alignas(64) int index[2][4][N];
  alignas(64) float weight[2][4][N];
  for (int l = 0; l < 1 + any_blend; ++l) {
    for (int k = 0; k < 4; ++k) {
      taps[l].index[k].copy_to(index[l][k], stdx::element_aligned);
      taps[l].weight[k].copy_to(weight[l][k], stdx::element_aligned);
    }
  }
  alignas(64) float rgb[3][N];
  for (int i = 0; i < N; ++i) {
    __m128 sum = _mm_setzero_ps();
    if (active[i]) {
      for (int l = 0; l < 1 + blend[i]; ++l) {
        for (int k = 0; k < 4; ++k) {
          const __m128i bits = _mm_loadl_epi64(
              reinterpret_cast<const __m128i*>(texels_[static_cast<size_t>(index[l][k][i])].data()));
          const __m128 texel = _mm_cvtepi32_ps(_mm_unpacklo_epi16(bits, _mm_setzero_si128()));
          sum = _mm_add_ps(sum, _mm_mul_ps(_mm_set1_ps(weight[l][k][i]), texel));
        }
      }
    }
    alignas(16) float out[4];
    _mm_store_ps(out, sum);
    for (int c = 0; c < 3; ++c) rgb[c][i] = out[c];
  }
  return {F(rgb[0], stdx::element_aligned), F(rgb[1], stdx::element_aligned),
          F(rgb[2], stdx::element_aligned)};
}

}  // namespace simslam::shading
