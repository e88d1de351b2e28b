// Precomputed light visibility over surface patches for the Embree backend.
// The scene and its lights are static, so whether a surface point sees a
// light does not depend on the view: every triangle is cut into patches of
// about `patch_size`, visibility is traced once at upload from a lattice of
// points over each triangle, and a patch whose neighbourhood agrees is marked
// wholly lit or wholly dark. Shading then traces shadow rays only where a
// patch is mixed (near shadow edges), which is a small share of the pixels.
#pragma once

#include <embree3/rtcore.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "embree_light_grid.h"
#include "shading.h"
#include "simslam/scenes/scene.h"

namespace simslam {

// Shadow and AO rays (of shading and of the atlas alike) start this far off the
// surface, in metres: well above the float error of hit points in a
// room-sized scene, below any modelled gap ...
inline constexpr float kShadowRayOffset = 1e-4f;
// ... and end this fraction of the distance short of the light sample, so a
// lamp shade modelled at the light does not shadow it.
inline constexpr float kShadowRayEndGap = 1e-4f;

class ShadowAtlas {
 public:
  // Bit l of `lit`: every point of the patch sees light l (for soft area
  // lights: all of the light); bit l of `dark`: no point sees any of it.
  // Lights in neither need shadow rays.
  struct Visibility {
    uint64_t lit = 0;
    uint64_t dark = 0;
  };

  // No patches: every light is traced.
  ShadowAtlas() = default;
  // `soft_area_lights`: shading samples the whole area of area lights (else
  // only their centre, as hard shadows do). Scenes with more than 64 lights
  // or 2 M triangles get no atlas (every light is traced). The lattice
  // points see a light when segments from them to its centre (and, for soft
  // area lights, its corners) are unoccluded by `occluder_mask` geometry; a
  // patch keeps a verdict only when the lattice points of its 4x4
  // neighbourhood all agree, so a shadow feature must be narrower than a
  // patch to slip between them.
  ShadowAtlas(RTCScene rtc_scene, unsigned occluder_mask, const Scene& scene,
              const std::vector<shading::LightShape>& lights, const LightGrid& light_grid,
              bool soft_area_lights, float patch_size);

  bool empty() const { return patch_words_.empty(); }
  // The patch of the hit (geometry, primitive, Embree barycentrics u, v).
  Visibility At(unsigned geom_id, unsigned prim_id, float u, float v) const {
    const TrianglePatches& t = triangles_[first_triangle_[geom_id] + prim_id];
    const float b[3] = {1.f - u - v, u, v};
    const float a = b[(t.origin + 1) % 3] * static_cast<float>(t.nu);
    const float c = b[(t.origin + 2) % 3] * static_cast<float>(t.nv);
    // The clamps also catch barycentrics a rounding error puts outside [0, 1].
    const int i = a > 0.f ? std::min(static_cast<int>(a), t.nu - 1) : 0;
    const int j = c > 0.f ? std::min(static_cast<int>(c), t.nv - 1) : 0;
    const uint32_t* w = &patch_words_[(t.offset + static_cast<size_t>(j) * t.nu + i) * words_per_patch_];
    switch (words_per_patch_) {
      case 1:
        return {w[0] & 0xFFFFu, w[0] >> 16};
      case 2:
        return {w[0], w[1]};
      default:
        return {w[0] | uint64_t{w[1]} << 32, w[2] | uint64_t{w[3]} << 32};
    }
  }

 private:
  // A triangle's nu x nv patches over the parallelogram spanned by the edges
  // from corner `origin`, row-major from patch number `offset`.
  struct TrianglePatches {
    size_t offset = 0;
    int nu = 1, nv = 1;
    int origin = 0;
  };
  std::vector<size_t> first_triangle_;  // per geometry id
  std::vector<TrianglePatches> triangles_;
  // Each patch's lit bits then its dark bits, in fields of 16, 32 or 64 bits
  // (the fewest that hold every light): 1, 2 or 4 words per patch. Lookups
  // miss the cache, so the fewer bytes the better: with the default
  // apartment's 11 lights, 4 bytes instead of 16 took 1.2 of 32 ms CPU off a
  // `fast` frame.
  std::vector<uint32_t> patch_words_;
  int words_per_patch_ = 1;
};

}  // namespace simslam
