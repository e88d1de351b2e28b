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
    const bool active = true;
    uint64_t lit, dark;
    AtLanes<1>(&geom_id, &prim_id, &u, &v, &active, &lit, &dark);
    return {lit, dark};
  }
  // At() for the `active` lanes of a packet, into lit[i] and dark[i] (0 for
  // the others), with the patch coordinates computed for all lanes at once.
  template <int N>
  void AtLanes(const unsigned* geom_id, const unsigned* prim_id, const float* u, const float* v,
               const bool* active, uint64_t* lit, uint64_t* dark) const {
    namespace stdx = std::experimental;
    using F = shading::Lanes<N>;
    using I = stdx::fixed_size_simd<int, N>;
    int first = 0;
    while (first < N && !active[first]) ++first;
    alignas(64) int origin[N], nu[N], nv[N], i[N], j[N];
    size_t offset[N];
    for (int k = 0; k < N; ++k) {
      // Inactive lanes borrow the first active lane's triangle.
      const int lane = active[k] ? k : first;
      const TrianglePatches& t =
          lane < N ? triangles_[first_triangle_[geom_id[lane]] + prim_id[lane]] : TrianglePatches{};
      origin[k] = t.origin;
      nu[k] = t.nu;
      nv[k] = t.nv;
      offset[k] = t.offset;
    }
    const F bu(u, stdx::element_aligned), bv(v, stdx::element_aligned), bw = 1.f - bu - bv;
    const F o = stdx::static_simd_cast<F>(I(origin, stdx::element_aligned));
    const I inu(nu, stdx::element_aligned), inv(nv, stdx::element_aligned);
    // Barycentrics (origin + 1) % 3 and (origin + 2) % 3 of (w, u, v), in
    // patches; the clamps also catch values a rounding error puts outside [0, 1].
    const F a =
        shading::Select(o == 0.f, bu, shading::Select(o == 1.f, bv, bw)) * stdx::static_simd_cast<F>(inu);
    const F c =
        shading::Select(o == 0.f, bv, shading::Select(o == 1.f, bw, bu)) * stdx::static_simd_cast<F>(inv);
    const auto cell = [](const F& x, const I& count) {
      return stdx::min(stdx::static_simd_cast<I>(shading::Select(x > 0.f, x, F(0.f))), count - 1);
    };
    cell(a, inu).copy_to(i, stdx::element_aligned);
    cell(c, inv).copy_to(j, stdx::element_aligned);
    for (int k = 0; k < N; ++k) {
      lit[k] = dark[k] = 0;
      if (!active[k]) continue;
      const Visibility patch = Patch(offset[k] + static_cast<size_t>(j[k]) * nu[k] + i[k]);
      lit[k] = patch.lit;
      dark[k] = patch.dark;
    }
  }

 private:
  Visibility Patch(size_t index) const {
    const uint32_t* w = &patch_words_[index * words_per_patch_];
    switch (words_per_patch_) {
      case 1:
        return {w[0] & 0xFFFFu, w[0] >> 16};
      case 2:
        return {w[0], w[1]};
      default:
        return {w[0] | uint64_t{w[1]} << 32, w[2] | uint64_t{w[3]} << 32};
    }
  }
  void SetPatch(size_t index, const Visibility& v) {
    uint32_t* w = &patch_words_[index * words_per_patch_];
    switch (words_per_patch_) {
      case 1:
        w[0] = static_cast<uint32_t>(v.lit | v.dark << 16);
        break;
      case 2:
        w[0] = static_cast<uint32_t>(v.lit);
        w[1] = static_cast<uint32_t>(v.dark);
        break;
      default:
        w[0] = static_cast<uint32_t>(v.lit);
        w[1] = static_cast<uint32_t>(v.lit >> 32);
        w[2] = static_cast<uint32_t>(v.dark);
        w[3] = static_cast<uint32_t>(v.dark >> 32);
    }
  }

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
