// Ground-truth cloud, grid, surface samples and observed-area IoU (see
// ground_truth.h).
#include "simslam/sim/ground_truth.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <tuple>
#include <utility>

#include "simslam/core/error.h"
#include "simslam/core/rng.h"

namespace simslam {
namespace {

constexpr int kKeyBits = 21;
constexpr int64_t kKeyOffset = int64_t{1} << (kKeyBits - 1);
constexpr int64_t kKeyMask = (int64_t{1} << kKeyBits) - 1;
// The normal ray may end a little beyond the point: its position went through float.
constexpr double kNormalRaySlack = 0.05;
constexpr int64_t kCellOffset = int64_t{1} << 31;

bool Representable(int64_t index) { return index >= -kKeyOffset && index < kKeyOffset; }

double SrgbToLinear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

uint8_t LinearToSrgbByte(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(255.0 * s));
}

// Colour of mesh m at barycentric (b0, b1, b2) of triangle `tri`.
std::array<uint8_t, 3> SurfaceColor(const Scene& scene, const Mesh& mesh, const Eigen::Vector3i& tri,
                                    const Eigen::Vector3d& bary) {
  std::array<uint8_t, 3> out{};
  if (!mesh.colors.empty()) {
    for (int c = 0; c < 3; ++c) {
      const double v = bary[0] * mesh.colors[tri[0]][c] + bary[1] * mesh.colors[tri[1]][c] +
                       bary[2] * mesh.colors[tri[2]][c];
      out[c] = static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
    return out;
  }
  const Material& material = scene.materials[mesh.material];
  Eigen::Vector3d linear = material.base_color.cast<double>();
  if (material.texture >= 0 && !mesh.uvs.empty()) {
    const ImageRgb8& image = scene.textures[material.texture].image;
    const Eigen::Vector2f uv = static_cast<float>(bary[0]) * mesh.uvs[tri[0]] +
                               static_cast<float>(bary[1]) * mesh.uvs[tri[1]] +
                               static_cast<float>(bary[2]) * mesh.uvs[tri[2]];
    // Repeat wrapping; v = 0 is the bottom row.
    const double u = uv.x() - std::floor(uv.x());
    const double v = uv.y() - std::floor(uv.y());
    const int x = std::min(image.width - 1, static_cast<int>(u * image.width));
    const int y = std::min(image.height - 1, static_cast<int>((1.0 - v) * image.height));
    for (int c = 0; c < 3; ++c) linear[c] *= SrgbToLinear(image.at(x, y, c) / 255.0);
  }
  for (int c = 0; c < 3; ++c) out[c] = LinearToSrgbByte(linear[c]);
  return out;
}

}  // namespace

bool VoxelPoint::BetterThan(const VoxelPoint& other) const {
  return std::tie(distance2, frame, pixel) < std::tie(other.distance2, other.frame, other.pixel);
}

namespace {

// Integer voxel coordinates: the one place they are computed, so keys and
// centre distances always agree.
Eigen::Vector3d VoxelCell(const Eigen::Vector3d& p, double voxel_size) {
  return Eigen::Vector3d(std::floor(p.x() / voxel_size), std::floor(p.y() / voxel_size),
                         std::floor(p.z() / voxel_size));
}

uint64_t PackCell(const Eigen::Vector3d& cell) {
  uint64_t key = 0;
  for (int axis = 0; axis < 3; ++axis) {
    key =
        (key << kKeyBits) | static_cast<uint64_t>((static_cast<int64_t>(cell[axis]) + kKeyOffset) & kKeyMask);
  }
  return key;
}

// Axis `axis` (0 = x, the most significant) of a packed key.
uint64_t KeyField(uint64_t key, int axis) { return (key >> ((2 - axis) * kKeyBits)) & kKeyMask; }

// Keys of one frame renumbered from its smallest cell on each axis and packed
// with just the bits the frame spans: a few radix passes sort them instead
// of six. Packing x, y, z in that order keeps the order of the full keys.
class CompactKeys {
 public:
  CompactKeys() { lo_.fill(kKeyMask); }
  void Extend(uint64_t key) {
    for (int axis = 0; axis < 3; ++axis) {
      lo_[axis] = std::min(lo_[axis], KeyField(key, axis));
      hi_[axis] = std::max(hi_[axis], KeyField(key, axis));
    }
  }
  // Call after the last Extend.
  void Freeze() {
    for (int axis = 0; axis < 3; ++axis) bits_[axis] = std::bit_width(hi_[axis] - lo_[axis]);
  }
  int bits() const { return bits_[0] + bits_[1] + bits_[2]; }
  uint64_t Compact(uint64_t key) const {
    uint64_t compact = 0;
    for (int axis = 0; axis < 3; ++axis) {
      compact = (compact << bits_[axis]) | (KeyField(key, axis) - lo_[axis]);
    }
    return compact;
  }
  uint64_t Full(uint64_t compact) const {
    uint64_t key = 0;
    int shift = bits();
    for (int axis = 0; axis < 3; ++axis) {
      shift -= bits_[axis];
      const uint64_t field = (compact >> shift) & ((uint64_t{1} << bits_[axis]) - 1);
      key = (key << kKeyBits) | (field + lo_[axis]);
    }
    return key;
  }

 private:
  std::array<uint64_t, 3> lo_{}, hi_{};
  std::array<int, 3> bits_{};
};

// A pixel that hit something, as its voxel's representative would hold it.
struct PixelSample {
  double distance2;
  Eigen::Vector3f p_world;
  uint32_t pixel;
};

// What the sort moves: 16 bytes a record instead of a 40-byte (key, VoxelPoint).
struct SortRecord {
  uint64_t key;
  uint32_t sample;
};

constexpr int kRadixBits = 11;  // 2048 buckets: a pass's counts stay in L1
constexpr size_t kRadixBuckets = size_t{1} << kRadixBits;
constexpr uint64_t kRadixMask = kRadixBuckets - 1;

// LSD radix sort on the low `key_bits` bits of the keys.
void RadixSortByKey(int key_bits, std::vector<SortRecord>* records) {
  const int passes = (key_bits + kRadixBits - 1) / kRadixBits;
  std::vector<std::array<uint32_t, kRadixBuckets>> counts(static_cast<size_t>(passes));
  for (auto& c : counts) c.fill(0);
  for (const SortRecord& r : *records) {
    for (int pass = 0; pass < passes; ++pass) ++counts[pass][(r.key >> (pass * kRadixBits)) & kRadixMask];
  }
  std::vector<SortRecord> scratch(records->size());
  for (int pass = 0; pass < passes; ++pass) {
    std::array<uint32_t, kRadixBuckets>& offsets = counts[pass];
    // A digit every record shares moves nothing.
    if (std::find(offsets.begin(), offsets.end(), records->size()) != offsets.end()) continue;
    uint32_t sum = 0;
    for (uint32_t& offset : offsets) sum += std::exchange(offset, sum);
    const int shift = pass * kRadixBits;
    for (const SortRecord& r : *records) scratch[offsets[(r.key >> shift) & kRadixMask]++] = r;
    records->swap(scratch);
  }
}

}  // namespace

uint64_t VoxelKey(const Eigen::Vector3d& p, double voxel_size) { return PackCell(VoxelCell(p, voxel_size)); }

FrameVoxels VoxelizeFrame(uint32_t frame_index, const ImageF32& range, const ImageRgb8& rgb,
                          const RayTable& rays, const SE3d& T_world_camera, double voxel_size) {
  SIMSLAM_CHECK(range.width == rays.width && range.height == rays.height && range.channels == 1);
  SIMSLAM_CHECK(rgb.width == rays.width && rgb.height == rays.height && rgb.channels == 3);
  // Neighbouring pixels mostly share voxels: a pixel whose left or upper
  // neighbour's record has its key merges into that record at once (the
  // better sample stays; on a tie the earlier pixel), so the sort moves a
  // fraction of the pixels. Sample k is record k's best until the sort.
  constexpr uint32_t kNone = UINT32_MAX;
  const auto width = static_cast<size_t>(range.width);
  std::vector<uint32_t> above(width, kNone);              // per column: the record its last pixel went to
  std::vector<std::pair<uint32_t, Eigen::Vector3f>> row;  // one row's hits: pixel, float position
  row.reserve(width);
  std::vector<PixelSample> samples;
  std::vector<SortRecord> records;
  samples.reserve(range.data.size());  // address space only: pages are touched as records come
  records.reserve(range.data.size());
  CompactKeys compact;
  for (size_t row_start = 0; row_start < range.data.size(); row_start += width) {
    row.clear();
    for (size_t i = row_start; i < row_start + width; ++i) {
      const float r = range.data[i];
      if (!(r > 0.f) || !std::isfinite(r)) continue;
      const Eigen::Vector3f p_camera = rays.directions[i] * r;
      row.emplace_back(static_cast<uint32_t>(i), (T_world_camera * p_camera.cast<double>()).cast<float>());
    }
    // Cells and distances come from the stored float positions, in a pass of
    // their own, so they are those of the float points the cloud writes (a
    // fused loop was seen to use the unrounded double position for some axes
    // under GCC 12 -O3, and then picked other winners).
    uint32_t left = kNone;
    for (const auto& [pixel, p_world] : row) {
      const Eigen::Vector3d p = p_world.cast<double>();
      const Eigen::Vector3d cell = VoxelCell(p, voxel_size);
      if (!Representable(static_cast<int64_t>(cell.x())) || !Representable(static_cast<int64_t>(cell.y())) ||
          !Representable(static_cast<int64_t>(cell.z()))) {
        continue;  // beyond +-10 km at 1 cm voxels: no indoor scene reaches it
      }
      const uint64_t key = PackCell(cell);
      const PixelSample sample{(p - (cell.array() + 0.5).matrix() * voxel_size).squaredNorm(), p_world,
                               pixel};
      uint32_t& up = above[pixel - row_start];
      uint32_t target = kNone;
      if (left != kNone && records[left].key == key) {
        target = left;
      } else if (up != kNone && records[up].key == key) {
        target = up;
      }
      if (target == kNone) {
        target = static_cast<uint32_t>(records.size());
        compact.Extend(key);
        records.push_back({key, target});
        samples.push_back(sample);
      } else if (sample.distance2 < samples[target].distance2) {
        samples[target] = sample;
      }
      left = up = target;
    }
  }
  if (records.empty()) return {};
  compact.Freeze();
  for (SortRecord& r : records) r.key = compact.Compact(r.key);
  RadixSortByKey(compact.bits(), &records);

  // Each run of one key keeps its best sample; one frame saw them all, so
  // BetterThan reduces to (distance2, pixel).
  size_t distinct = 0;
  for (size_t k = 0; k < records.size(); ++k) distinct += k == 0 || records[k].key != records[k - 1].key;
  FrameVoxels voxels;
  voxels.reserve(distinct);
  for (size_t begin = 0, end = 0; begin < records.size(); begin = end) {
    const PixelSample* best = &samples[records[begin].sample];
    for (end = begin + 1; end < records.size() && records[end].key == records[begin].key; ++end) {
      const PixelSample& candidate = samples[records[end].sample];
      if (std::tie(candidate.distance2, candidate.pixel) < std::tie(best->distance2, best->pixel)) {
        best = &candidate;
      }
    }
    VoxelPoint point;
    point.distance2 = best->distance2;
    point.frame = frame_index;
    point.pixel = best->pixel;
    point.p_world = best->p_world;
    const size_t i = best->pixel;
    point.color = {rgb.data[3 * i], rgb.data[3 * i + 1], rgb.data[3 * i + 2]};
    voxels.emplace_back(compact.Full(records[begin].key), point);
  }
  return voxels;
}

void VoxelCloud::Keep(uint64_t key, const VoxelPoint& point) {
  const auto [it, inserted] = voxels_.try_emplace(key, point);
  if (!inserted && point.BetterThan(it->second)) it->second = point;
}

void VoxelCloud::Insert(const FrameVoxels& voxels) {
  for (const auto& [key, point] : voxels) Keep(key, point);
}

void VoxelCloud::Merge(const VoxelCloud& other, uint32_t frame_offset) {
  SIMSLAM_CHECK(other.voxel_size_ == voxel_size_);
  for (const auto& [key, point] : other.voxels_) {
    VoxelPoint shifted = point;
    shifted.frame += frame_offset;
    Keep(key, shifted);
  }
}

std::vector<VoxelPoint> VoxelCloud::SortedPoints() const {
  std::vector<std::pair<uint64_t, const VoxelPoint*>> order;
  order.reserve(voxels_.size());
  for (const auto& [key, point] : voxels_) order.emplace_back(key, &point);
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<VoxelPoint> points;
  points.reserve(order.size());
  for (const auto& entry : order) points.push_back(*entry.second);
  return points;
}

PlyData CloudWithNormals(const std::vector<VoxelPoint>& points, const std::vector<SE3d>& T_world_camera,
                         const CollisionChecker& checker) {
  PlyData ply;
  ply.positions.resize(points.size());
  ply.colors.resize(points.size());
  ply.normals.resize(points.size());
  tbb::parallel_for(size_t{0}, points.size(), [&](size_t i) {
    const VoxelPoint& point = points[i];
    SIMSLAM_CHECK(point.frame < T_world_camera.size());
    const Eigen::Vector3d origin = T_world_camera[point.frame].translation();
    const Eigen::Vector3d ray = point.p_world.cast<double>() - origin;
    const double distance = ray.norm();
    const Eigen::Vector3d direction = ray / distance;
    Eigen::Vector3d normal = -direction;
    if (const std::optional<RayHit> hit = checker.CastRay(origin, direction, distance + kNormalRaySlack)) {
      normal = hit->normal.dot(direction) > 0.0 ? -hit->normal : hit->normal;
    }
    ply.positions[i] = point.p_world;
    ply.colors[i] = point.color;
    ply.normals[i] = normal.normalized().cast<float>();
  });
  return ply;
}

OccupancyGrid BuildOccupancyGrid(const std::vector<Eigen::Vector3f>& points_world, const Box3& scene_bounds,
                                 const GridOptions& options) {
  const double res = options.resolution;
  Eigen::Vector2d lo(0.0, 0.0), hi(res, res);
  if (!scene_bounds.Empty()) {
    lo = scene_bounds.min.head<2>().cast<double>();
    hi = scene_bounds.max.head<2>().cast<double>();
  }
  // One cell of margin so outer walls are never on the border.
  const Eigen::Vector2d origin = (lo / res).array().floor() * res - res;
  const int width = static_cast<int>(std::ceil((hi.x() - origin.x()) / res)) + 1;
  const int height = static_cast<int>(std::ceil((hi.y() - origin.y()) / res)) + 1;
  OccupancyGrid grid(width, height, res, origin);
  std::vector<uint8_t> occupied(grid.cells.size(), 0), floor(grid.cells.size(), 0);
  for (const Eigen::Vector3f& p : points_world) {
    int cx = 0, cy = 0;
    if (!grid.WorldToCell(p.head<2>().cast<double>(), &cx, &cy)) continue;
    const size_t index = static_cast<size_t>(cy) * width + cx;
    const double above = p.z() - options.floor_z;
    if (above >= options.height_min && above <= options.height_max) occupied[index] = 1;
    if (std::abs(above) <= options.floor_tolerance) floor[index] = 1;
  }
  for (size_t i = 0; i < grid.cells.size(); ++i) {
    grid.cells[i] =
        occupied[i] ? OccupancyGrid::kOccupied : (floor[i] ? OccupancyGrid::kFree : OccupancyGrid::kUnknown);
  }
  return grid;
}

PlyData SampleSurface(const Scene& scene, double samples_per_m2, uint64_t seed) {
  PlyData ply;
  const Rng root(seed);
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    const Rng mesh_rng = root.Fork(m);
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Eigen::Vector3i& tri = mesh.triangles[t];
      const Eigen::Vector3d a = mesh.positions[tri[0]].cast<double>();
      const Eigen::Vector3d b = mesh.positions[tri[1]].cast<double>();
      const Eigen::Vector3d c = mesh.positions[tri[2]].cast<double>();
      const Eigen::Vector3d cross = (b - a).cross(c - a);
      const double area = 0.5 * cross.norm();
      if (!(area > 0.0)) continue;
      const Eigen::Vector3f normal = cross.normalized().cast<float>();
      Rng rng = mesh_rng.Fork(t);
      const double expected = area * samples_per_m2;
      const auto count = static_cast<int64_t>(std::floor(expected)) +
                         (rng.Bernoulli(expected - std::floor(expected)) ? 1 : 0);
      for (int64_t k = 0; k < count; ++k) {
        double u = rng.Uniform(), v = rng.Uniform();
        if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;  // fold the square onto the triangle: uniform in area
        const Eigen::Vector3d bary(1.0 - u - v, u, v);
        ply.positions.push_back((bary[0] * a + bary[1] * b + bary[2] * c).cast<float>());
        ply.colors.push_back(SurfaceColor(scene, mesh, tri, bary));
        ply.normals.push_back(normal);
      }
    }
  }
  return ply;
}

std::vector<uint64_t> ObservedCells(const std::vector<Eigen::Vector3f>& points_world, double resolution) {
  std::vector<uint64_t> cells;
  cells.reserve(points_world.size());
  for (const Eigen::Vector3f& p : points_world) {
    const auto x = static_cast<int64_t>(std::floor(p.x() / resolution)) + kCellOffset;
    const auto y = static_cast<int64_t>(std::floor(p.y() / resolution)) + kCellOffset;
    const uint64_t cell = (static_cast<uint64_t>(x) << 32) | static_cast<uint64_t>(y & 0xffffffff);
    // Neighbouring points mostly share a cell: dropping repeats early keeps the sort short.
    if (cells.empty() || cells.back() != cell) cells.push_back(cell);
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  return cells;
}

double CellIoU(const std::vector<uint64_t>& a, const std::vector<uint64_t>& b) {
  size_t common = 0;
  for (size_t i = 0, j = 0; i < a.size() && j < b.size();) {
    if (a[i] == b[j]) {
      ++common, ++i, ++j;
    } else if (a[i] < b[j]) {
      ++i;
    } else {
      ++j;
    }
  }
  const size_t united = a.size() + b.size() - common;
  return united == 0 ? 0.0 : static_cast<double>(common) / static_cast<double>(united);
}

}  // namespace simslam
