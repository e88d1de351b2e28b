// View-based correspondence metric: visibility by z-buffer, rays cast into
// an Embree mesh or a voxelised GT cloud (see view_metric.h).
#include "simslam/eval/view_metric.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "morton.h"
#include "simslam/core/error.h"
#include "simslam/eval/cloud_io.h"

namespace simslam {
namespace {

// Voxel grids beyond this many cells (512 MiB of occupancy bits) are refused.
constexpr uint64_t kMaxVoxels = uint64_t{1} << 32;
// Points per TBB task in the per-frame passes.
constexpr size_t kPointGrain = 8192;
constexpr float kInfinity = std::numeric_limits<float>::infinity();

class MeshRaycaster : public GroundTruthRaycaster {
 public:
  explicit MeshRaycaster(const PlyData& mesh) {
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw InputError("embree: cannot create a device");
    scene_ = rtcNewScene(device_);
    // Watertight intersection: without it a ray through an edge shared by
    // two triangles can slip through and report the surface behind, which
    // here reads as a metre-sized map error at every mesh seam.
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
    for (size_t i = 0; i < mesh.positions.size(); ++i)
      std::memcpy(vertices + 3 * i, mesh.positions[i].data(), 12);
    auto* indices = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.faces.size()));
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const int v = mesh.faces[f][k];
        if (v < 0 || static_cast<size_t>(v) >= mesh.positions.size()) {
          rtcReleaseGeometry(geometry);
          Release();
          throw InputError("GT mesh: face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                           " of " + std::to_string(mesh.positions.size()));
        }
        indices[3 * f + k] = static_cast<uint32_t>(v);
      }
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene_);
  }
  ~MeshRaycaster() override { Release(); }
  MeshRaycaster(const MeshRaycaster&) = delete;
  MeshRaycaster& operator=(const MeshRaycaster&) = delete;

  void CastFrom(const Eigen::Vector3f& origin, const Eigen::Vector3f* directions, size_t count,
                float* distances) const override {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (size_t begin = 0; begin < count; begin += 16) {
      const size_t lanes = std::min<size_t>(16, count - begin);
      alignas(64) int valid[16];
      alignas(64) RTCRayHit16 packet;
      for (size_t k = 0; k < 16; ++k) {
        const bool on = k < lanes;
        valid[k] = on ? -1 : 0;
        const Eigen::Vector3f& d = directions[begin + (on ? k : 0)];
        packet.ray.org_x[k] = origin.x();
        packet.ray.org_y[k] = origin.y();
        packet.ray.org_z[k] = origin.z();
        packet.ray.dir_x[k] = d.x();
        packet.ray.dir_y[k] = d.y();
        packet.ray.dir_z[k] = d.z();
        packet.ray.tnear[k] = 0.0f;
        packet.ray.tfar[k] = kInfinity;
        packet.ray.mask[k] = ~0u;
        packet.ray.time[k] = 0.0f;
        packet.ray.flags[k] = 0;
        packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, scene_, &context, &packet);
      for (size_t k = 0; k < lanes; ++k) {
        distances[begin + k] =
            packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID ? kInfinity : packet.ray.tfar[k];
      }
    }
  }

  std::optional<float> Cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction) const override {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rayhit{};
    rayhit.ray.org_x = origin.x();
    rayhit.ray.org_y = origin.y();
    rayhit.ray.org_z = origin.z();
    rayhit.ray.dir_x = direction.x();
    rayhit.ray.dir_y = direction.y();
    rayhit.ray.dir_z = direction.z();
    rayhit.ray.tnear = 0.0f;
    rayhit.ray.tfar = kInfinity;
    rayhit.ray.mask = ~0u;
    rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &context, &rayhit);
    if (rayhit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    return rayhit.ray.tfar;
  }

 private:
  void Release() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
    scene_ = nullptr;
    device_ = nullptr;
  }
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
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

bool ViewMetricOptions::IsValid(std::string* why) const {
  if (!(max_range_m > 0.0)) {
    *why = "max range must be > 0";
    return false;
  }
  if (!(map_voxel_m > 0.0) || !std::isfinite(map_voxel_m)) {
    *why = "map voxel size must be > 0";
    return false;
  }
  if (splat_radius_px < 0) {
    *why = "splat radius must be >= 0";
    return false;
  }
  return true;
}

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
  const float tolerance = static_cast<float>(options.map_voxel_m);
  const float max_range = static_cast<float>(options.max_range_m);
  const int radius = options.splat_radius_px;
  const bool pinhole = camera.distortion == DistortionModel::kNone;
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);

  // Points in Morton order: neighbouring points project to neighbouring
  // pixels and cast neighbouring rays, which keeps z-buffer and BVH in cache.
  const std::vector<uint32_t> order = MortonOrder(map_est);
  std::vector<Eigen::Vector3f> map(n);
  for (size_t k = 0; k < n; ++k) map[k] = map_est[order[k]];

  std::vector<PointAccumulator> acc(n);
  std::vector<int32_t> pixel(n);
  std::vector<float> depth(n);
  const size_t pixels = static_cast<size_t>(w) * h;
  std::vector<std::atomic<uint32_t>> nearest(pixels);
  std::vector<float> row_min(pixels);
  std::vector<float> front(pixels);
  std::atomic<size_t> correspondences{0};
  std::atomic<size_t> ray_misses{0};

  for (size_t t = 0; t < T_world_camera_est.size(); ++t) {
    const Eigen::Matrix3f R_camera_world = T_world_camera_est[t].rotation().transpose().cast<float>();
    const Eigen::Vector3f p_est = T_world_camera_est[t].translation().cast<float>();
    const Eigen::Matrix3f R_world_camera_true = T_world_camera_true[t].rotation().cast<float>();
    const Eigen::Matrix3f R_camera_world_true = R_world_camera_true.transpose();
    const Eigen::Vector3f p_true = T_world_camera_true[t].translation().cast<float>();
    for (auto& z : nearest) z.store(std::bit_cast<uint32_t>(kInfinity), std::memory_order_relaxed);

    // Pass 1: project with the estimated pose; the nearest depth per pixel.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kPointGrain),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t i = r.begin(); i != r.end(); ++i) {
                          pixel[i] = -1;
                          const Eigen::Vector3f p_camera = R_camera_world * (map[i] - p_est);
                          if (p_camera.z() <= 0.0f || p_camera.squaredNorm() > max_range * max_range)
                            continue;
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
                          const int u = static_cast<int>(std::lround(u_f));
                          const int v = static_cast<int>(std::lround(v_f));
                          // A point just outside the image still occludes the
                          // border pixels its splat covers: clamp it onto the
                          // border for the z-buffer, but it is not itself seen.
                          if (u < -radius || u >= w + radius || v < -radius || v >= h + radius) continue;
                          const int u_in = std::clamp(u, 0, w - 1);
                          const int v_in = std::clamp(v, 0, h - 1);
                          AtomicMinDepth(nearest[static_cast<size_t>(v_in) * w + u_in], p_camera.z());
                          if (u != u_in || v != v_in) continue;
                          pixel[i] = v * w + u;
                          depth[i] = p_camera.z();
                        }
                      });
    // Splat: a separable min filter spreads each point over its square.
    tbb::parallel_for(0, h, [&](int y) {
      for (int x = 0; x < w; ++x) {
        float m = kInfinity;
        for (int k = std::max(0, x - radius); k <= std::min(w - 1, x + radius); ++k) {
          m = std::min(m, std::bit_cast<float>(
                              nearest[static_cast<size_t>(y) * w + k].load(std::memory_order_relaxed)));
        }
        row_min[static_cast<size_t>(y) * w + x] = m;
      }
    });
    tbb::parallel_for(0, h, [&](int y) {
      for (int x = 0; x < w; ++x) {
        float m = kInfinity;
        for (int k = std::max(0, y - radius); k <= std::min(h - 1, y + radius); ++k) {
          m = std::min(m, row_min[static_cast<size_t>(k) * w + x]);
        }
        front[static_cast<size_t>(y) * w + x] = m;
      }
    });

    // Pass 2: visible points cast their pixel ray from the true pose.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kPointGrain),
                      [&](const tbb::blocked_range<size_t>& r) {
                        std::vector<uint32_t> seen;
                        std::vector<Eigen::Vector3f> directions;
                        std::vector<float> ranges;
                        seen.reserve(r.size());
                        directions.reserve(r.size());
                        ranges.reserve(r.size());
                        for (size_t i = r.begin(); i != r.end(); ++i) {
                          if (pixel[i] < 0 || depth[i] > front[static_cast<size_t>(pixel[i])] + tolerance)
                            continue;
                          const Eigen::Vector3f ray_camera = R_camera_world * (map[i] - p_est);
                          const float range = ray_camera.norm();
                          seen.push_back(static_cast<uint32_t>(i));
                          ranges.push_back(range);
                          directions.push_back(R_world_camera_true * (ray_camera / range));
                        }
                        std::vector<float> distances(seen.size());
                        gt.CastFrom(p_true, directions.data(), seen.size(), distances.data());
                        size_t hits = 0;
                        for (size_t k = 0; k < seen.size(); ++k) {
                          PointAccumulator& a = acc[seen[k]];
                          ++a.seen;
                          const float s = distances[k];
                          if (s == kInfinity) continue;
                          ++hits;
                          const Eigen::Vector3f& m = map[seen[k]];
                          const Eigen::Vector3f f = p_true + s * directions[k];
                          Pick pick;
                          pick.t = static_cast<int32_t>(t);
                          pick.key = ranges[k];
                          pick.ame = (m - f).norm();
                          // M_q̂^-1 (m* - p̂) = range * u and M_q^-1 (f - p) = s * u: the
                          // default RME is the error along the pixel ray.
                          pick.rme = std::abs(ranges[k] - s);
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
