// Shading building blocks of the renderer backends: sRGB transfer curves, the
// filmic tone curve, mip-mapped linear textures, the BRDF and light sampling.
// The sensor models re-encode with the same curve (ToneMapToSrgb8).
// Conventions: Lambert diffuse is albedo / pi, so a plane of albedo rho facing
// a point light of intensity I at distance d reflects L = rho / pi * I / d^2.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "simslam/core/image.h"
#include "simslam/scenes/scene.h"

namespace simslam::shading {

// The IEC 61966-2-1 curves on [0, 1] (inputs are clamped).
float SrgbToLinear(float srgb);
float LinearToSrgb(float linear);
// Decodes one 8-bit sRGB value (table lookup).
float SrgbByteToLinear(uint8_t srgb);
// Display-linear [0, 1] value -> 8-bit sRGB, rounded (a 64 Ki-entry table,
// within 0.05 of a code value of the exact curve).
uint8_t LinearToSrgbByte(float linear);

// ACES filmic curve fitted by Narkowicz (2015): 0 -> 0, monotonic, saturates
// to 1 at x ~ 7.24 (clamped there), so highlights roll off instead of clipping.
float FilmicToneCurve(float x);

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
  Eigen::Vector3f SampleLevel(const Eigen::Vector2f& uv, int level) const;
  int levels() const { return static_cast<int>(levels_.size()); }
  // Geometric mean of the level-0 width and height, the texel count per unit
  // of texture coordinate used to convert a footprint into a level.
  float texels_per_uv() const { return texels_per_uv_; }

 private:
  struct Level {
    int width = 0;
    int height = 0;
    std::vector<Eigen::Vector3f> texels;  // row-major, row 0 = image top
  };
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
Eigen::Vector3f BrdfCos(const SurfaceParams& surface, const Eigen::Vector3f& n, const Eigen::Vector3f& wo,
                        const Eigen::Vector3f& wi);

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
LightSample SampleLight(const LightShape& light, const Eigen::Vector3f& p_world, float s, float t);

// Cell `index` of a stratified pattern of `count` points in the unit square
// (a cols x rows grid, cols = ceil(sqrt(count))), jittered by (ju, jv) in
// [0, 1): the pattern for supersampling, area lights and ambient occlusion.
Eigen::Vector2f StratifiedPoint(int index, int count, float ju, float jv);

// Cosine-weighted direction around unit `n` for (s, t) in [0, 1)^2.
Eigen::Vector3f CosineHemisphere(const Eigen::Vector3f& n, float s, float t);

}  // namespace simslam::shading
