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
#include <limits>
#include <memory>
#include <mutex>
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
// points in the same order on every call; all points lie in `bounds`. A pass
// over the chunks counts the points per bucket of the keys' top bits; then,
// for each run of buckets that holds at most `max_sorted_points` points (or
// one bucket), a pass scatters that run's points into its buckets, stably,
// and each bucket is radix-sorted in cache and reduced. Points with equal
// keys are summed in source order, so the result depends on the source
// alone: not on threads, nor on max_sorted_points, which only bounds the
// memory (24 bytes a point, beside 8 for every point's key).
template <typename Source>
Cloud VoxelFilter(const Source& source, const Eigen::AlignedBox3f& bounds, double voxel_size,
                  size_t max_sorted_points) {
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

  // The first pass's keys are kept, so that every pass agrees on them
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
  // Runs of buckets [first, last) of at most max_sorted_points points.
  std::vector<std::pair<size_t, size_t>> runs;
  for (size_t first = 0; first < num_buckets;) {
    size_t last = first + 1;
    while (last < num_buckets && bucket_begin[last + 1] - bucket_begin[first] <= max_sorted_points) ++last;
    runs.emplace_back(first, last);
    first = last;
  }
  size_t most = 0;
  for (const auto& [first, last] : runs) most = std::max(most, bucket_begin[last] - bucket_begin[first]);
  auto sorted = std::make_unique_for_overwrite<KeyedPoint[]>(most);

  tbb::enumerable_thread_specific<std::vector<KeyedPoint>> scratch;
  Cloud out;
  for (const auto& [first_bucket, last_bucket] : runs) {
    const size_t base = bucket_begin[first_bucket];
    const uint64_t low = static_cast<uint64_t>(first_bucket), high = static_cast<uint64_t>(last_bucket);
    tbb::parallel_for(size_t{0}, num_chunks, [&](size_t c) {
      size_t i = chunk_begin[c];
      size_t* next = &offsets[c * num_buckets];
      source.ForEach(c, [&](const Eigen::Vector3f& p, const Rgb& rgb) {
        const uint64_t key = key_of[i++];
        const uint64_t bucket = key >> shift;
        if (bucket >= low && bucket < high) sorted[next[bucket]++ - base] = {key, p, rgb};
      });
    });
    // Per bucket: sort, then write the voxel means over the bucket's start.
    const size_t num_run = last_bucket - first_bucket;
    std::vector<size_t> voxels_before(num_run + 1, 0);
    tbb::parallel_for(size_t{0}, num_run, [&](size_t r) {
      const size_t first = bucket_begin[first_bucket + r] - base,
                   last = bucket_begin[first_bucket + r + 1] - base;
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
      voxels_before[r + 1] = voxel - first;
    });
    for (size_t r = 0; r < num_run; ++r) voxels_before[r + 1] += voxels_before[r];
    const size_t before = out.positions.size();
    out.positions.resize(before + voxels_before.back());
    out.colors.resize(before + voxels_before.back());
    tbb::parallel_for(size_t{0}, num_run, [&](size_t r) {
      const size_t start = bucket_begin[first_bucket + r] - base;
      for (size_t v = voxels_before[r]; v < voxels_before[r + 1]; ++v) {
        const KeyedPoint& mean = sorted[start + v - voxels_before[r]];
        out.positions[before + v] = mean.p;
        out.colors[before + v] = mean.rgb;
      }
    });
  }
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

// Bresenham's line from (x0, y0) to (x1, y1) in cells, both ends included,
// every cell visited once.
template <typename Visit>
void TraceLine(int x0, int y0, int x1, int y1, Visit visit) {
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
  visit(x1, y1);
}

// A cell of the one lattice all grids share, (floor(x / res), floor(y / res)):
// the live grid and BuildGrid's index the same cells whatever their origins.
using Cell = Eigen::Array2i;

Cell CellOf(const Eigen::Array2d& p_world, double res) {
  const Eigen::Array2d cell = (p_world / res).floor();
  // Cells are int32; a map 50,000 km across comes from a broken pose.
  constexpr double kMaxCell = 1 << 30;
  SIMSLAM_CHECK(cell.allFinite() && cell.abs().maxCoeff() < kMaxCell);
  return cell.cast<int>();
}

int CellsOf(double metres, double res) { return static_cast<int>(std::ceil(metres / res)); }

// When the robot leaves the live grid, it grows by this much beyond what the
// keyframe needs on each side that is too small: a 20 m apartment then takes
// a handful of reallocations, each a copy of a few hundred kB.
constexpr double kLiveGridGrowthM = 2.0;

// Log-odds in hundredths, as integers so that sums are exact: adding and
// removing keyframes' evidence in any order gives the same grid, which is
// what lets the live grid re-integrate moved keyframes and still equal
// BuildGrid. A hit is p = 0.7 and a miss p = 0.4 (OctoMap's sensor model),
// so an obstacle seen by one keyframe stays occupied until three more
// keyframes see through its cell. Sums are not clamped: clamping after each
// update depends on the order of the updates and cannot be undone when a
// keyframe moves, and in a static scene evidence only accumulates (a moved
// keyframe's old evidence is taken out, not outvoted).
constexpr int32_t kHitLogOdds = 85;
constexpr int32_t kMissLogOdds = -40;

// What one keyframe says about the grid: each cell once, occupied (one of
// its obstacle points lies in it) or else free (one of its rays crosses
// it), as runs of equal cells along rows (a few hundred runs where the cells
// would be thousands).
struct Footprint {
  struct Run {
    int32_t x = 0, y = 0;  // first cell
    int32_t length = 0;
    bool occupied = false;
  };
  std::vector<Run> runs;
  Cell first = Cell::Zero(), last = Cell::Zero();  // cells of the camera and every point
  Eigen::Array2d lo = Eigen::Array2d::Zero(), hi = Eigen::Array2d::Zero();  // the same in metres
};

// The rules of DenseMap::BuildGrid (dense_map.h) for one keyframe's points
// under one pose.
Footprint ComputeFootprint(const std::vector<Eigen::Vector3f>& p_camera,
                           const Eigen::Matrix3d& R_world_camera, const Eigen::Vector3d& t_world_camera,
                           double res, double floor_z, const DenseMapOptions& options) {
  Footprint footprint;
  const Eigen::Vector3d& camera = t_world_camera;
  std::vector<Eigen::Vector3d> p_world(p_camera.size());
  footprint.lo = footprint.hi = camera.head<2>().array();
  for (size_t i = 0; i < p_camera.size(); ++i) {
    p_world[i] = R_world_camera * p_camera[i].cast<double>() + t_world_camera;
    footprint.lo = footprint.lo.min(p_world[i].head<2>().array());
    footprint.hi = footprint.hi.max(p_world[i].head<2>().array());
  }
  footprint.first = CellOf(footprint.lo, res);
  footprint.last = CellOf(footprint.hi, res);
  const Cell size = footprint.last - footprint.first + 1;
  // Clamped: a point part way along a ray may round a hair outside the box.
  const auto local_index = [&](const Eigen::Vector3d& p) {
    const Cell local = (CellOf(p.head<2>().array(), res) - footprint.first).max(0).min(size - 1);
    return static_cast<size_t>(local.y()) * size.x() + local.x();
  };

  // Thousands of points share a few hundred end cells, so only distinct
  // rays are traced. Occupied wins within the keyframe, so an obstacle's own
  // ray may as well run into its cell.
  constexpr uint8_t kFree = 1, kOccupied = 2;
  const size_t cells = static_cast<size_t>(size.x()) * size.y();
  std::vector<uint8_t> mark(cells, 0), ray_seen(cells, 0);
  std::vector<std::pair<size_t, size_t>> rays;  // (start, end) local indices
  const size_t camera_index = local_index(camera);
  const double band_lo = floor_z + options.obstacle_min_height;
  const double band_hi = floor_z + options.obstacle_max_height;
  for (const Eigen::Vector3d& p : p_world) {
    if (p.z() >= band_lo && p.z() <= band_hi) mark[local_index(p)] = kOccupied;
    // Only the part of the ray at or below the top of the band says that
    // the space an obstacle would take is empty; above it (towards a
    // ceiling, say) the ray passes over whatever stands there.
    if (camera.z() > band_hi && p.z() > band_hi) continue;
    double t_end = 1.0;
    if (p.z() > band_hi) t_end = (band_hi - camera.z()) / (p.z() - camera.z());
    const size_t end = local_index(camera + t_end * (p - camera));
    if (camera.z() > band_hi) {
      // Seen from above the band: the ray enters it part way.
      const double t_start = (camera.z() - band_hi) / (camera.z() - p.z());
      rays.emplace_back(local_index(camera + t_start * (p - camera)), end);
    } else if (!ray_seen[end]) {
      ray_seen[end] = 1;
      rays.emplace_back(camera_index, end);
    }
  }
  if (camera.z() > band_hi) {
    std::sort(rays.begin(), rays.end());
    rays.erase(std::unique(rays.begin(), rays.end()), rays.end());
  }
  const auto x_of = [&](size_t i) { return static_cast<int>(i % size.x()); };
  const auto y_of = [&](size_t i) { return static_cast<int>(i / size.x()); };
  for (const auto& [start, end] : rays) {
    TraceLine(x_of(start), y_of(start), x_of(end), y_of(end), [&](int x, int y) {
      uint8_t& m = mark[static_cast<size_t>(y) * size.x() + x];
      m = std::max(m, kFree);
    });
  }
  for (int y = 0; y < size.y(); ++y) {
    const uint8_t* row = &mark[static_cast<size_t>(y) * size.x()];
    for (int x = 0; x < size.x();) {
      int end = x + 1;
      while (end < size.x() && row[end] == row[x]) ++end;
      if (row[x] != 0) {
        footprint.runs.push_back(
            {footprint.first.x() + x, footprint.first.y() + y, end - x, row[x] == kOccupied});
      }
      x = end;
    }
  }
  return footprint;
}

// Summed log-odds over a box of cells that only grows.
class LogOddsGrid {
 public:
  // Grows to hold cells [first, last] exactly.
  void Cover(const Cell& first, const Cell& last) { Grow(first, last, 0); }

  // Grows, when cells [first, last] are not all inside, to hold them and
  // `margin` more cells on each side that was too small.
  void Grow(const Cell& first, const Cell& last, int margin) {
    if (!log_odds_.empty() && (first >= first_).all() && (last <= last_).all()) return;
    Cell new_first = first - margin, new_last = last + margin;
    if (!log_odds_.empty()) {
      new_first = (first >= first_).select(first_, new_first);
      new_last = (last <= last_).select(last_, new_last);
    }
    const Cell size = new_last - new_first + 1;
    // Cell indices are int32 along the way; a grid that large would not fit in memory anyway.
    SIMSLAM_CHECK(static_cast<double>(size.x()) * size.y() < std::numeric_limits<int32_t>::max());
    std::vector<int32_t> grown(static_cast<size_t>(size.x()) * size.y(), 0);
    for (int y = first_.y(); !log_odds_.empty() && y <= last_.y(); ++y) {
      std::copy_n(&log_odds_[Index(first_.x(), y)], last_.x() - first_.x() + 1,
                  &grown[static_cast<size_t>(y - new_first.y()) * size.x() + (first_.x() - new_first.x())]);
    }
    log_odds_ = std::move(grown);
    first_ = new_first;
    last_ = new_last;
  }

  // Adds (sign +1) or takes out (-1) a keyframe's evidence; its cells must
  // be covered.
  void Add(const Footprint& footprint, int sign) {
    SIMSLAM_CHECK((footprint.first >= first_).all() && (footprint.last <= last_).all());
    for (const Footprint::Run& run : footprint.runs) {
      const int32_t delta = sign * (run.occupied ? kHitLogOdds : kMissLogOdds);
      int32_t* cell = &log_odds_[Index(run.x, run.y)];
      for (int32_t i = 0; i < run.length; ++i) cell[i] += delta;
    }
  }

  // Occupied above 0, free below, unknown at 0 (never seen, or as much
  // evidence one way as the other); empty before anything was added.
  OccupancyGrid Threshold(double res) const {
    if (log_odds_.empty()) return OccupancyGrid(0, 0, res, Eigen::Vector2d::Zero());
    const Cell size = last_ - first_ + 1;
    OccupancyGrid grid(size.x(), size.y(), res, (first_.cast<double>() * res).matrix());
    for (size_t i = 0; i < log_odds_.size(); ++i) {
      const int32_t l = log_odds_[i];
      grid.cells[i] = l > 0   ? OccupancyGrid::kOccupied
                      : l < 0 ? OccupancyGrid::kFree
                              : OccupancyGrid::kUnknown;
    }
    return grid;
  }

 private:
  size_t Index(int x, int y) const {
    return static_cast<size_t>(y - first_.y()) * (last_.x() - first_.x() + 1) + (x - first_.x());
  }

  Cell first_ = Cell::Zero(), last_ = Cell::Zero();
  std::vector<int32_t> log_odds_;
};

}  // namespace

bool DenseMapOptions::IsValid(std::string* why) const {
  if (!(voxel_size > 0.0 && std::isfinite(voxel_size))) return Fail(why, "voxel_size must be > 0 and finite");
  if (!(min_depth >= 0.0 && std::isfinite(min_depth))) return Fail(why, "min_depth must be >= 0 and finite");
  if (!(max_depth > min_depth && std::isfinite(max_depth))) {
    return Fail(why, "max_depth must be finite and > min_depth");
  }
  if (pixel_stride < 1) return Fail(why, "pixel_stride must be >= 1");
  if (max_build_points < 1) return Fail(why, "max_build_points must be >= 1");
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
    uint64_t generation = 0;            // which AddKeyframe call made it, to tell a re-added keyframe
  };
  // A keyframe with its pose, for the builds.
  struct Posed {
    int id = 0;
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
      posed.push_back({id, &keyframe, pose->second.rotation(), pose->second.translation()});
    }
    return posed;
  }

  // The live grid: the summed evidence of the keyframes as last integrated,
  // and, per keyframe, which points (generation) and pose it was integrated
  // with and what it added. Only the mapping thread touches it; readers
  // take `snapshot` under its mutex.
  struct Live {
    struct Integrated {
      uint64_t generation = 0;
      Eigen::Matrix3d R_world_camera;
      Eigen::Vector3d t_world_camera;
      Footprint footprint;  // to take the keyframe out again without recomputing it
    };
    double floor_z = std::numeric_limits<double>::quiet_NaN();
    LogOddsGrid log_odds;
    std::map<int, Integrated> integrated;
    std::mutex snapshot_mutex;
    std::shared_ptr<const OccupancyGrid> snapshot;
  };

  DenseMapOptions options;
  std::map<int, Keyframe> keyframes;
  uint64_t added = 0;  // AddKeyframe calls
  Live live;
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
  impl_->live.snapshot =
      std::make_shared<const OccupancyGrid>(0, 0, options.grid_resolution, Eigen::Vector2d::Zero());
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
  Cloud cloud =
      VoxelFilter(PointList{p_camera, colors}, bounds, options.voxel_size, options.max_build_points);
  Eigen::AlignedBox3f filtered_bounds;
  for (const Eigen::Vector3f& p : cloud.positions) filtered_bounds.extend(p);
  impl_->keyframes[keyframe_id] = {std::move(cloud.positions), std::move(cloud.colors), filtered_bounds,
                                   ++impl_->added};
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
  Cloud cloud = VoxelFilter(Impl::PosedPoints{posed}, bounds, impl_->options.voxel_size,
                            impl_->options.max_build_points);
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
  std::vector<Footprint> footprints(posed.size());
  tbb::parallel_for(size_t{0}, posed.size(), [&](size_t k) {
    footprints[k] = ComputeFootprint(posed[k].keyframe->p_camera, posed[k].R_world_camera,
                                     posed[k].t_world_camera, res, floor_z, options);
  });
  // The margin is measured from what was observed (cameras and points).
  Eigen::Array2d lo_all = footprints[0].lo, hi_all = footprints[0].hi;
  for (const Footprint& footprint : footprints) {
    lo_all = lo_all.min(footprint.lo);
    hi_all = hi_all.max(footprint.hi);
  }
  const Cell first = CellOf(lo_all - options.grid_margin, res);
  const Cell last = CellOf(hi_all + options.grid_margin, res);
  LogOddsGrid log_odds;
  log_odds.Cover(first, last);
  for (const Footprint& footprint : footprints) log_odds.Add(footprint, +1);
  return log_odds.Threshold(res);
}

int DenseMap::UpdateLiveGrid(const std::map<int, SE3d>& T_world_keyframe, double floor_z) {
  const DenseMapOptions& options = impl_->options;
  const double res = options.grid_resolution;
  SIMSLAM_CHECK(std::isfinite(floor_z));
  Impl::Live& live = impl_->live;
  if (floor_z != live.floor_z) {
    // The band moved: every keyframe's evidence changes.
    live.integrated.clear();
    live.log_odds = LogOddsGrid();
    live.floor_z = floor_z;
  }
  // Keyframes that lost their pose leave the grid; their evidence is exact
  // integers, so removing it leaves what the others alone would give.
  bool modified = false;
  for (auto it = live.integrated.begin(); it != live.integrated.end();) {
    if (T_world_keyframe.count(it->first) && impl_->keyframes.count(it->first)) {
      ++it;
      continue;
    }
    live.log_odds.Add(it->second.footprint, -1);
    it = live.integrated.erase(it);
    modified = true;
  }
  // New keyframes, re-added ones, and those whose pose moved at all (BA and
  // loop closures move them): anything less would not match BuildGrid.
  std::vector<Impl::Posed> changed;
  for (const Impl::Posed& kf : impl_->WithPoses(T_world_keyframe)) {
    const auto it = live.integrated.find(kf.id);
    if (it != live.integrated.end() && it->second.generation == kf.keyframe->generation &&
        it->second.R_world_camera == kf.R_world_camera && it->second.t_world_camera == kf.t_world_camera) {
      continue;
    }
    changed.push_back(kf);
  }
  std::vector<Footprint> footprints(changed.size());
  tbb::parallel_for(size_t{0}, changed.size(), [&](size_t k) {
    footprints[k] = ComputeFootprint(changed[k].keyframe->p_camera, changed[k].R_world_camera,
                                     changed[k].t_world_camera, res, floor_z, options);
  });
  for (size_t k = 0; k < changed.size(); ++k) {
    const auto [it, added] = live.integrated.try_emplace(changed[k].id);
    if (!added) live.log_odds.Add(it->second.footprint, -1);
    live.log_odds.Grow(footprints[k].first, footprints[k].last, CellsOf(kLiveGridGrowthM, res));
    live.log_odds.Add(footprints[k], +1);
    it->second = {changed[k].keyframe->generation, changed[k].R_world_camera, changed[k].t_world_camera,
                  std::move(footprints[k])};
  }
  if (modified || !changed.empty()) {
    auto snapshot = std::make_shared<const OccupancyGrid>(live.log_odds.Threshold(res));
    std::lock_guard lock(live.snapshot_mutex);
    live.snapshot = std::move(snapshot);
  }
  return static_cast<int>(changed.size());
}

std::shared_ptr<const OccupancyGrid> DenseMap::LiveGrid() const {
  std::lock_guard lock(impl_->live.snapshot_mutex);
  return impl_->live.snapshot;
}

}  // namespace simslam
