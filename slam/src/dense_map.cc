// Dense map: keyframe points kept in their camera frames, merged under the
// current poses into a voxel-filtered cloud and a ray-cast occupancy grid.
#include "simslam/slam/dense_map.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "simslam/core/error.h"

namespace simslam {
namespace {

using Rgb = std::array<uint8_t, 3>;

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

// Integer voxel coordinates relative to the lowest voxel of a box, packed
// with just enough bits per axis that numeric key order is the lexicographic
// order of (x, y, z), whatever the box.
class VoxelKeys {
 public:
  VoxelKeys(const Eigen::AlignedBox3f& bounds, double voxel_size) : voxel_size_(voxel_size) {
    // Non-finite or absurdly far points come from a caller's broken pose or
    // depth; the limit keeps voxel coordinates well inside int64.
    constexpr double kMaxVoxelCoordinate = 1e18;
    SIMSLAM_CHECK(bounds.min().allFinite() && bounds.max().allFinite());
    const double max_abs = std::max(bounds.min().cwiseAbs().maxCoeff(), bounds.max().cwiseAbs().maxCoeff());
    SIMSLAM_CHECK(max_abs / voxel_size < kMaxVoxelCoordinate);
    for (int a = 0; a < 3; ++a) {
      base_[a] = Voxel(bounds.min()[a]);
      bits_[a] = static_cast<int>(std::bit_width(static_cast<uint64_t>(Voxel(bounds.max()[a]) - base_[a])));
    }
    total_bits_ = bits_[0] + bits_[1] + bits_[2];
    // 2^63 voxels is far beyond any map; more means a pose or depth is absurd.
    SIMSLAM_CHECK(total_bits_ < 64);
  }

  int total_bits() const { return total_bits_; }

  // The point must lie in the box: one outside would alias another voxel.
  uint64_t Key(const Eigen::Vector3f& p) const {
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const auto v = static_cast<uint64_t>(Voxel(p[a]) - base_[a]);
      SIMSLAM_CHECK(v >> bits_[a] == 0);
      key = key << bits_[a] | v;
    }
    return key;
  }

 private:
  int64_t Voxel(float v) const { return static_cast<int64_t>(std::floor(v / voxel_size_)); }

  double voxel_size_;
  std::array<int64_t, 3> base_{};
  std::array<int, 3> bits_{};
  int total_bits_ = 0;
};

struct KeyedPoint {
  uint64_t key;
  Eigen::Vector3f p;
  Rgb rgb;
};

struct Cloud {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Rgb> colors;
};

// Stable LSD radix sort of data[0, count) on the key bits below `bits`, 8
// bits a pass, through `scratch`; the result ends up back in `data`.
void RadixSortLowBits(KeyedPoint* data, KeyedPoint* scratch, size_t count, int bits) {
  KeyedPoint* in = data;
  KeyedPoint* out = scratch;
  for (int shift = 0; shift < bits; shift += 8) {
    std::array<size_t, 256> next{};
    for (size_t i = 0; i < count; ++i) ++next[(in[i].key >> shift) & 0xff];
    // A digit every point shares (high bits of a narrow bucket) orders nothing.
    if (*std::max_element(next.begin(), next.end()) == count) continue;
    size_t sum = 0;
    for (size_t& n : next) sum += std::exchange(n, sum);
    for (size_t i = 0; i < count; ++i) out[next[(in[i].key >> shift) & 0xff]++] = in[i];
    std::swap(in, out);
  }
  if (in != data) std::copy(in, in + count, data);
}

// Whether pixel (x, y) sits on a depth discontinuity: a 4-neighbour with
// depth differs from it by more than `ratio` of its depth. Silhouette
// points are where a small pose or voxel error moves a point off a thin
// object, so the view-based map error would score the wall behind it.
bool IsOnDepthEdge(const ImageF32& depth, int x, int y, float ratio) {
  const float z = depth.at(x, y);
  const int dx[4] = {-1, 1, 0, 0}, dy[4] = {0, 0, -1, 1};
  for (int k = 0; k < 4; ++k) {
    const int xx = x + dx[k], yy = y + dy[k];
    if (xx < 0 || yy < 0 || xx >= depth.width || yy >= depth.height) continue;
    const float n = depth.at(xx, yy);
    if (n > 0.0f && std::abs(n - z) > ratio * z) return true;
  }
  return false;
}

// One point per occupied voxel: the mean position and colour of the points in
// it, ordered by voxel coordinates (x, then y, then z).
//
// `source` hands out its points in chunks: num_chunks(), ChunkSize(c) and
// ForEach(c, emit) calling emit(p, rgb) for each point of chunk c, the same
// points in the same order on every call; all points lie in `bounds`. Two
// passes over the chunks (count per bucket of the keys' top bits, then a
// stable scatter into buckets) and a stable radix sort of each bucket in
// cache: points with equal keys are summed in source order, so the result
// depends on the source alone, not on threads. Only keys and the scattered
// points are stored, not a copy of the input.
template <typename Source>
Cloud VoxelFilter(const Source& source, const Eigen::AlignedBox3f& bounds, double voxel_size) {
  const size_t num_chunks = source.num_chunks();
  std::vector<size_t> chunk_begin(num_chunks + 1, 0);
  for (size_t c = 0; c < num_chunks; ++c) chunk_begin[c + 1] = chunk_begin[c] + source.ChunkSize(c);
  const size_t n = chunk_begin.back();
  if (n == 0) return {};
  const VoxelKeys keys(bounds, voxel_size);
  // A few hundred points per bucket on average, at most 4096 buckets (one
  // histogram per chunk stays small).
  constexpr int kMaxBucketBits = 12;
  const int bucket_bits =
      std::min({keys.total_bits(), kMaxBucketBits, static_cast<int>(std::bit_width(n >> 8))});
  const int shift = keys.total_bits() - bucket_bits;
  const size_t num_buckets = size_t{1} << bucket_bits;

  // The first pass's keys are kept, so that both passes agree on them
  // whatever the compiler makes of the floating point in each.
  auto key_of = std::make_unique_for_overwrite<uint64_t[]>(n);
  std::vector<size_t> offsets(num_chunks * num_buckets, 0);
  tbb::parallel_for(size_t{0}, num_chunks, [&](size_t c) {
    size_t i = chunk_begin[c];
    size_t* count = &offsets[c * num_buckets];
    source.ForEach(c, [&](const Eigen::Vector3f& p, const Rgb&) {
      const uint64_t key = keys.Key(p);
      key_of[i++] = key;
      ++count[key >> shift];
    });
  });
  // Each chunk's write position in each bucket, chunks in order.
  std::vector<size_t> bucket_begin(num_buckets + 1, 0);
  size_t sum = 0;
  for (size_t b = 0; b < num_buckets; ++b) {
    bucket_begin[b] = sum;
    for (size_t c = 0; c < num_chunks; ++c) sum += std::exchange(offsets[c * num_buckets + b], sum);
  }
  bucket_begin[num_buckets] = sum;
  auto sorted = std::make_unique_for_overwrite<KeyedPoint[]>(n);
  tbb::parallel_for(size_t{0}, num_chunks, [&](size_t c) {
    size_t i = chunk_begin[c];
    size_t* next = &offsets[c * num_buckets];
    source.ForEach(c, [&](const Eigen::Vector3f& p, const Rgb& rgb) {
      const uint64_t key = key_of[i++];
      sorted[next[key >> shift]++] = {key, p, rgb};
    });
  });
  key_of.reset();

  // Per bucket: sort, then write the voxel means over the bucket's start.
  tbb::enumerable_thread_specific<std::vector<KeyedPoint>> scratch;
  std::vector<size_t> voxels_before(num_buckets + 1, 0);
  tbb::parallel_for(size_t{0}, num_buckets, [&](size_t b) {
    const size_t first = bucket_begin[b], last = bucket_begin[b + 1];
    std::vector<KeyedPoint>& buffer = scratch.local();
    if (buffer.size() < last - first) buffer.resize(last - first);
    RadixSortLowBits(&sorted[first], buffer.data(), last - first, shift);
    size_t voxel = first;
    for (size_t i = first; i < last;) {
      Eigen::Vector3d sum_p = Eigen::Vector3d::Zero();
      Eigen::Vector3d sum_rgb = Eigen::Vector3d::Zero();
      size_t j = i;
      for (; j < last && sorted[j].key == sorted[i].key; ++j) {
        sum_p += sorted[j].p.cast<double>();
        sum_rgb += Eigen::Vector3d(sorted[j].rgb[0], sorted[j].rgb[1], sorted[j].rgb[2]);
      }
      const double count = static_cast<double>(j - i);
      KeyedPoint& mean = sorted[voxel++];
      mean.p = (sum_p / count).cast<float>();
      for (int c = 0; c < 3; ++c) mean.rgb[c] = static_cast<uint8_t>(std::lround(sum_rgb[c] / count));
      i = j;
    }
    voxels_before[b + 1] = voxel - first;
  });
  for (size_t b = 0; b < num_buckets; ++b) voxels_before[b + 1] += voxels_before[b];
  Cloud out;
  out.positions.resize(voxels_before.back());
  out.colors.resize(voxels_before.back());
  tbb::parallel_for(size_t{0}, num_buckets, [&](size_t b) {
    for (size_t v = voxels_before[b]; v < voxels_before[b + 1]; ++v) {
      const KeyedPoint& mean = sorted[bucket_begin[b] + v - voxels_before[b]];
      out.positions[v] = mean.p;
      out.colors[v] = mean.rgb;
    }
  });
  return out;
}

// A plain list of points, for VoxelFilter, in chunks of fixed size (so that
// the partition, and with it every sum, does not depend on threads).
struct PointList {
  static constexpr size_t kChunk = size_t{1} << 16;
  const std::vector<Eigen::Vector3f>& positions;
  const std::vector<Rgb>& colors;

  size_t num_chunks() const { return (positions.size() + kChunk - 1) / kChunk; }
  size_t ChunkSize(size_t c) const { return std::min(kChunk, positions.size() - c * kChunk); }
  template <typename Emit>
  void ForEach(size_t c, Emit&& emit) const {
    for (size_t i = c * kChunk; i < c * kChunk + ChunkSize(c); ++i) emit(positions[i], colors[i]);
  }
};

bool SameCamera(const CameraModel& a, const CameraModel& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
         a.cy == b.cy && a.distortion == b.distortion && a.coeffs == b.coeffs;
}

// Bresenham's line from (x0, y0) to (x1, y1) in cells, every cell visited once.
template <typename Visit>
void TraceLine(int x0, int y0, int x1, int y1, bool include_end, Visit visit) {
  const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
  const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  while (x0 != x1 || y0 != y1) {
    visit(x0, y0);
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
  if (include_end) visit(x1, y1);
}

}  // namespace

bool DenseMapOptions::IsValid(std::string* why) const {
  if (!(voxel_size > 0.0 && std::isfinite(voxel_size))) return Fail(why, "voxel_size must be > 0 and finite");
  if (!(min_depth >= 0.0 && std::isfinite(min_depth))) return Fail(why, "min_depth must be >= 0 and finite");
  if (!(max_depth > min_depth && std::isfinite(max_depth))) {
    return Fail(why, "max_depth must be finite and > min_depth");
  }
  if (pixel_stride < 1) return Fail(why, "pixel_stride must be >= 1");
  if (!(max_edge_step > 0.0)) return Fail(why, "max_edge_step must be > 0");
  if (!(grid_resolution > 0.0 && std::isfinite(grid_resolution))) {
    return Fail(why, "grid_resolution must be > 0 and finite");
  }
  if (!std::isfinite(obstacle_min_height)) return Fail(why, "obstacle_min_height must be finite");
  if (!(obstacle_max_height > obstacle_min_height && std::isfinite(obstacle_max_height))) {
    return Fail(why, "obstacle_max_height must be finite and > obstacle_min_height");
  }
  if (!(grid_margin >= 0.0 && std::isfinite(grid_margin))) {
    return Fail(why, "grid_margin must be >= 0 and finite");
  }
  return true;
}

struct DenseMap::Impl {
  struct Keyframe {
    std::vector<Eigen::Vector3f> p_camera;
    std::vector<Rgb> colors;
    Eigen::AlignedBox3f bounds_camera;  // of p_camera: world bounds without a pass over the points
  };
  // A keyframe with its pose, for the builds.
  struct Posed {
    const Keyframe* keyframe = nullptr;
    Eigen::Matrix3d R_world_camera;
    Eigen::Vector3d t_world_camera;
  };

  // The keyframes' points under their poses, one chunk per keyframe, for VoxelFilter.
  struct PosedPoints {
    const std::vector<Posed>& posed;

    size_t num_chunks() const { return posed.size(); }
    size_t ChunkSize(size_t k) const { return posed[k].keyframe->p_camera.size(); }
    template <typename Emit>
    void ForEach(size_t k, Emit&& emit) const {
      const Keyframe& keyframe = *posed[k].keyframe;
      const Eigen::Matrix3f R_world_camera = posed[k].R_world_camera.cast<float>();
      const Eigen::Vector3f t_world_camera = posed[k].t_world_camera.cast<float>();
      for (size_t i = 0; i < keyframe.p_camera.size(); ++i) {
        emit(R_world_camera * keyframe.p_camera[i] + t_world_camera, keyframe.colors[i]);
      }
    }
  };

  // Keyframes that have a pose, in id order (the order points are merged in).
  std::vector<Posed> WithPoses(const std::map<int, SE3d>& T_world_keyframe) const {
    std::vector<Posed> posed;
    for (const auto& [id, keyframe] : keyframes) {
      const auto pose = T_world_keyframe.find(id);
      if (pose == T_world_keyframe.end()) continue;
      posed.push_back({&keyframe, pose->second.rotation(), pose->second.translation()});
    }
    return posed;
  }

  DenseMapOptions options;
  std::map<int, Keyframe> keyframes;
  // Rays (z = 1) of the pixels on the stride grid, for the last camera seen:
  // distorted models invert their distortion iteratively, per pixel, and a
  // SLAM run feeds one camera throughout. NaN marks pixels without a forward
  // ray (beyond 90 degrees off-axis in a fisheye).
  CameraModel rays_camera;
  std::vector<Eigen::Vector3f> rays;
};

DenseMap::DenseMap(const DenseMapOptions& options) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("map." + why);
  impl_->options = options;
}

DenseMap::~DenseMap() = default;
DenseMap::DenseMap(DenseMap&&) noexcept = default;
DenseMap& DenseMap::operator=(DenseMap&&) noexcept = default;

void DenseMap::AddKeyframe(int keyframe_id, const ImageF32& depth_z_m, const ImageRgb8& rgb,
                           const CameraModel& camera) {
  SIMSLAM_CHECK(depth_z_m.channels == 1 && rgb.channels == 3);
  SIMSLAM_CHECK(depth_z_m.width == camera.width && depth_z_m.height == camera.height);
  SIMSLAM_CHECK(rgb.width == camera.width && rgb.height == camera.height);
  const DenseMapOptions& options = impl_->options;
  const int stride = options.pixel_stride;
  const int columns = (camera.width + stride - 1) / stride;
  const int rows = (camera.height + stride - 1) / stride;
  if (impl_->rays.empty() || !SameCamera(impl_->rays_camera, camera)) {
    impl_->rays_camera = camera;
    impl_->rays.assign(static_cast<size_t>(columns) * rows, Eigen::Vector3f::Constant(NAN));
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < columns; ++c) {
        const Eigen::Vector3d ray = camera.Unproject(Eigen::Vector2d(c * stride, r * stride));
        if (ray.z() > 0.0) impl_->rays[static_cast<size_t>(r) * columns + c] = (ray / ray.z()).cast<float>();
      }
    }
  }

  std::vector<Eigen::Vector3f> p_camera;
  std::vector<Rgb> colors;
  p_camera.reserve(impl_->rays.size());
  colors.reserve(impl_->rays.size());
  Eigen::AlignedBox3f bounds;
  const auto min_depth = static_cast<float>(options.min_depth);
  const auto max_depth = static_cast<float>(options.max_depth);
  const auto edge_ratio = static_cast<float>(options.max_edge_step);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      const int x = c * stride, y = r * stride;
      const float depth = depth_z_m.at(x, y);
      // 0 means no measurement even when min_depth is 0; written so that NaN
      // fails too.
      if (!(depth > 0.0f && depth >= min_depth && depth <= max_depth)) continue;
      if (IsOnDepthEdge(depth_z_m, x, y, edge_ratio)) continue;
      const Eigen::Vector3f& ray = impl_->rays[static_cast<size_t>(r) * columns + c];
      if (std::isnan(ray.z())) continue;
      p_camera.push_back(depth * ray);
      colors.push_back({rgb.at(x, y, 0), rgb.at(x, y, 1), rgb.at(x, y, 2)});
      bounds.extend(p_camera.back());
    }
  }
  Cloud cloud = VoxelFilter(PointList{p_camera, colors}, bounds, options.voxel_size);
  Eigen::AlignedBox3f filtered_bounds;
  for (const Eigen::Vector3f& p : cloud.positions) filtered_bounds.extend(p);
  impl_->keyframes[keyframe_id] = {std::move(cloud.positions), std::move(cloud.colors), filtered_bounds};
}

size_t DenseMap::keyframe_count() const { return impl_->keyframes.size(); }

PlyData DenseMap::BuildCloud(const std::map<int, SE3d>& T_world_keyframe) const {
  const std::vector<Impl::Posed> posed = impl_->WithPoses(T_world_keyframe);
  // The world box of each keyframe's box holds its points, up to the float
  // rounding of their transform (a few 1e-7 of the coordinates), which the
  // slack covers.
  Eigen::AlignedBox3f bounds;
  for (const Impl::Posed& kf : posed) {
    const Eigen::AlignedBox3f& box = kf.keyframe->bounds_camera;
    if (box.isEmpty()) continue;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3f corner = box.corner(static_cast<Eigen::AlignedBox3f::CornerType>(i));
      bounds.extend((kf.R_world_camera * corner.cast<double>() + kf.t_world_camera).cast<float>());
    }
  }
  constexpr float kRelativeSlack = 1e-5f;
  const float slack =
      static_cast<float>(impl_->options.voxel_size) +
      kRelativeSlack * std::max(bounds.min().cwiseAbs().maxCoeff(), bounds.max().cwiseAbs().maxCoeff());
  bounds.min().array() -= slack;
  bounds.max().array() += slack;
  Cloud cloud = VoxelFilter(Impl::PosedPoints{posed}, bounds, impl_->options.voxel_size);
  PlyData ply;
  ply.positions = std::move(cloud.positions);
  ply.colors = std::move(cloud.colors);
  return ply;
}

OccupancyGrid DenseMap::BuildGrid(const std::map<int, SE3d>& T_world_keyframe, double floor_z) const {
  const DenseMapOptions& options = impl_->options;
  const double res = options.grid_resolution;
  SIMSLAM_CHECK(std::isfinite(floor_z));
  const std::vector<Impl::Posed> posed = impl_->WithPoses(T_world_keyframe);
  if (posed.empty()) return OccupancyGrid(0, 0, res, Eigen::Vector2d::Zero());
  const auto to_world = [](const Impl::Posed& kf, const Eigen::Vector3f& p_camera) -> Eigen::Vector3d {
    return kf.R_world_camera * p_camera.cast<double>() + kf.t_world_camera;
  };

  // Exact bounds of every camera and point, per keyframe and in all: the
  // margin is measured from what was observed, and no ray leaves the grid.
  std::vector<Eigen::Array2d> lo(posed.size()), hi(posed.size());
  tbb::parallel_for(size_t{0}, posed.size(), [&](size_t k) {
    lo[k] = hi[k] = posed[k].t_world_camera.head<2>().array();
    for (const Eigen::Vector3f& p_camera : posed[k].keyframe->p_camera) {
      const Eigen::Array2d p_world = to_world(posed[k], p_camera).head<2>().array();
      lo[k] = lo[k].min(p_world);
      hi[k] = hi[k].max(p_world);
    }
  });
  Eigen::Array2d lo_all = lo[0], hi_all = hi[0];
  for (size_t k = 1; k < posed.size(); ++k) {
    lo_all = lo_all.min(lo[k]);
    hi_all = hi_all.max(hi[k]);
  }
  SIMSLAM_CHECK(lo_all.allFinite() && hi_all.allFinite());
  // The origin snaps to a multiple of the resolution, as the GT grid's does,
  // so that cells of the two grids coincide when they are compared.
  const Eigen::Array2d origin = ((lo_all - options.grid_margin) / res).floor() * res;
  const Eigen::Array2d extent = ((hi_all + options.grid_margin - origin) / res).floor() + 1.0;
  // Ray keys hold cell indices in 31 bits; a grid that large would not fit in memory anyway.
  SIMSLAM_CHECK(extent.prod() < static_cast<double>(std::numeric_limits<int32_t>::max()));
  OccupancyGrid grid(static_cast<int>(extent.x()), static_cast<int>(extent.y()), res, origin.matrix());
  const int width = grid.width, height = grid.height;
  // Clamped: rounding must not put a point of the bounds outside them.
  const auto cell_of = [&](const Eigen::Vector3d& p_world) -> Eigen::Array2i {
    return {std::clamp(static_cast<int>(std::floor((p_world.x() - origin.x()) / res)), 0, width - 1),
            std::clamp(static_cast<int>(std::floor((p_world.y() - origin.y()) / res)), 0, height - 1)};
  };
  const auto index_of = [width](const Eigen::Array2i& cell) {
    return static_cast<uint64_t>(cell.y()) * width + cell.x();
  };
  const auto ray_key = [](uint64_t start, uint64_t end, bool exclude_end) {
    return start << 32 | end << 1 | (exclude_end ? 1 : 0);
  };

  // Per keyframe, the distinct rays (start cell, end cell, whether the end
  // cell stays out) and obstacle cells: thousands of points share a few
  // hundred end cells, so tracing distinct rays saves most of the work.
  // Stamps over the keyframe's own cell window find repeats without sorting;
  // a stamp is the keyframe's index + 1, unique, so windows need no clearing.
  const double band_lo = floor_z + options.obstacle_min_height;
  const double band_hi = floor_z + options.obstacle_max_height;
  struct Stamps {
    std::vector<uint32_t> ray_end;  // two per cell: end cell included, excluded
    std::vector<uint32_t> obstacle;
  };
  tbb::enumerable_thread_specific<Stamps> thread_stamps;
  std::vector<std::vector<uint64_t>> rays(posed.size()), obstacles(posed.size());
  tbb::parallel_for(size_t{0}, posed.size(), [&](size_t k) {
    const Eigen::Vector3d camera = posed[k].t_world_camera;
    const auto stamp = static_cast<uint32_t>(k + 1);
    const Eigen::Array2i window_lo = cell_of(Eigen::Vector3d(lo[k].x(), lo[k].y(), 0.0));
    const Eigen::Array2i window_hi = cell_of(Eigen::Vector3d(hi[k].x(), hi[k].y(), 0.0));
    const int window_width = window_hi.x() - window_lo.x() + 1;
    const size_t window_cells = static_cast<size_t>(window_width) * (window_hi.y() - window_lo.y() + 1);
    Stamps& stamps = thread_stamps.local();
    if (stamps.obstacle.size() < window_cells) {
      stamps.obstacle.resize(window_cells, 0);
      stamps.ray_end.resize(2 * window_cells, 0);
    }
    const auto window_index = [&](const Eigen::Array2i& cell) {
      const Eigen::Array2i local = (cell - window_lo).max(0).min(window_hi - window_lo);
      return static_cast<size_t>(local.y()) * window_width + local.x();
    };
    const uint64_t camera_cell = index_of(cell_of(camera));
    std::vector<uint64_t> clipped_start;
    for (const Eigen::Vector3f& p_camera : posed[k].keyframe->p_camera) {
      const Eigen::Vector3d p_world = to_world(posed[k], p_camera);
      const bool obstacle = p_world.z() >= band_lo && p_world.z() <= band_hi;
      if (obstacle) {
        const Eigen::Array2i cell = cell_of(p_world);
        uint32_t& seen = stamps.obstacle[window_index(cell)];
        if (seen != stamp) obstacles[k].push_back(index_of(cell));
        seen = stamp;
      }
      // Only the part of the ray at or below the top of the band says that
      // the space an obstacle would take is empty; above it (towards a
      // ceiling, say) the ray passes over whatever stands there.
      if (camera.z() > band_hi && p_world.z() > band_hi) continue;
      double t_end = 1.0;
      if (p_world.z() > band_hi) t_end = (band_hi - camera.z()) / (p_world.z() - camera.z());
      const Eigen::Array2i end = cell_of(camera + t_end * (p_world - camera));
      if (camera.z() > band_hi) {
        // Seen from above the band: the ray enters it part way.
        const double t_start = (camera.z() - band_hi) / (camera.z() - p_world.z());
        const uint64_t start = index_of(cell_of(camera + t_start * (p_world - camera)));
        clipped_start.push_back(ray_key(start, index_of(end), obstacle));
        continue;
      }
      // Floor points and clipped rays clear their end cell; an obstacle's stays out.
      uint32_t& seen = stamps.ray_end[2 * window_index(end) + (obstacle ? 1 : 0)];
      if (seen != stamp) rays[k].push_back(ray_key(camera_cell, index_of(end), obstacle));
      seen = stamp;
    }
    std::sort(clipped_start.begin(), clipped_start.end());
    std::unique_copy(clipped_start.begin(), clipped_start.end(), std::back_inserter(rays[k]));
  });

  // Marks are idempotent and occupied wins at the end, so the order rays are
  // traced in does not matter.
  std::vector<uint8_t> free(grid.cells.size(), 0), occupied(grid.cells.size(), 0);
  for (size_t k = 0; k < posed.size(); ++k) {
    for (const uint64_t ray : rays[k]) {
      const auto start = static_cast<int>(ray >> 32);
      const auto end = static_cast<int>((ray & 0xffffffffu) >> 1);
      const bool include_end = (ray & 1) == 0;
      TraceLine(start % width, start / width, end % width, end / width, include_end,
                [&](int x, int y) { free[static_cast<size_t>(y) * width + x] = 1; });
    }
    for (const uint64_t cell : obstacles[k]) occupied[cell] = 1;
  }
  for (size_t i = 0; i < grid.cells.size(); ++i) {
    grid.cells[i] =
        occupied[i] ? OccupancyGrid::kOccupied : (free[i] ? OccupancyGrid::kFree : OccupancyGrid::kUnknown);
  }
  return grid;
}

}  // namespace simslam
