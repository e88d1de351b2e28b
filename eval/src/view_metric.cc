// View-based correspondence metric: visibility by a surface-patch z-buffer
// (or the GT mesh, or the field of view alone), rays cast into
// an Embree mesh or a voxelised GT cloud (see view_metric.h).
#include "simslam/eval/view_metric.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>

#include "morton.h"
#include "simslam/core/error.h"
#include "simslam/eval/cloud_io.h"
#include "simslam/eval/map_metric.h"
#include "simslam/raycast/embree_scene.h"

namespace simslam {
namespace {

// Voxel grids beyond this many cells (512 MiB of occupancy bits) are refused.
constexpr uint64_t kMaxVoxels = uint64_t{1} << 32;
// Points per TBB task in the per-frame passes.
constexpr size_t kPointGrain = 8192;
constexpr float kInfinity = std::numeric_limits<float>::infinity();

// The GT mesh in the shared Embree scene (raycast/), so Embree starts, and
// fails, the same way here as in the renderer and the collision checker.
class MeshRaycaster : public GroundTruthRaycaster {
 public:
  explicit MeshRaycaster(const PlyData& mesh) {
    scene_.AddTriangles(0, mesh.positions, mesh.faces);
    scene_.Commit();
  }
  std::optional<float> Cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction) const override {
    return scene_.Cast(origin, direction);
  }
  void CastFrom(const Eigen::Vector3f& origin, const Eigen::Vector3f* directions, size_t count,
                float* distances) const override {
    scene_.CastFrom(origin, directions, count, distances);
  }

 private:
  EmbreeScene scene_;
};

class VoxelRaycaster : public GroundTruthRaycaster {
 public:
  VoxelRaycaster(const std::vector<Eigen::Vector3f>& cloud, double voxel_m)
      : voxel_(static_cast<float>(voxel_m)) {
    if (cloud.empty()) throw InputError("GT cloud: no points to voxelise");
    Eigen::Vector3f lo = cloud.front();
    Eigen::Vector3f hi = cloud.front();
    for (const Eigen::Vector3f& p : cloud) {
      if (!p.allFinite()) throw InputError("GT cloud: non-finite point");
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    origin_ = (lo / voxel_).array().floor().matrix() * voxel_;
    uint64_t total = 1;
    for (int a = 0; a < 3; ++a) {
      dims_[a] = static_cast<int64_t>(std::floor((hi[a] - origin_[a]) / voxel_)) + 1;
      total *= static_cast<uint64_t>(dims_[a]);
      if (total > kMaxVoxels) {
        throw InputError("GT cloud spans too many voxels of " + std::to_string(voxel_m) +
                         " m; use a coarser GT voxel size");
      }
    }
    bits_.assign((total + 63) / 64, 0);
    // Centroids by sorting voxel ids: deterministic and compact.
    std::vector<std::pair<uint64_t, uint32_t>> keys(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) keys[i] = {Id(Cell(cloud[i])), static_cast<uint32_t>(i)};
    tbb::parallel_sort(keys.begin(), keys.end());
    for (size_t begin = 0; begin < keys.size();) {
      size_t end = begin;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      while (end < keys.size() && keys[end].first == keys[begin].first)
        sum += cloud[keys[end++].second].cast<double>();
      ids_.push_back(keys[begin].first);
      centroids_.push_back((sum / static_cast<double>(end - begin)).cast<float>());
      bits_[keys[begin].first / 64] |= uint64_t{1} << (keys[begin].first % 64);
      begin = end;
    }
  }

  std::optional<float> Cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction) const override {
    // Slab test against the grid box, then Amanatides-Woo stepping.
    float t_enter = 0.0f;
    float t_exit = kInfinity;
    for (int a = 0; a < 3; ++a) {
      const float box_lo = origin_[a];
      const float box_hi = origin_[a] + static_cast<float>(dims_[a]) * voxel_;
      if (direction[a] == 0.0f) {
        if (origin[a] < box_lo || origin[a] > box_hi) return std::nullopt;
        continue;
      }
      float t0 = (box_lo - origin[a]) / direction[a];
      float t1 = (box_hi - origin[a]) / direction[a];
      if (t0 > t1) std::swap(t0, t1);
      t_enter = std::max(t_enter, t0);
      t_exit = std::min(t_exit, t1);
    }
    if (t_enter > t_exit) return std::nullopt;
    const Eigen::Vector3f start = origin + t_enter * direction;
    int64_t cell[3];
    int64_t step[3];
    float t_max[3];
    float t_delta[3];
    for (int a = 0; a < 3; ++a) {
      cell[a] = std::clamp(static_cast<int64_t>(std::floor((start[a] - origin_[a]) / voxel_)), int64_t{0},
                           dims_[a] - 1);
      if (direction[a] > 0.0f) {
        step[a] = 1;
        t_max[a] = (origin_[a] + static_cast<float>(cell[a] + 1) * voxel_ - origin[a]) / direction[a];
        t_delta[a] = voxel_ / direction[a];
      } else if (direction[a] < 0.0f) {
        step[a] = -1;
        t_max[a] = (origin_[a] + static_cast<float>(cell[a]) * voxel_ - origin[a]) / direction[a];
        t_delta[a] = -voxel_ / direction[a];
      } else {
        step[a] = 0;
        t_max[a] = kInfinity;
        t_delta[a] = kInfinity;
      }
    }
    float t = t_enter;
    while (true) {
      const uint64_t id = static_cast<uint64_t>((cell[2] * dims_[1] + cell[1]) * dims_[0] + cell[0]);
      const int axis = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
      if (bits_[id / 64] & (uint64_t{1} << (id % 64))) {
        const size_t k = static_cast<size_t>(std::lower_bound(ids_.begin(), ids_.end(), id) - ids_.begin());
        return std::clamp((centroids_[k] - origin).dot(direction), t, t_max[axis]);
      }
      t = t_max[axis];
      cell[axis] += step[axis];
      if (cell[axis] < 0 || cell[axis] >= dims_[axis]) return std::nullopt;
      t_max[axis] += t_delta[axis];
    }
  }

 private:
  Eigen::Vector3<int64_t> Cell(const Eigen::Vector3f& p) const {
    Eigen::Vector3<int64_t> c;
    for (int a = 0; a < 3; ++a) {
      c[a] = std::clamp(static_cast<int64_t>(std::floor((p[a] - origin_[a]) / voxel_)), int64_t{0},
                        dims_[a] - 1);
    }
    return c;
  }
  uint64_t Id(const Eigen::Vector3<int64_t>& c) const {
    return static_cast<uint64_t>((c[2] * dims_[1] + c[1]) * dims_[0] + c[0]);
  }

  float voxel_;
  Eigen::Vector3f origin_;
  int64_t dims_[3] = {0, 0, 0};
  std::vector<uint64_t> bits_;
  std::vector<uint64_t> ids_;  // occupied voxels, sorted
  std::vector<Eigen::Vector3f> centroids_;
};

// The distance picked for one way of choosing t.
struct Pick {
  int32_t t = -1;
  float key = kInfinity;  // camera distance, for `closest`
  float ame = 0.0f, rme = 0.0f, rme_literal = 0.0f;
};

struct PointAccumulator {
  Pick first, last, closest;
  Pick mean;  // `all`: the per-point means, filled once every frame is done
  double ame_sum = 0.0, rme_sum = 0.0, rme_literal_sum = 0.0;
  uint32_t hits = 0;
  uint32_t seen = 0;
};

// Atomic minimum on non-negative floats through their bit patterns, which
// order like the values: the z-buffer result is independent of thread order.
void AtomicMinDepth(std::atomic<uint32_t>& slot, float depth) {
  const uint32_t bits = std::bit_cast<uint32_t>(depth);
  uint32_t current = slot.load(std::memory_order_relaxed);
  while (bits < current && !slot.compare_exchange_weak(current, bits, std::memory_order_relaxed)) {
  }
}

void Finish(const std::vector<PointAccumulator>& acc, Pick PointAccumulator::*pick,
            ViewMetricValues* values) {
  std::vector<double> ame, rme, rme_literal;
  for (const PointAccumulator& a : acc) {
    if (a.hits == 0) continue;
    const Pick& p = a.*pick;
    ame.push_back(p.ame);
    rme.push_back(p.rme);
    rme_literal.push_back(p.rme_literal);
  }
  values->n = ame.size();
  if (values->n == 0) return;
  values->ame_stats = ComputeErrorStatistics(std::move(ame));
  values->rme_stats = ComputeErrorStatistics(std::move(rme));
  values->rme_literal_stats = ComputeErrorStatistics(std::move(rme_literal));
  values->ame = values->ame_stats.rmse;
  values->rme = values->rme_stats.rmse;
  values->rme_literal = values->rme_literal_stats.rmse;
}

}  // namespace

void GroundTruthRaycaster::CastFrom(const Eigen::Vector3f& origin, const Eigen::Vector3f* directions,
                                    size_t count, float* distances) const {
  for (size_t i = 0; i < count; ++i) distances[i] = Cast(origin, directions[i]).value_or(kInfinity);
}

std::unique_ptr<GroundTruthRaycaster> CreateMeshRaycaster(const PlyData& mesh) {
  if (mesh.faces.empty()) throw InputError("GT mesh has no faces; give the GT cloud to use voxels instead");
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.faces[f][k];
      if (v < 0 || static_cast<size_t>(v) >= mesh.positions.size())
        throw InputError("GT mesh: face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                         " of " + std::to_string(mesh.positions.size()));
    }
  }
  return std::make_unique<MeshRaycaster>(mesh);
}

std::unique_ptr<GroundTruthRaycaster> CreateVoxelRaycaster(const std::vector<Eigen::Vector3f>& cloud,
                                                           double voxel_m) {
  if (!(voxel_m > 0.0) || !std::isfinite(voxel_m)) throw InputError("GT voxel size must be > 0");
  return std::make_unique<VoxelRaycaster>(cloud, voxel_m);
}

std::unique_ptr<GroundTruthRaycaster> LoadGroundTruthRaycaster(const std::string& path, double voxel_m) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".ply") {
    PlyData ply = ReadPly(path);
    if (!ply.faces.empty()) return CreateMeshRaycaster(ply);
  }
  return CreateVoxelRaycaster(ReadPointCloud(path), voxel_m);
}

std::optional<Visibility> ParseVisibility(const std::string& name) {
  if (name == "map") return Visibility::kMap;
  if (name == "mesh") return Visibility::kMesh;
  if (name == "fov") return Visibility::kFieldOfView;
  return std::nullopt;
}

const char* VisibilityName(Visibility visibility) {
  switch (visibility) {
    case Visibility::kMap:
      return "map";
    case Visibility::kMesh:
      return "mesh";
    case Visibility::kFieldOfView:
      return "fov";
  }
  return "?";
}

bool ViewMetricOptions::IsValid(std::string* why) const {
  if (!(max_range_m > 0.0)) {
    *why = "max range must be > 0";
    return false;
  }
  if (!(map_voxel_m >= 0.0) || !std::isfinite(map_voxel_m)) {
    *why = "map voxel size must be >= 0 (0 = measured from the map)";
    return false;
  }
  if (!(footprint_scale > 0.0) || !std::isfinite(footprint_scale)) {
    *why = "footprint scale must be > 0";
    return false;
  }
  if (max_footprint_px < 1 || max_footprint_px > 1024) {
    *why = "max footprint must be 1..1024 px";
    return false;
  }
  if (!(depth_tolerance >= 0.0) || !std::isfinite(depth_tolerance) || !(max_slope >= 0.0) ||
      !std::isfinite(max_slope)) {
    *why = "depth tolerance and max slope must be >= 0";
    return false;
  }
  if (normal_neighbors < 3) {
    *why = "normal neighbours must be >= 3";
    return false;
  }
  return true;
}

namespace {

// The z-buffer of the estimated map as a pyramid: a patch whose footprint
// is r pixels across is written into the cells of the level whose cell size
// is the largest power of two <= r, so every patch costs a few writes
// whatever its size, and a pixel's front depth is the minimum over its cell
// in each level. Cells cover at most one cell more than the footprint on
// each side, which the slope tolerance allows for.
class ZPyramid {
 public:
  ZPyramid(int width, int height, int max_footprint_px) {
    levels_ = 1;
    while ((1 << levels_) <= max_footprint_px) ++levels_;
    for (int l = 0; l < levels_; ++l) {
      const int w = ((width - 1) >> l) + 1;
      const int h = ((height - 1) >> l) + 1;
      offset_[l] = cells_;
      stride_[l] = w;
      cells_ += static_cast<size_t>(w) * h;
    }
    depth_ = std::vector<std::atomic<uint32_t>>(cells_);
  }
  void Clear() {
    for (auto& z : depth_) z.store(std::bit_cast<uint32_t>(kInfinity), std::memory_order_relaxed);
    used_levels_.store(1, std::memory_order_relaxed);
  }
  // The pixels [x0, x1] x [y0, y1] (clipped to the image by the caller), of
  // a patch `footprint` pixels across, at depth z.
  void Splat(int x0, int x1, int y0, int y1, float footprint, float z) {
    const int level =
        std::clamp(static_cast<int>(std::floor(std::log2(std::max(footprint, 1.0f)))), 0, levels_ - 1);
    // Front() reads only the levels some patch of this frame was written to.
    int used = used_levels_.load(std::memory_order_relaxed);
    while (level >= used && !used_levels_.compare_exchange_weak(used, level + 1, std::memory_order_relaxed)) {
    }
    for (int cy = y0 >> level; cy <= y1 >> level; ++cy) {
      std::atomic<uint32_t>* row = &depth_[offset_[level] + static_cast<size_t>(cy) * stride_[level]];
      for (int cx = x0 >> level; cx <= x1 >> level; ++cx) AtomicMinDepth(row[cx], z);
    }
  }
  float Front(int x, int y) const {
    float front = kInfinity;
    const int used = used_levels_.load(std::memory_order_relaxed);
    for (int l = 0; l < used; ++l) {
      const size_t cell = offset_[l] + static_cast<size_t>(y >> l) * stride_[l] + (x >> l);
      front = std::min(front, std::bit_cast<float>(depth_[cell].load(std::memory_order_relaxed)));
    }
    return front;
  }

 private:
  static constexpr int kMaxLevels = 12;
  int levels_ = 1;
  size_t cells_ = 0;
  size_t offset_[kMaxLevels] = {};
  int stride_[kMaxLevels] = {};
  std::vector<std::atomic<uint32_t>> depth_;
  std::atomic<int> used_levels_{1};
};

// The pixel a coordinate falls in (pixel centres at integers). floor(x + .5)
// compiles to one instruction where std::round and lround are libm calls (15 %
// of the metric's time); they differ only on exact halves below zero.
inline float RoundHalfUp(float x) { return std::floor(x + 0.5f); }

// The slope term's tangent: of the angle between the (unoriented) normal
// and the viewing ray, capped; unknown normals take the cap.
float SlopeTangent(const Eigen::Vector3f& normal, const Eigen::Vector3f& ray_unit, float max_slope) {
  if (normal.squaredNorm() == 0.0f) return max_slope;
  const float cosine = std::abs(normal.dot(ray_unit));
  const float sine = std::sqrt(std::max(0.0f, 1.0f - cosine * cosine));
  return sine >= max_slope * cosine ? max_slope : sine / cosine;
}

}  // namespace

ViewMetricResult EvaluateViewMetric(const std::vector<Eigen::Vector3f>& map_est,
                                    const std::vector<SE3d>& T_world_camera_est,
                                    const std::vector<SE3d>& T_world_camera_true, const CameraModel& camera,
                                    const GroundTruthRaycaster& gt, const ViewMetricOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("view metric: " + why);
  if (!camera.IsValid(&why)) throw InputError("view metric: camera: " + why);
  if (T_world_camera_est.size() != T_world_camera_true.size()) {
    throw InputError("view metric: " + std::to_string(T_world_camera_est.size()) + " estimated poses but " +
                     std::to_string(T_world_camera_true.size()) + " true ones; associate them first");
  }
  SIMSLAM_CHECK(map_est.size() < (size_t{1} << 31));
  const size_t n = map_est.size();
  const int w = camera.width;
  const int h = camera.height;
  const float max_range = static_cast<float>(options.max_range_m);
  const bool pinhole = camera.distortion == DistortionModel::kNone;
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  const float focal = std::max(fx, fy);

  // Points in Morton order: neighbouring points project to neighbouring
  // pixels and cast neighbouring rays, which keeps z-buffer and BVH in cache.
  const std::vector<uint32_t> order = MortonOrder(map_est);
  std::vector<Eigen::Vector3f> map(n);
  for (size_t k = 0; k < n; ++k) map[k] = map_est[order[k]];

  // The patch each point stands for: spacing s and the normal.
  const bool measured = options.map_voxel_m == 0.0;
  double spacing = measured ? SurfaceSpacing(map) : options.map_voxel_m;
  // A map of one point (or of duplicates) has no spacing: 1 mm keeps the
  // patches point-like.
  constexpr double kMinSpacing = 1e-3;
  spacing = std::max(spacing, kMinSpacing);
  const float s = static_cast<float>(spacing);
  const bool z_buffer = options.visibility == Visibility::kMap;
  const bool need_normals = options.visibility != Visibility::kFieldOfView;
  const std::vector<Eigen::Vector3f> normals =
      need_normals ? EstimateNormals(map, options.normal_neighbors) : std::vector<Eigen::Vector3f>();
  const float footprint_scale = static_cast<float>(options.footprint_scale);
  const float max_footprint = static_cast<float>(options.max_footprint_px);
  const float tolerance_base = static_cast<float>(options.depth_tolerance) * s;
  const float max_slope = static_cast<float>(options.max_slope);
  // How far the surface under a patch may lie behind the patch's centre
  // depth anywhere in its footprint: the footprint (k * s, one pyramid cell
  // included) times the slope. The patch writes its depth plus this, so
  // only its own slope, not the tested point's, loosens what it hides.
  const auto slope_margin = [&](size_t i, const Eigen::Vector3f& ray_unit_world) {
    return footprint_scale * s * SlopeTangent(normals[i], ray_unit_world, max_slope);
  };

  std::vector<PointAccumulator> acc(n);
  std::vector<int32_t> pixel(n);
  std::vector<float> depth(n);
  std::optional<ZPyramid> pyramid;
  if (z_buffer) pyramid.emplace(w, h, options.max_footprint_px);
  std::atomic<size_t> correspondences{0};
  std::atomic<size_t> ray_misses{0};
  std::atomic<size_t> hidden{0};

  for (size_t t = 0; t < T_world_camera_est.size(); ++t) {
    const Eigen::Matrix3f R_camera_world = T_world_camera_est[t].rotation().transpose().cast<float>();
    const Eigen::Vector3f p_est = T_world_camera_est[t].translation().cast<float>();
    const Eigen::Matrix3f R_world_camera_true = T_world_camera_true[t].rotation().cast<float>();
    const Eigen::Matrix3f R_camera_world_true = R_world_camera_true.transpose();
    const Eigen::Vector3f p_true = T_world_camera_true[t].translation().cast<float>();
    if (pyramid) pyramid->Clear();

    // Pass 1: project with the estimated pose; patches into the z-buffer.
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, n, kPointGrain), [&](const tbb::blocked_range<size_t>& r) {
          for (size_t i = r.begin(); i != r.end(); ++i) {
            pixel[i] = -1;
            const Eigen::Vector3f p_camera = R_camera_world * (map[i] - p_est);
            if (p_camera.z() <= 0.0f || p_camera.squaredNorm() > max_range * max_range) continue;
            float u_f;
            float v_f;
            if (pinhole) {
              u_f = fx * p_camera.x() / p_camera.z() + cx;
              v_f = fy * p_camera.y() / p_camera.z() + cy;
            } else {
              const std::optional<Eigen::Vector2d> uv = camera.Project(p_camera.cast<double>());
              if (!uv) continue;
              u_f = static_cast<float>(uv->x());
              v_f = static_cast<float>(uv->y());
            }
            const float footprint = std::min(footprint_scale * s * focal / p_camera.z(), max_footprint);
            const float half = 0.5f * footprint;
            if (pyramid) {
              // A patch centred just outside the image still
              // hides the border pixels it covers.
              const float x0 = std::max(RoundHalfUp(u_f - half), 0.0f);
              const float x1 = std::min(RoundHalfUp(u_f + half), static_cast<float>(w - 1));
              const float y0 = std::max(RoundHalfUp(v_f - half), 0.0f);
              const float y1 = std::min(RoundHalfUp(v_f + half), static_cast<float>(h - 1));
              if (x0 <= x1 && y0 <= y1) {
                const float margin = slope_margin(i, (map[i] - p_est).normalized());
                pyramid->Splat(static_cast<int>(x0), static_cast<int>(x1), static_cast<int>(y0),
                               static_cast<int>(y1), footprint, p_camera.z() + margin);
              }
            }
            const float u_r = RoundHalfUp(u_f);
            const float v_r = RoundHalfUp(v_f);
            if (!(u_r >= 0.0f && u_r < static_cast<float>(w) && v_r >= 0.0f && v_r < static_cast<float>(h)))
              continue;
            const int u = static_cast<int>(u_r);
            const int v = static_cast<int>(v_r);
            pixel[i] = v * w + u;
            depth[i] = p_camera.z();
          }
        });

    // Pass 2: visible points cast their pixel ray from the true pose.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kPointGrain),
                      [&](const tbb::blocked_range<size_t>& r) {
                        std::vector<uint32_t> seen;
                        std::vector<Eigen::Vector3f> directions;
                        std::vector<float> ranges;
                        std::vector<float> margins;  // mesh visibility: the tolerance of each candidate
                        seen.reserve(r.size());
                        directions.reserve(r.size());
                        ranges.reserve(r.size());
                        size_t hidden_here = 0;
                        for (size_t i = r.begin(); i != r.end(); ++i) {
                          if (pixel[i] < 0) continue;
                          const Eigen::Vector3f ray_world = map[i] - p_est;
                          const float range = ray_world.norm();
                          if (pyramid) {
                            const float front = pyramid->Front(pixel[i] % w, pixel[i] / w);
                            if (depth[i] > front + tolerance_base) {
                              ++hidden_here;
                              continue;
                            }
                          } else if (options.visibility == Visibility::kMesh) {
                            margins.push_back(tolerance_base + slope_margin(i, ray_world / range));
                          }
                          const Eigen::Vector3f ray_camera = R_camera_world * ray_world;
                          seen.push_back(static_cast<uint32_t>(i));
                          ranges.push_back(range);
                          directions.push_back(R_world_camera_true * (ray_camera / range));
                        }
                        if (options.visibility == Visibility::kMesh) {
                          // Not hidden in the GT mesh seen from the estimated camera.
                          std::vector<Eigen::Vector3f> towards(seen.size());
                          for (size_t k = 0; k < seen.size(); ++k)
                            towards[k] = (map[seen[k]] - p_est) / ranges[k];
                          std::vector<float> first_hit(seen.size());
                          gt.CastFrom(p_est, towards.data(), seen.size(), first_hit.data());
                          size_t kept = 0;
                          for (size_t k = 0; k < seen.size(); ++k) {
                            if (first_hit[k] < ranges[k] - margins[k]) {
                              ++hidden_here;
                              continue;
                            }
                            seen[kept] = seen[k];
                            ranges[kept] = ranges[k];
                            directions[kept] = directions[k];
                            ++kept;
                          }
                          seen.resize(kept);
                          ranges.resize(kept);
                          directions.resize(kept);
                        }
                        hidden += hidden_here;
                        std::vector<float> distances(seen.size());
                        gt.CastFrom(p_true, directions.data(), seen.size(), distances.data());
                        size_t hits = 0;
                        for (size_t k = 0; k < seen.size(); ++k) {
                          PointAccumulator& a = acc[seen[k]];
                          ++a.seen;
                          const float d = distances[k];
                          if (d == kInfinity) continue;
                          ++hits;
                          const Eigen::Vector3f& m = map[seen[k]];
                          const Eigen::Vector3f f = p_true + d * directions[k];
                          Pick pick;
                          pick.t = static_cast<int32_t>(t);
                          pick.key = ranges[k];
                          pick.ame = (m - f).norm();
                          // M_q̂^-1 (m* - p̂) = range * u and M_q^-1 (f - p) = d * u: the
                          // default RME is the error along the pixel ray.
                          pick.rme = std::abs(ranges[k] - d);
                          pick.rme_literal = (R_camera_world_true * ((m - p_est) - (f - p_true))).norm();
                          if (a.first.t < 0) a.first = pick;
                          a.last = pick;
                          if (pick.key < a.closest.key) a.closest = pick;
                          a.ame_sum += pick.ame;
                          a.rme_sum += pick.rme;
                          a.rme_literal_sum += pick.rme_literal;
                          ++a.hits;
                        }
                        correspondences += hits;
                        ray_misses += seen.size() - hits;
                      });
  }

  ViewMetricResult result;
  result.points = n;
  result.frames = T_world_camera_est.size();
  result.correspondences = correspondences;
  result.ray_misses = ray_misses;
  result.hidden = hidden;
  result.map_spacing_m = spacing;
  result.map_spacing_measured = measured;
  result.point_ame_all.assign(n, std::numeric_limits<float>::quiet_NaN());
  for (size_t k = 0; k < n; ++k) {
    PointAccumulator& a = acc[k];
    if (a.seen == 0) ++result.never_seen;
    if (a.seen > 0 && a.hits == 0) ++result.no_hit;
    if (a.hits == 0) continue;
    a.mean.ame = static_cast<float>(a.ame_sum / a.hits);
    result.point_ame_all[order[k]] = a.mean.ame;
    a.mean.rme = static_cast<float>(a.rme_sum / a.hits);
    a.mean.rme_literal = static_cast<float>(a.rme_literal_sum / a.hits);
  }
  Finish(acc, &PointAccumulator::first, &result.first);
  Finish(acc, &PointAccumulator::last, &result.last);
  Finish(acc, &PointAccumulator::closest, &result.closest);
  Finish(acc, &PointAccumulator::mean, &result.all);
  return result;
}

}  // namespace simslam
