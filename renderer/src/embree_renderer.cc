// The Embree ray-tracing backend. The scene is uploaded once (one triangle
// geometry per mesh, geomID = mesh index, one BVH); each Render traces
// 16-ray packets over 4x4 pixel blocks of full-width bands that run in parallel.
// The hot paths are [[gnu::flatten]]: libstdc++'s fixed-size simd operators
// are only `inline`, and GCC left many of them as calls (docs/architecture.md).
#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <xmmintrin.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "backends.h"
#include "embree_light_grid.h"
#include "embree_mesh.h"
#include "embree_shadow_atlas.h"
#include "shading.h"
#include "simslam/core/error.h"
#include "simslam/core/rng.h"
#include "simslam/raycast/embree_scene.h"

namespace simslam {
namespace {

constexpr int kBlock = 4;                 // pixels per side of a packet's block
constexpr int kPacket = kBlock * kBlock;  // rays per Embree packet (native on AVX-512, emulated on AVX2)
constexpr unsigned kMaskCamera = 1u;      // every mesh is visible to camera rays
constexpr unsigned kMaskOccluder = 2u;    // only non-emissive meshes block shadow and AO rays, so a
                                          // lamp shade or window pane does not shadow its own light
constexpr float kInfinity = std::numeric_limits<float>::infinity();
// Grazing-angle floor for the texture footprint, so the mip level stays
// finite on surfaces seen edge-on.
constexpr float kMinFootprintCos = 0.05f;

// FTZ/DAZ for the scope of one task: Embree is several times slower on
// denormals. The previous mode is restored because TBB workers and the
// calling thread run other code too.
class ScopedFlushDenormals {
 public:
  ScopedFlushDenormals() : saved_csr_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~ScopedFlushDenormals() { _mm_setcsr(saved_csr_); }
  ScopedFlushDenormals(const ScopedFlushDenormals&) = delete;
  ScopedFlushDenormals& operator=(const ScopedFlushDenormals&) = delete;

 private:
  unsigned saved_csr_;
};

// Uniform float in [0, 1), never 1 (a double cast to float can round up).
float Uniform01(Rng& rng) { return static_cast<float>(rng.NextU64() >> 40) * 0x1.0p-24f; }

// Per-pixel generator: the pixel's numbers depend on (seed, pixel) only, so
// bands can run in any order on any number of threads.
Rng PixelRng(uint64_t seed, uint64_t pixel_index) {
  return Rng(seed * 0x9E3779B97F4A7C15ull ^ (pixel_index + 1) * 0xD1B54A32D192ED03ull);
}

// The generators of a packet's pixels.
template <size_t... kLane>
std::array<Rng, sizeof...(kLane)> LaneRngs(uint64_t seed, const uint64_t* pixels,
                                           std::index_sequence<kLane...>) {
  return {PixelRng(seed, pixels[kLane])...};
}

// Which of `total` strata sample j of camera sample s uses, when each camera
// sample takes a run of consecutive strata: the runs are rotated by a
// per-pixel, per-stream offset, so a sub-pixel position and a light stratum
// are not tied together the same way in every pixel.
int Stratum(uint64_t pixel_key, uint64_t stream, int s, int per_sample, int total, int j) {
  uint64_t z = pixel_key ^ ((stream + 1) * 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<int>((z % static_cast<uint64_t>(total) + static_cast<uint64_t>(s * per_sample + j)) %
                          static_cast<uint64_t>(total));
}

bool SameCamera(const CameraModel& a, const CameraModel& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
         a.cy == b.cy && a.distortion == b.distortion && a.coeffs == b.coeffs;
}

// What shading needs of one mesh, copied at upload so the Scene may go away.
struct MeshShading {
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Eigen::Vector3f> normals;  // per vertex, empty = flat shading
  std::vector<Eigen::Vector2f> uvs;      // per vertex, empty = no texture lookup
  std::vector<Eigen::Vector3f> colors;   // per vertex, linear, empty = white
  std::vector<float> texels_per_metre;   // per triangle: texels of the material's texture per metre
  int material = 0;
  uint16_t instance_id = 0;
  uint16_t semantic = 0;
};

struct MaterialShading {
  shading::SurfaceParams surface;  // the albedo is the base colour
  int texture = -1;
  Eigen::Vector3f emission;
};

// The camera's rays of one 4x4 pixel block, lane by lane as the packets use
// them, so a packet's set-up reads 320 consecutive bytes. Lanes outside the
// image look along +z with no spread.
struct BlockRays {
  float direction[3][kPacket];  // unit, camera frame
  float spread[kPacket];        // the pixel-cone angle (radians): the angle to the neighbouring pixel's ray
  float z_over_range[kPacket];
};

// Per-render constants shared by all bands.
struct FrameContext {
  const RayTable* rays = nullptr;
  Eigen::Matrix3f R_world_camera;
  Eigen::Vector3f p_world_camera;
  Frame* frame = nullptr;
};

struct BandStats {
  uint64_t rays = 0;
  uint64_t hits = 0;
  uint64_t back_face_hits = 0;
};

namespace stdx = std::experimental;

// One value per lane of a packet, and three for vectors.
using Lanes = shading::Lanes<kPacket>;
using LaneMask = Lanes::mask_type;
using Vec3L = shading::Vec3<Lanes>;

Lanes Load(const float* lanes) { return Lanes(lanes, stdx::element_aligned); }
void Store(const Lanes& lanes, float* out) { lanes.copy_to(out, stdx::element_aligned); }
Vec3L Load3(const float* x, const float* y, const float* z) { return {Load(x), Load(y), Load(z)}; }
const Vec3L kZero3 = {Lanes(0.f), Lanes(0.f), Lanes(0.f)};
// R v in every lane.
Vec3L Rotate(const Eigen::Matrix3f& R, const Vec3L& v) {
  const auto row = [&](int r) { return Lanes(R(r, 0)) * v.x + Lanes(R(r, 1)) * v.y + Lanes(R(r, 2)) * v.z; };
  return {row(0), row(1), row(2)};
}
void Store3(const Vec3L& v, float (&out)[3][kPacket]) {
  Store(v.x, out[0]);
  Store(v.y, out[1]);
  Store(v.z, out[2]);
}

// Writes a packet's lanes into the pixels of its block, a row of the block at
// a time; `columns` x `rows` of the block lie inside the image.
struct BlockWriter {
  int bx, by, columns, rows;

  // value(k, i) is channel k of lane i, for images of kChannels interleaved
  // channels.
  template <int kChannels, typename T, typename Value>
  void Write(const Value& value, Image<T>* image) const {
    for (int r = 0; r < rows; ++r) {
      T* row = &image->at(bx, by + r);
      for (int c = 0; c < columns; ++c) {
        for (int k = 0; k < kChannels; ++k) row[c * kChannels + k] = value(k, r * kBlock + c);
      }
    }
  }
  void Write(const uint16_t (&lanes)[kPacket], ImageU16* image) const {
    Write<1>([&](int, int i) { return lanes[i]; }, image);
  }
  void Write(const uint8_t (&lanes)[3][kPacket], ImageRgb8* image) const {
    Write<3>([&](int k, int i) { return lanes[k][i]; }, image);
  }
  // Float rows of whole blocks go out as 4-float vector stores, (x, y, z)
  // interleaved by shuffles: scalar stores were 4% of a `fast` frame.
  void Write(const Lanes& lanes, ImageF32* image) const {
    alignas(64) float values[kPacket];
    Store(lanes, values);
    if (columns < kBlock) return Write<1>([&](int, int i) { return values[i]; }, image);
    for (int r = 0; r < rows; ++r) _mm_storeu_ps(&image->at(bx, by + r), _mm_load_ps(&values[r * kBlock]));
  }
  void Write(const Vec3L& lanes, ImageF32* image) const {
    alignas(64) float values[3][kPacket];
    Store3(lanes, values);
    if (columns < kBlock) return Write<3>([&](int k, int i) { return values[k][i]; }, image);
    for (int r = 0; r < rows; ++r) {
      const __m128 x = _mm_load_ps(&values[0][r * kBlock]), y = _mm_load_ps(&values[1][r * kBlock]),
                   z = _mm_load_ps(&values[2][r * kBlock]);
      float* out = &image->at(bx, by + r);
      // x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3
      _mm_storeu_ps(out, _mm_shuffle_ps(_mm_unpacklo_ps(x, y), _mm_shuffle_ps(z, x, _MM_SHUFFLE(1, 1, 0, 0)),
                                        _MM_SHUFFLE(2, 0, 1, 0)));
      _mm_storeu_ps(out + 4, _mm_shuffle_ps(_mm_shuffle_ps(y, z, _MM_SHUFFLE(1, 1, 1, 1)),
                                            _mm_unpackhi_ps(x, y), _MM_SHUFFLE(1, 0, 2, 0)));
      _mm_storeu_ps(out + 8,
                    _mm_shuffle_ps(_mm_shuffle_ps(z, x, _MM_SHUFFLE(3, 3, 2, 2)),
                                   _mm_shuffle_ps(y, z, _MM_SHUFFLE(3, 3, 3, 3)), _MM_SHUFFLE(2, 0, 2, 0)));
    }
  }
};

// Each lane's light mask, and the lanes whose bit l is set.
using LightBits = stdx::fixed_size_simd<uint64_t, kPacket>;
LaneMask LightBit(const LightBits& bits, size_t l) {
  return stdx::__proposed::static_simd_cast<LaneMask>((bits & (uint64_t{1} << l)) != 0u);
}

// The valid lanes that hit something.
LaneMask HitMask(const int* valid, const RTCRayHit16& hits) {
  using Ints = stdx::fixed_size_simd<unsigned, kPacket>;
  const Ints geom_id(hits.hit.geomID, stdx::element_aligned);
  const Ints lane_valid(reinterpret_cast<const unsigned*>(valid), stdx::element_aligned);
  return stdx::__proposed::static_simd_cast<LaneMask>(geom_id != RTC_INVALID_GEOMETRY_ID && lane_valid != 0u);
}

// The normals of a packet's camera-ray hits.
struct PacketNormals {
  Vec3L n_geo;         // geometric normal, unit, facing the ray origin
  Vec3L n;             // unit shading normal, same side as n_geo
  LaneMask back_face;  // the geometric normal pointed away from the viewer
};

// A packet's camera-ray hits made ready for shading. Lanes that hit nothing
// hold a zero position and some hit's materials: shading masks them out.
struct PacketSurface {
  LaneMask hit;
  Vec3L p;   // world position
  Vec3L wo;  // towards the viewer
  shading::Surface<Lanes> surface;
  Vec3L emission;
};

// The normals of every lane's hit, turned to face the ray. The geometric
// normal is Embree's Ng, (v1 - v0) x (v2 - v0) of the hit triangle,
// normalised for all lanes at once in SIMD (lane by lane, the square root and
// division were a fifth of a GT-only frame); only meshes with smooth vertex
// normals then interpolate theirs lane by lane. Lanes that missed get
// garbage and must not be read.
[[gnu::flatten]] PacketNormals FacingNormals(const std::vector<MeshShading>& meshes,
                                             const RTCRayHit16& hits) {
  const Vec3L g = Load3(hits.hit.Ng_x, hits.hit.Ng_y, hits.hit.Ng_z);
  const Vec3L d = Load3(hits.ray.dir_x, hits.ray.dir_y, hits.ray.dir_z);
  const Lanes length = stdx::sqrt(shading::Dot(g, g));
  const LaneMask degenerate = length <= 0.f;  // never hit in practice; +z then
  const Lanes inv = shading::Select(degenerate, Lanes(0.f), 1.f / length);
  Vec3L n = {g.x * inv, g.y * inv, shading::Select(degenerate, Lanes(1.f), g.z * inv)};
  PacketNormals out;
  out.back_face = shading::Dot(n, d) > 0.f;
  const Lanes sign = shading::Select(out.back_face, Lanes(-1.f), Lanes(1.f));
  out.n_geo = sign * n;
  alignas(64) float shading_normal[3][kPacket];
  Store3(out.n_geo, shading_normal);
  for (int i = 0; i < kPacket; ++i) {
    if (hits.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
    const MeshShading& mesh = meshes[hits.hit.geomID[i]];
    if (mesh.normals.empty()) continue;
    const Eigen::Vector3i& tri = mesh.triangles[hits.hit.primID[i]];
    const float u = hits.hit.u[i], v = hits.hit.v[i];
    Eigen::Vector3f smooth =
        (1.f - u - v) * mesh.normals[tri[0]] + u * mesh.normals[tri[1]] + v * mesh.normals[tri[2]];
    const float norm = smooth.norm();
    if (!(norm > 1e-12f)) continue;
    smooth /= norm;
    const Eigen::Vector3f n_geo(shading_normal[0][i], shading_normal[1][i], shading_normal[2][i]);
    if (smooth.dot(n_geo) < 0.f) smooth = -smooth;
    for (int k = 0; k < 3; ++k) shading_normal[k][i] = smooth[k];
  }
  out.n = Load3(shading_normal[0], shading_normal[1], shading_normal[2]);
  return out;
}

class EmbreeRenderer final : public Renderer {
 public:
  EmbreeRenderer(const Scene& scene, const RenderOptions& options);
  ~EmbreeRenderer() override;
  EmbreeRenderer(const EmbreeRenderer&) = delete;
  EmbreeRenderer& operator=(const EmbreeRenderer&) = delete;

  Frame Render(const CameraModel& camera, const SE3d& T_world_camera) override;
  void Render(const CameraModel& camera, const SE3d& T_world_camera, Frame* frame) override;
  std::string name() const override { return "embree"; }

 private:
  // The packet of the 4x4 block at (bx, by); rows from y_end on are not rendered.
  void RenderBlock(const FrameContext& fc, int bx, int by, int y_end, BandStats* stats) const;
  // Shades camera sample `sample` of a packet and adds each lane's radiance
  // to `radiance`; `spread` is each lane's pixel-cone angle in radians,
  // `keys` each pixel's stratum key; `normals`, when not null, the normals
  // already computed for these hits (the centre rays' ground truth).
  void ShadePacket(const int* valid, const RTCRayHit16& hits, int sample, const float* spread,
                   const uint64_t* keys, const PacketNormals* normals, Rng* rngs, Vec3L* radiance,
                   BandStats* stats) const;
  PacketSurface SurfaceAt(const int* valid, const RTCRayHit16& hits, const float* spread,
                          const PacketNormals& normals) const;
  void Intersect(const int* valid, RTCRayHit16* packet, bool coherent) const;
  void Occluded(const int* valid, RTCRay16* packet) const;

  RenderOptions options_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<MeshShading> meshes_;
  std::vector<MaterialShading> materials_;
  std::vector<shading::MipTexture> textures_;
  std::vector<shading::LightShape> lights_;
  LightGrid light_grid_;
  ShadowAtlas shadow_atlas_;
  float ambient_ = 0.f;
  // Shading draws random numbers (supersampling, AO, area-light samples);
  // the fast preset draws none and skips seeding per-pixel generators.
  bool needs_random_ = false;

  // The ray table of the last camera: building one unprojects every pixel,
  // so consecutive frames of one camera share it; and the same rays block by
  // block, row-major over the blocks.
  std::optional<CameraModel> table_camera_;
  RayTable rays_;
  std::vector<BlockRays> block_rays_;
  int blocks_x_ = 0;
};

EmbreeRenderer::EmbreeRenderer(const Scene& scene, const RenderOptions& options)
    : options_(options),
      ambient_(scene.ambient),
      needs_random_(options.samples_per_pixel > 1 || options.ao_samples > 0 ||
                    options.area_light_samples > 1) {
  device_ = NewEmbreeDevice();
  scene_ = rtcNewScene(device_);
  // Upload happens once per scene and frames are many: spend on BVH quality.
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  // Watertight triangle tests: without them a ray through an edge shared by
  // two faces can slip through the crack and report the wall behind.
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);

  for (const Texture& texture : scene.textures) textures_.emplace_back(texture.image);
  for (const Material& m : scene.materials) {
    materials_.push_back(
        {shading::MakeSurface(m.base_color, m.roughness, m.specular), m.texture, m.emission});
  }
  for (const Light& light : scene.lights) lights_.emplace_back(light);

  meshes_.resize(scene.meshes.size());
  for (size_t g = 0; g < scene.meshes.size(); ++g) {
    const Mesh& mesh = scene.meshes[g];
    MeshShading& out = meshes_[g];
    out.triangles = mesh.triangles;
    out.normals = mesh.normals;
    out.uvs = mesh.uvs;
    out.material = mesh.material;
    out.instance_id = mesh.instance_id;
    out.semantic = static_cast<uint16_t>(mesh.semantic);
    for (const auto& c : mesh.colors) {
      out.colors.emplace_back(shading::SrgbByteToLinear(c[0]), shading::SrgbByteToLinear(c[1]),
                              shading::SrgbByteToLinear(c[2]));
    }
    std::vector<Eigen::Vector3f> face_normals;  // unit, right-handed in (v0, v1, v2) order
    face_normals.reserve(mesh.triangles.size());
    const int texture = materials_[mesh.material].texture;
    const float texels_per_uv = texture >= 0 ? textures_[texture].texels_per_uv() : 0.f;
    out.texels_per_metre.reserve(mesh.triangles.size());
    for (const Eigen::Vector3i& tri : mesh.triangles) {
      const Eigen::Vector3f& a = mesh.positions[tri[0]];
      const Eigen::Vector3f cross = (mesh.positions[tri[1]] - a).cross(mesh.positions[tri[2]] - a);
      const float double_area = cross.norm();
      face_normals.push_back(double_area > 0.f ? Eigen::Vector3f(cross / double_area)
                                               : Eigen::Vector3f::UnitZ());
      float uv_per_metre = 0.f;  // sqrt(uv area / world area)
      if (!mesh.uvs.empty() && double_area > 0.f) {
        const Eigen::Vector2f e1 = mesh.uvs[tri[1]] - mesh.uvs[tri[0]],
                              e2 = mesh.uvs[tri[2]] - mesh.uvs[tri[0]];
        uv_per_metre = std::sqrt(std::abs(e1.x() * e2.y() - e1.y() * e2.x()) / double_area);
      }
      out.texels_per_metre.push_back(uv_per_metre * texels_per_uv);
    }
    // Vertex normals that only repeat the face normals (boxes, walls) are
    // dropped, so those hits skip the interpolation and its memory reads.
    bool smooth = false;
    for (size_t t = 0; t < mesh.triangles.size() && !mesh.normals.empty() && !smooth; ++t) {
      for (int k = 0; k < 3; ++k)
        smooth |= (mesh.normals[mesh.triangles[t][k]] - face_normals[t]).norm() > 1e-4f;
    }
    if (!smooth) out.normals.clear();
    if (mesh.triangles.empty()) continue;

    RTCGeometry geometry = NewTriangleGeometry(device_, mesh);
    const bool emissive = materials_[mesh.material].emission.maxCoeff() > 0.f;
    rtcSetGeometryMask(geometry, emissive ? kMaskCamera : kMaskCamera | kMaskOccluder);
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(scene_, geometry, static_cast<unsigned>(g));
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(scene_);
  try {
    CheckEmbree(device_, "scene upload failed");
  } catch (const EmbreeError&) {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw;
  }
  if (options_.light_culling && !options_.gt_only) {
    ScopedFlushDenormals flush_denormals;
    light_grid_ = LightGrid(scene_, kMaskOccluder, lights_, scene.Bounds());
  }
  if (options_.shadow_patch_size > 0.f && !options_.gt_only) {
    ScopedFlushDenormals flush_denormals;
    shadow_atlas_ = ShadowAtlas(scene_, kMaskOccluder, scene, lights_, light_grid_,
                                options_.area_light_samples > 1, options_.shadow_patch_size);
  }
}

EmbreeRenderer::~EmbreeRenderer() {
  rtcReleaseScene(scene_);
  rtcReleaseDevice(device_);
}

void EmbreeRenderer::Intersect(const int* valid, RTCRayHit16* packet, bool coherent) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  for (int i = 0; i < kPacket; ++i) packet->hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect16(valid, scene_, &context, packet);
}

void EmbreeRenderer::Occluded(const int* valid, RTCRay16* packet) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  // Shadow rays of one block towards one light sample are close to parallel.
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded16(valid, scene_, &context, packet);
}

Frame EmbreeRenderer::Render(const CameraModel& camera, const SE3d& T_world_camera) {
  Frame frame;
  Render(camera, T_world_camera, &frame);
  return frame;
}

void EmbreeRenderer::Render(const CameraModel& camera, const SE3d& T_world_camera, Frame* frame_out) {
  std::string why;
  if (!camera.IsValid(&why)) throw InputError("camera: " + why);
  if (!T_world_camera.Matrix().allFinite()) throw InputError("T_world_camera: not finite");
  if (!table_camera_ || !SameCamera(*table_camera_, camera)) {
    rays_ = RayTable::Build(camera);
    table_camera_ = camera;
    blocks_x_ = (camera.width + kBlock - 1) / kBlock;
    BlockRays outside = {};
    std::fill_n(outside.direction[2], kPacket, 1.f);
    block_rays_.assign(static_cast<size_t>(blocks_x_) * ((camera.height + kBlock - 1) / kBlock), outside);
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        BlockRays& block = block_rays_[static_cast<size_t>(y / kBlock) * blocks_x_ + x / kBlock];
        const int lane = y % kBlock * kBlock + x % kBlock;
        const int xn = x + 1 < camera.width ? x + 1 : std::max(x - 1, 0);
        for (int k = 0; k < 3; ++k) block.direction[k][lane] = rays_.at(x, y)[k];
        block.spread[lane] = (rays_.at(xn, y) - rays_.at(x, y)).norm();
        block.z_over_range[lane] = rays_.z_over_range[static_cast<size_t>(y) * camera.width + x];
      }
    }
  }

  // Every pixel of every image is written below, so reused images need no
  // clearing.
  const int width = camera.width, height = camera.height;
  Frame& frame = *frame_out;
  ReshapeImage(width, height, 1, &frame.depth_z);
  ReshapeImage(width, height, 1, &frame.range);
  ReshapeImage(width, height, 3, &frame.normal);
  ReshapeImage(width, height, 1, &frame.instance);
  ReshapeImage(width, height, 1, &frame.semantic);
  if (options_.gt_only) {
    frame.rgb_linear = ImageF32();
    frame.rgb = ImageRgb8();
  } else {
    ReshapeImage(width, height, 3, &frame.rgb_linear);
    ReshapeImage(width, height, 3, &frame.rgb);
  }

  FrameContext fc;
  fc.rays = &rays_;
  fc.R_world_camera = T_world_camera.rotation().cast<float>();
  fc.p_world_camera = T_world_camera.translation().cast<float>();
  fc.frame = &frame;

  // Full-width bands of whole blocks: each task then writes every image
  // row left to right, which the hardware prefetcher follows (16x16 tiles
  // had cost 8% more).
  const int band = (options_.band_rows + kBlock - 1) / kBlock * kBlock;
  const int bands = (height + band - 1) / band;
  std::atomic<uint64_t> rays{0}, hits{0}, back_face_hits{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, bands), [&](const tbb::blocked_range<int>& range) {
    ScopedFlushDenormals flush_denormals;
    BandStats stats;
    for (int b = range.begin(); b < range.end(); ++b) {
      const int y0 = b * band, y1 = std::min(y0 + band, height);
      for (int by = y0; by < y1; by += kBlock) {
        for (int bx = 0; bx < width; bx += kBlock) RenderBlock(fc, bx, by, y1, &stats);
      }
    }
    rays += stats.rays;
    hits += stats.hits;
    back_face_hits += stats.back_face_hits;
  });
  frame.rays_traced = rays;
  frame.back_face_fraction = hits > 0 ? static_cast<float>(static_cast<double>(back_face_hits) / hits) : 0.f;
}

[[gnu::flatten]] void EmbreeRenderer::RenderBlock(const FrameContext& fc, int bx, int by, int y_end,
                                                  BandStats* stats) const {
  const RayTable& table = *fc.rays;
  Frame& frame = *fc.frame;
  const BlockRays& block = block_rays_[static_cast<size_t>(by / kBlock) * blocks_x_ + bx / kBlock];
  const int columns = std::min(kBlock, table.width - bx), rows = std::min(kBlock, y_end - by);
  alignas(64) int valid[kPacket];
  alignas(64) RTCRayHit16 primary;
  int lane_x[kPacket], lane_y[kPacket];
  // Field by field rather than SetRay lane by lane: the loops over the
  // fields that are equal in every lane compile to a few vector stores.
  for (int i = 0; i < kPacket; ++i) {
    primary.ray.org_x[i] = fc.p_world_camera.x();
    primary.ray.org_y[i] = fc.p_world_camera.y();
    primary.ray.org_z[i] = fc.p_world_camera.z();
    primary.ray.tnear[i] = 0.f;
    primary.ray.tfar[i] = kInfinity;
    primary.ray.time[i] = 0.f;
    primary.ray.mask[i] = kMaskCamera | kMaskOccluder;
    primary.ray.id[i] = static_cast<unsigned>(i);
    primary.ray.flags[i] = 0;
    lane_x[i] = bx + i % kBlock;
    lane_y[i] = by + i / kBlock;
    valid[i] = i % kBlock < columns && i / kBlock < rows ? -1 : 0;
  }
  const Vec3L d_world =
      Rotate(fc.R_world_camera, Load3(block.direction[0], block.direction[1], block.direction[2]));
  Store(d_world.x, primary.ray.dir_x);
  Store(d_world.y, primary.ray.dir_y);
  Store(d_world.z, primary.ray.dir_z);
  Intersect(valid, &primary, true);
  const int valid_count = rows * columns;
  stats->rays += static_cast<uint64_t>(valid_count);

  // Ground truth from the centre rays; misses are written as 0 because the
  // images may be reused from the previous frame.
  const PacketNormals normals = FacingNormals(meshes_, primary);
  const LaneMask hit = HitMask(valid, primary);
  uint16_t instance[kPacket], semantic[kPacket];
  for (int i = 0; i < kPacket; ++i) {
    const MeshShading* mesh = hit[i] ? &meshes_[primary.hit.geomID[i]] : nullptr;
    instance[i] = mesh ? mesh->instance_id : 0;
    semantic[i] = mesh ? mesh->semantic : 0;
  }
  stats->hits += static_cast<uint64_t>(stdx::popcount(hit));
  stats->back_face_hits += static_cast<uint64_t>(stdx::popcount(hit && normals.back_face));
  const Lanes range = shading::Select(hit, Load(primary.ray.tfar), Lanes(0.f));
  BlockWriter writer{bx, by, columns, rows};
  writer.Write(range, &frame.range);
  writer.Write(range * Load(block.z_over_range), &frame.depth_z);
  writer.Write(shading::Select(hit, normals.n, kZero3), &frame.normal);
  writer.Write(instance, &frame.instance);
  writer.Write(semantic, &frame.semantic);
  if (options_.gt_only) return;

  // RGB: spp stratified jittered samples per pixel; with one sample it is the
  // centre ray, so the ground-truth hits are shaded as they are.
  const int spp = options_.samples_per_pixel;
  uint64_t pixels[kPacket], keys[kPacket] = {};
  alignas(64) float spread[kPacket];
  Vec3L radiance = kZero3;
  // The pixel cone shrinks by the supersampling that averages within the
  // pixel anyway.
  const float spread_scale = 1.f / std::sqrt(static_cast<float>(spp));
  Store(Load(block.spread) * spread_scale, spread);
  // Lanes outside the image get generators too but never draw from them.
  std::optional<std::array<Rng, kPacket>> lane_rngs;
  if (needs_random_) {
    for (int i = 0; i < kPacket; ++i) pixels[i] = static_cast<uint64_t>(lane_y[i]) * table.width + lane_x[i];
    lane_rngs.emplace(LaneRngs(options_.seed, pixels, std::make_index_sequence<kPacket>()));
    for (int i = 0; i < kPacket; ++i) keys[i] = valid[i] ? (*lane_rngs)[i].NextU64() : 0;
  }
  Rng* rngs = lane_rngs ? lane_rngs->data() : nullptr;
  if (spp == 1) {
    ShadePacket(valid, primary, 0, spread, keys, &normals, rngs, &radiance, stats);
  } else {
    alignas(64) RTCRayHit16 sample_rays;
    for (int s = 0; s < spp; ++s) {
      for (int i = 0; i < kPacket; ++i) {
        Eigen::Vector3f d_world = Eigen::Vector3f::UnitZ();
        if (valid[i]) {
          const int x = lane_x[i], y = lane_y[i];
          const float ju = Uniform01(rngs[i]), jv = Uniform01(rngs[i]);
          const Eigen::Vector2f offset =
              shading::StratifiedPoint(s, spp, ju, jv) - Eigen::Vector2f(0.5f, 0.5f);
          // Sub-pixel rays from the table's local derivatives, so distortion
          // needs no per-sample unprojection.
          const int xl = std::max(x - 1, 0), xr = std::min(x + 1, table.width - 1);
          const int yu = std::max(y - 1, 0), yd = std::min(y + 1, table.height - 1);
          const Eigen::Vector3f ddx =
              (table.at(xr, y) - table.at(xl, y)) / static_cast<float>(std::max(xr - xl, 1));
          const Eigen::Vector3f ddy =
              (table.at(x, yd) - table.at(x, yu)) / static_cast<float>(std::max(yd - yu, 1));
          const Eigen::Vector3f d_camera =
              (table.at(x, y) + offset.x() * ddx + offset.y() * ddy).normalized();
          d_world = fc.R_world_camera * d_camera;
        }
        SetRay(&sample_rays.ray, i, fc.p_world_camera, d_world, kInfinity, kMaskCamera | kMaskOccluder);
      }
      Intersect(valid, &sample_rays, true);
      stats->rays += valid_count;
      ShadePacket(valid, sample_rays, s, spread, keys, nullptr, rngs, &radiance, stats);
    }
  }

  const float scale = options_.exposure / static_cast<float>(spp);
  const Vec3L linear = Lanes(scale) * radiance;
  const Vec3L display = options_.tone_map
                            ? Vec3L{shading::FilmicToneCurve(linear.x), shading::FilmicToneCurve(linear.y),
                                    shading::FilmicToneCurve(linear.z)}
                            : linear;
  alignas(64) uint8_t codes[3][kPacket];
  shading::LinearToSrgbBytes(display.x, codes[0]);
  shading::LinearToSrgbBytes(display.y, codes[1]);
  shading::LinearToSrgbBytes(display.z, codes[2]);
  writer.Write(linear, &frame.rgb_linear);
  writer.Write(codes, &frame.rgb);
}

[[gnu::flatten]] PacketSurface EmbreeRenderer::SurfaceAt(const int* valid, const RTCRayHit16& hits,
                                                         const float* spread,
                                                         const PacketNormals& normals) const {
  PacketSurface out;
  const Vec3L dir = Load3(hits.ray.dir_x, hits.ray.dir_y, hits.ray.dir_z);
  const Lanes t = Load(hits.ray.tfar);
  out.hit = HitMask(valid, hits);
  bool hit[kPacket];
  out.hit.copy_to(hit, stdx::element_aligned);
  out.p = shading::Select(out.hit, Load3(hits.ray.org_x, hits.ray.org_y, hits.ray.org_z) + t * dir, kZero3);
  out.wo = Lanes(-1.f) * dir;
  // Pixel-cone footprint on the surface per unit of uv scale, for the mip level.
  alignas(64) float footprint[kPacket];
  Store(t * Load(spread) / shading::Max(shading::Dot(normals.n_geo, out.wo), Lanes(kMinFootprintCos)),
        footprint);
  int first = 0;
  while (first < kPacket && !hit[first]) ++first;
  if (first == kPacket) {
    out.surface = {kZero3, Lanes(1.f), Lanes(0.f)};
    out.emission = kZero3;
    return out;
  }
  // The hit triangles' corner attributes and materials, lane by lane; when
  // all hit lanes lie on one triangle (most packets: walls, floors, table
  // tops), they are read once, for the first, and broadcast.
  bool uniform = true;
  for (int i = first + 1; i < kPacket; ++i) {
    uniform &= !hit[i] ||
               (hits.hit.geomID[i] == hits.hit.geomID[first] && hits.hit.primID[i] == hits.hit.primID[first]);
  }
  alignas(64) float corner_colour[3][3][kPacket], corner_uv[3][2][kPacket], texel_scale[kPacket];
  alignas(64) float base[3][kPacket], emission[3][kPacket], alpha[kPacket], f0[kPacket];
  bool coloured[kPacket];
  int texture_of[kPacket];  // -1 = no texture lookup
  // Lane i gets the attributes of lane `source`'s hit.
  const auto fetch = [&](int i, int source) {
    const MeshShading& mesh = meshes_[hits.hit.geomID[source]];
    const MaterialShading& material = materials_[mesh.material];
    const unsigned prim = hits.hit.primID[source];
    const Eigen::Vector3i& tri = mesh.triangles[prim];
    coloured[i] = !mesh.colors.empty();
    texture_of[i] = -1;
    for (int c = 0; c < 3 && coloured[i]; ++c) {
      for (int k = 0; k < 3; ++k) corner_colour[c][k][i] = mesh.colors[tri[c]][k];
    }
    if (material.texture >= 0 && !mesh.uvs.empty()) {
      texture_of[i] = material.texture;
      texel_scale[i] = mesh.texels_per_metre[prim];
      for (int c = 0; c < 3; ++c) {
        for (int k = 0; k < 2; ++k) corner_uv[c][k][i] = mesh.uvs[tri[c]][k];
      }
    }
    for (int k = 0; k < 3; ++k) {
      base[k][i] = material.surface.albedo[k];
      emission[k][i] = material.emission[k];
    }
    alpha[i] = material.surface.alpha;
    f0[i] = material.surface.f0;
  };
  if (uniform) {
    fetch(first, first);
  } else {
    // Lanes that missed borrow the first hit, so that every lane holds
    // finite values.
    for (int i = 0; i < kPacket; ++i) fetch(i, hit[i] ? i : first);
  }
  const auto lanes = [&](const float* values) { return uniform ? Lanes(values[first]) : Load(values); };
  const auto lanes3 = [&](const float(&values)[3][kPacket]) {
    return Vec3L{lanes(values[0]), lanes(values[1]), lanes(values[2])};
  };
  const auto lane_mask = [&](const bool* values) {
    return uniform ? LaneMask(values[first]) : LaneMask(values, stdx::element_aligned);
  };
  const Lanes u = Load(hits.hit.u), v = Load(hits.hit.v), w = 1.f - u - v;
  // Vertex colours replace the material colour; the texture multiplies either.
  Vec3L albedo = lanes3(base);
  if (!uniform || coloured[first]) {
    const Vec3L colour =
        w * lanes3(corner_colour[0]) + u * lanes3(corner_colour[1]) + v * lanes3(corner_colour[2]);
    albedo = shading::Select(lane_mask(coloured), colour, albedo);
  }
  if (!uniform || texture_of[first] >= 0) {
    const auto interpolate_uv = [&](int k) {
      return w * lanes(corner_uv[0][k]) + u * lanes(corner_uv[1][k]) + v * lanes(corner_uv[2][k]);
    };
    const Lanes tu = interpolate_uv(0), tv = interpolate_uv(1);
    // Mip level log2(texels under the pixel footprint).
    const Lanes lod = shading::Log2(shading::Max(Load(footprint) * lanes(texel_scale), Lanes(1e-8f)));
    // Lanes on one texture are looked up together.
    bool pending[kPacket];
    for (int i = 0; i < kPacket; ++i)
      pending[i] = hit[i] && (uniform ? texture_of[first] : texture_of[i]) >= 0;
    for (int lead = first; lead < kPacket; ++lead) {
      if (!pending[lead]) continue;
      const int texture = uniform ? texture_of[first] : texture_of[lead];
      bool active[kPacket];
      for (int i = 0; i < kPacket; ++i) {
        active[i] = pending[i] && (uniform || texture_of[i] == texture);
        pending[i] &= !active[i];
      }
      const Vec3L texel = textures_[texture].Sample(tu, tv, lod, active);
      albedo = shading::Select(LaneMask(active, stdx::element_aligned), albedo * texel, albedo);
    }
  }
  out.surface = {albedo, lanes(alpha), lanes(f0)};
  out.emission = lanes3(emission);
  return out;
}

[[gnu::flatten]] void EmbreeRenderer::ShadePacket(const int* valid, const RTCRayHit16& hits, int sample,
                                                  const float* spread, const uint64_t* keys,
                                                  const PacketNormals* normals, Rng* rngs, Vec3L* radiance,
                                                  BandStats* stats) const {
  std::optional<PacketNormals> sample_normals;
  if (!normals) normals = &sample_normals.emplace(FacingNormals(meshes_, hits));
  const PacketSurface sp = SurfaceAt(valid, hits, spread, *normals);
  if (stdx::none_of(sp.hit)) return;
  const Vec3L& n_geo = normals->n_geo;
  const Vec3L& n = normals->n;
  // Shadow and AO rays start off the surface, on the side the camera sees.
  const Vec3L origin = sp.p + Lanes(kShadowRayOffset) * n_geo;
  alignas(64) int ray_valid[kPacket];
  alignas(64) RTCRay16 shadow;
  Store(origin.x, shadow.org_x);
  Store(origin.y, shadow.org_y);
  Store(origin.z, shadow.org_z);
  for (int i = 0; i < kPacket; ++i) {
    shadow.tnear[i] = 0.f;
    shadow.time[i] = 0.f;
    shadow.mask[i] = kMaskOccluder;
    shadow.id[i] = static_cast<unsigned>(i);
    shadow.flags[i] = 0;
  }
  // Traces the lanes of `mask` and returns those that reached their tfar.
  const auto unoccluded = [&](const LaneMask& mask) {
    for (int i = 0; i < kPacket; ++i) ray_valid[i] = mask[i] ? -1 : 0;
    Occluded(ray_valid, &shadow);
    stats->rays += static_cast<uint64_t>(stdx::popcount(mask));
    return mask && Load(shadow.tfar) >= 0.f;
  };

  // Per-pixel sample budgets are spread over the camera samples: each takes
  // ceil(budget / spp) of budget-rounded-up strata.
  const int spp = options_.samples_per_pixel;
  const auto per_sample = [spp](int per_pixel) { return (per_pixel + spp - 1) / spp; };

  // Ambient occlusion: the share of cosine-weighted rays that escape within
  // ao_distance scales the ambient term.
  Lanes visibility(1.f);
  if (options_.ao_samples > 0) {
    const int m = per_sample(options_.ao_samples), total = m * spp;
    const uint64_t stream = lights_.size();
    Lanes open(0.f);
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < kPacket; ++i) {
        Eigen::Vector3f dir = Eigen::Vector3f::UnitZ();
        if (sp.hit[i]) {
          const float ju = Uniform01(rngs[i]), jv = Uniform01(rngs[i]);
          const Eigen::Vector2f st =
              shading::StratifiedPoint(Stratum(keys[i], stream, sample, m, total, j), total, ju, jv);
          dir =
              shading::CosineHemisphere(Eigen::Vector3f(n_geo.x[i], n_geo.y[i], n_geo.z[i]), st.x(), st.y());
        }
        shadow.dir_x[i] = dir.x();
        shadow.dir_y[i] = dir.y();
        shadow.dir_z[i] = dir.z();
        shadow.tfar[i] = options_.ao_distance;
      }
      where(unoccluded(sp.hit), open) += 1.f;
    }
    visibility = open / static_cast<float>(m);
  }
  // Uniform ambient radiance A over the hemisphere reflects albedo * A.
  *radiance =
      *radiance + shading::Select(sp.hit, sp.emission + (ambient_ * visibility) * sp.surface.albedo, kZero3);

  // Direct light, one packet per light sample, for the lights the visibility
  // grid lets through at each lane's point: lights the shadow atlas knows to
  // be visible are added without a ray, undecided ones trace shadow rays.
  // The atlas's dark bits already hold the grid's verdicts. With random
  // sampling the grid still decides which lights draw random numbers (a dark
  // light draws them too), so the atlas does not shift the sample streams of
  // the lights after it.
  uint64_t light_masks[kPacket], lit_bits[kPacket] = {}, dark_bits[kPacket] = {};
  uint64_t any_light = 0;
  const bool use_grid = needs_random_ || shadow_atlas_.empty();
  bool hit[kPacket];
  sp.hit.copy_to(hit, stdx::element_aligned);
  if (!shadow_atlas_.empty()) {
    shadow_atlas_.AtLanes<kPacket>(hits.hit.geomID, hits.hit.primID, hits.hit.u, hits.hit.v, hit, lit_bits,
                                   dark_bits);
  }
  for (int i = 0; i < kPacket; ++i) {
    light_masks[i] = 0;
    if (!hit[i]) continue;
    light_masks[i] = use_grid ? light_grid_.Mask({shadow.org_x[i], shadow.org_y[i], shadow.org_z[i]}) : ~0ull;
    if (!needs_random_) light_masks[i] &= ~dark_bits[i];
    any_light |= light_masks[i];
  }
  const LightBits wanted_bits = LightBits(light_masks, stdx::element_aligned) &
                                ~LightBits(dark_bits, stdx::element_aligned),
                  lit_lanes(lit_bits, stdx::element_aligned);
  const shading::BrdfView<Lanes> view = shading::ViewTerms(sp.surface, n, sp.wo);
  for (size_t l = 0; l < lights_.size(); ++l) {
    if (!((any_light >> l) & 1)) continue;
    const shading::LightShape& light = lights_[l];
    // One sample = the light's centre: a hard, noise-free shadow.
    const bool soft = light.type == Light::Type::kArea && options_.area_light_samples > 1;
    const int m = soft ? per_sample(options_.area_light_samples) : 1, total = m * spp;
    const float weight = 1.f / static_cast<float>(m);
    const LaneMask wanted_mask = LightBit(wanted_bits, l), lit_mask = LightBit(lit_lanes, l);
    for (int j = 0; j < m; ++j) {
      alignas(64) float s[kPacket], t[kPacket];
      for (int i = 0; i < kPacket && soft; ++i) {
        s[i] = t[i] = 0.5f;
        if (!((light_masks[i] >> l) & 1)) continue;
        const float ju = Uniform01(rngs[i]), jv = Uniform01(rngs[i]);
        const Eigen::Vector2f st =
            shading::StratifiedPoint(Stratum(keys[i], l, sample, m, total, j), total, ju, jv);
        s[i] = st.x();
        t[i] = st.y();
      }
      const shading::LightSample<Lanes> ls =
          shading::SampleLight(light, sp.p, soft ? Load(s) : Lanes(0.5f), soft ? Load(t) : Lanes(0.5f));
      const LaneMask reach =
          wanted_mask && shading::Dot(n_geo, ls.wi) > 0.f && shading::Dot(n, ls.wi) > 0.f &&
          shading::Max(ls.irradiance.x, shading::Max(ls.irradiance.y, ls.irradiance.z)) > 0.f;
      if (stdx::none_of(reach)) continue;
      const Vec3L reflected =
          shading::BrdfCos(sp.surface, view, n, sp.wo, ls.wi) * (Lanes(weight) * ls.irradiance);
      LaneMask adds = reach && lit_mask;
      const LaneMask traced = reach && !lit_mask;
      if (stdx::any_of(traced)) {
        Store(ls.wi.x, shadow.dir_x);
        Store(ls.wi.y, shadow.dir_y);
        Store(ls.wi.z, shadow.dir_z);
        Lanes tfar(kInfinity);
        where(ls.distance < kInfinity, tfar) = ls.distance * (1.f - kShadowRayEndGap) - kShadowRayOffset;
        Store(tfar, shadow.tfar);
        adds = adds || unoccluded(traced);
      }
      *radiance = *radiance + shading::Select(adds, reflected, kZero3);
    }
  }
}

}  // namespace

std::unique_ptr<Renderer> CreateEmbreeRenderer(const Scene& scene, const RenderOptions& options) {
  return std::make_unique<EmbreeRenderer>(scene, options);
}

}  // namespace simslam
