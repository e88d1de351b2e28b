// The shadow atlas (see embree_shadow_atlas.h).
#include "embree_shadow_atlas.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "embree_mesh.h"

namespace simslam {
namespace {

constexpr int kMaxLights = 64;
// Lattice points sit this far inside their triangle, towards its centroid,
// so a point on an edge that touches other geometry (a box on the floor, a
// wall corner) does not start its rays inside that geometry.
constexpr float kInset = 1e-3f;
// A light sample this close to a triangle's plane (metres) is grazing: which
// side it lights is not trusted, and the triangle traces that light.
constexpr float kGrazing = 1e-3f;
// Bounds on memory (16 bytes a patch): a scene that needs more gets coarser
// patches.
constexpr size_t kMaxPatches = size_t{1} << 23;
constexpr size_t kMaxAtlasTriangles = kMaxPatches / 4;
constexpr int kMaxSide = 4096;  // patches along one triangle edge
constexpr int kPacket = 16;     // rays per rtcOccluded16 packet
// Lattice points of the neighbourhood a patch's verdict needs: its corners
// and one more ring (patch i uses points i - 1 .. i + 2).
constexpr int kRingBefore = 1, kRingAfter = 2;

// A triangle's patch lattice: points q0 + a e1 + c e2 for a, c on the grid.
struct Lattice {
  Eigen::Vector3f q0, e1, e2, normal, centroid;
  int nu = 1, nv = 1, origin = 0;
};

Lattice MakeLattice(const Mesh& mesh, const Eigen::Vector3i& tri, float patch_size) {
  const Eigen::Vector3f p[3] = {mesh.positions[tri[0]], mesh.positions[tri[1]], mesh.positions[tri[2]]};
  Lattice out;
  // The corner with the angle nearest 90 degrees spans the least skewed
  // parallelogram, so the fewest patches fall outside the triangle.
  float best = -1.f;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3f a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
    const float norms = a.norm() * b.norm();
    const float sine = norms > 0.f ? a.cross(b).norm() / norms : 0.f;
    if (sine > best) {
      best = sine;
      out.origin = k;
    }
  }
  out.q0 = p[out.origin];
  out.e1 = p[(out.origin + 1) % 3] - out.q0;
  out.e2 = p[(out.origin + 2) % 3] - out.q0;
  const Eigen::Vector3f cross = out.e1.cross(out.e2);
  out.normal = cross.norm() > 0.f ? Eigen::Vector3f(cross.normalized()) : Eigen::Vector3f::UnitZ();
  out.centroid = (p[0] + p[1] + p[2]) / 3.f;
  const auto cells = [patch_size](float length) {
    return std::clamp(static_cast<int>(std::ceil(length / patch_size)), 1, kMaxSide);
  };
  out.nu = cells(out.e1.norm());
  out.nv = cells(out.e2.norm());
  return out;
}

// Patch (i, j) meets the triangle (a + c <= 1 at its first corner).
bool PatchInside(const Lattice& l, int i, int j) {
  return static_cast<float>(i) / l.nu + static_cast<float>(j) / l.nv <= 1.f + 1e-6f;
}

Eigen::Vector3f LatticePoint(const Lattice& l, int i, int j) {
  float a = static_cast<float>(i) / l.nu, c = static_cast<float>(j) / l.nv;
  if (a + c > 1.f) {  // beyond the far edge: onto it
    const float s = a + c;
    a /= s;
    c /= s;
  }
  Eigen::Vector3f p = l.q0 + a * l.e1 + c * l.e2;
  const Eigen::Vector3f to_centroid = l.centroid - p;
  const float d = to_centroid.norm();
  p += d > kInset ? Eigen::Vector3f(to_centroid * (kInset / d)) : to_centroid;
  return p;
}

// What one light looks like from a triangle's plane.
struct LightSide {
  bool usable = false;  // all targets strictly on one side (else the light is traced)
  float sign = 1.f;     // the side, along the lattice normal
};

}  // namespace

ShadowAtlas::ShadowAtlas(RTCScene rtc_scene, unsigned occluder_mask, const Scene& scene,
                         const std::vector<shading::LightShape>& lights, const LightGrid& light_grid,
                         bool soft_area_lights, float patch_size) {
  const int light_count = static_cast<int>(lights.size());
  if (light_count == 0 || light_count > kMaxLights || !(patch_size > 0.f)) return;
  // Every triangle has at least one patch, so coarsening can only fit
  // meshes of up to kMaxPatches triangles; bigger ones trace every light.
  size_t triangle_count = 0;
  for (const Mesh& mesh : scene.meshes) triangle_count += mesh.triangles.size();
  if (triangle_count > kMaxAtlasTriangles) return;

  std::vector<std::vector<Eigen::Vector3f>> targets;
  for (const auto& light : lights) targets.push_back(LightTargetPoints(light, soft_area_lights));

  // Lattices, coarsened until the patches fit the memory bound.
  std::vector<Lattice> lattices;
  for (float size = patch_size;; size *= 1.25f) {
    lattices.clear();
    first_triangle_.clear();
    size_t total = 0;
    for (const Mesh& mesh : scene.meshes) {
      first_triangle_.push_back(lattices.size());
      for (const Eigen::Vector3i& tri : mesh.triangles) {
        lattices.push_back(MakeLattice(mesh, tri, size));
        total += static_cast<size_t>(lattices.back().nu) * lattices.back().nv;
      }
    }
    if (total <= kMaxPatches) break;
  }
  triangles_.resize(lattices.size());
  size_t total = 0;
  for (size_t t = 0; t < lattices.size(); ++t) {
    triangles_[t] = {total, lattices[t].nu, lattices[t].nv, lattices[t].origin};
    total += static_cast<size_t>(lattices[t].nu) * lattices[t].nv;
  }
  words_per_patch_ = lights.size() <= 16 ? 1 : lights.size() <= 32 ? 2 : 4;
  patch_words_.assign(total * words_per_patch_, 0u);

  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, lattices.size()), [&](const tbb::blocked_range<size_t>& range) {
        std::vector<uint64_t> all_bits, any_bits;
        std::vector<char> needed, reach;
        std::vector<Eigen::Vector3f> points;
        std::vector<size_t> vertex;
        std::vector<int> clear;
        for (size_t t = range.begin(); t < range.end(); ++t) {
          const Lattice& l = lattices[t];
          // Which side each light lights; grazing lights stay undecided.
          LightSide sides[kMaxLights];
          uint64_t decided = 0;
          for (int k = 0; k < light_count; ++k) {
            float lo = std::numeric_limits<float>::infinity(), hi = -lo;
            if (lights[k].type == Light::Type::kSun) {
              lo = hi = -l.normal.dot(lights[k].direction);
            } else {
              for (const Eigen::Vector3f& q : targets[k]) {
                const float s = l.normal.dot(q - l.q0);
                lo = std::min(lo, s);
                hi = std::max(hi, s);
              }
            }
            const float margin = lights[k].type == Light::Type::kSun ? 1e-3f : kGrazing;
            sides[k].usable = lo > margin || hi < -margin;
            sides[k].sign = lo > 0.f ? 1.f : -1.f;
            if (sides[k].usable) decided |= 1ull << k;
          }
          const int vx = l.nu + 1, vy = l.nv + 1;
          needed.assign(static_cast<size_t>(vx) * vy, 0);
          for (int j = 0; j < l.nv; ++j) {
            for (int i = 0; i < l.nu && PatchInside(l, i, j); ++i) {
              for (int b = std::max(j - kRingBefore, 0); b <= std::min(j + kRingAfter, l.nv); ++b) {
                for (int a = std::max(i - kRingBefore, 0); a <= std::min(i + kRingAfter, l.nu); ++a)
                  needed[static_cast<size_t>(b) * vx + a] = 1;
              }
            }
          }
          all_bits.assign(needed.size(), 0);
          any_bits.assign(needed.size(), 0);
          // The needed points in row-major order: runs of kPacket are
          // neighbours, so their rays towards one light point are coherent.
          points.clear();
          vertex.clear();
          for (int j = 0; j < vy; ++j) {
            for (int i = 0; i < vx; ++i) {
              if (!needed[static_cast<size_t>(j) * vx + i]) continue;
              points.push_back(LatticePoint(l, i, j));
              vertex.push_back(static_cast<size_t>(j) * vx + i);
            }
          }
          for (int k = 0; k < light_count; ++k) {
            if (!((decided >> k) & 1)) continue;
            const Eigen::Vector3f offset = sides[k].sign * kShadowRayOffset * l.normal;
            const bool sun = lights[k].type == Light::Type::kSun;
            // Points the grid knows to be occluded from the light trace nothing.
            reach.resize(points.size());
            for (size_t q = 0; q < points.size(); ++q)
              reach[q] = (light_grid.Mask(points[q] + offset) >> k) & 1;
            clear.assign(points.size(), 0);
            const int target_count = sun ? 1 : static_cast<int>(targets[k].size());
            for (int target = 0; target < target_count; ++target) {
              for (size_t start = 0; start < points.size(); start += kPacket) {
                alignas(64) int valid[kPacket];
                alignas(64) RTCRay16 rays;
                for (int lane = 0; lane < kPacket; ++lane) {
                  const size_t q = start + lane;
                  valid[lane] = 0;
                  Eigen::Vector3f from = Eigen::Vector3f::Zero(), dir = Eigen::Vector3f::UnitZ();
                  float tfar = 0.f;
                  if (q < points.size() && reach[q]) {
                    from = points[q] + offset;
                    if (sun) {
                      dir = -lights[k].direction;
                      tfar = std::numeric_limits<float>::infinity();
                    } else {
                      const Eigen::Vector3f to = targets[k][static_cast<size_t>(target)] - from;
                      const float d = to.norm();
                      dir = to / d;
                      tfar = d * (1.f - kShadowRayEndGap) - kShadowRayOffset;
                    }
                    if (tfar > 0.f) {
                      valid[lane] = -1;
                    } else {
                      ++clear[q];  // the light point is within the offset: nothing between
                    }
                  }
                  SetRay(&rays, lane, from, dir, tfar, occluder_mask);
                }
                RTCIntersectContext context;
                rtcInitIntersectContext(&context);
                context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
                rtcOccluded16(valid, rtc_scene, &context, &rays);
                for (int lane = 0; lane < kPacket; ++lane) {
                  if (valid[lane] && rays.tfar[lane] >= 0.f) ++clear[start + lane];
                }
              }
            }
            for (size_t q = 0; q < points.size(); ++q) {
              if (clear[q] == target_count) all_bits[vertex[q]] |= 1ull << k;
              if (clear[q] > 0) any_bits[vertex[q]] |= 1ull << k;
            }
          }
          const TrianglePatches& out = triangles_[t];
          for (int j = 0; j < l.nv; ++j) {
            for (int i = 0; i < l.nu && PatchInside(l, i, j); ++i) {
              uint64_t all = decided, any = 0;
              for (int b = std::max(j - kRingBefore, 0); b <= std::min(j + kRingAfter, l.nv); ++b) {
                for (int a = std::max(i - kRingBefore, 0); a <= std::min(i + kRingAfter, l.nu); ++a) {
                  all &= all_bits[static_cast<size_t>(b) * vx + a];
                  any |= any_bits[static_cast<size_t>(b) * vx + a];
                }
              }
              SetPatch(out.offset + static_cast<size_t>(j) * l.nu + i, {all, decided & ~any});
            }
          }
        }
      });
}

}  // namespace simslam
