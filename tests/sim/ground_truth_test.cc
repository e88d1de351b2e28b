// Known answers for the ground-truth builders: the voxel representative is
// the point nearest the voxel centre whatever the insertion order, a frame's
// voxels match a plain sort's on random frames, grids classify band/floor
// points as written down, IoU of known cell sets, and surface samples have
// the requested density on the triangle.
#include "simslam/sim/ground_truth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "simslam/core/camera.h"
#include "simslam/core/rng.h"

namespace simslam {
namespace {

constexpr double kVoxel = 0.1;
constexpr float kPositionTolerance = 1e-6f;

// A 4x1 camera looking along +z at a wall: ranges written by hand.
struct Strip {
  RayTable rays;
  ImageRgb8 rgb{4, 1, 3, 0};
  ImageF32 range{4, 1, 1, 0.f};
  Strip() {
    CameraModel camera;
    camera.width = 4;
    camera.height = 1;
    camera.fx = camera.fy = 100.0;
    camera.cx = 1.5;
    camera.cy = 0.0;
    rays = RayTable::Build(camera);
  }
};

TEST(VoxelCloudTest, KeepsThePointNearestTheVoxelCentreWhateverTheOrder) {
  // Two frames see voxel [0, 0.1)^3 at (0.05, 0.05, 0.02) and (0.05, 0.05, 0.06):
  // the second is 0.01 from the centre (0.05, 0.05, 0.05), the first 0.03.
  Strip strip;
  const auto frame_with_point = [&](uint32_t frame, const Eigen::Vector3d& p_world) {
    // Camera at the origin looking along +z: pixel 1.5 is the optical axis,
    // so put the point on pixel 1's ray by placing the camera accordingly.
    const Eigen::Vector3d ray = strip.rays.at(1, 0).cast<double>();
    const double r = 0.5;
    const SE3d T_world_camera(Eigen::Quaterniond::Identity(), p_world - r * ray);
    ImageF32 range(4, 1, 1, 0.f);
    range.at(1, 0) = static_cast<float>(r);
    ImageRgb8 rgb(4, 1, 3, static_cast<uint8_t>(10 * frame));
    return VoxelizeFrame(frame, range, rgb, strip.rays, T_world_camera, kVoxel);
  };
  const FrameVoxels far = frame_with_point(1, {0.05, 0.05, 0.02});
  const FrameVoxels near = frame_with_point(2, {0.05, 0.05, 0.06});
  ASSERT_EQ(far.size(), 1u);
  ASSERT_EQ(far[0].first, near[0].first);
  VoxelCloud a(kVoxel), b(kVoxel);
  a.Insert(far);
  a.Insert(near);
  b.Insert(near);
  b.Insert(far);
  for (const VoxelCloud* cloud : {&a, &b}) {
    const std::vector<VoxelPoint> points = cloud->SortedPoints();
    ASSERT_EQ(points.size(), 1u);
    EXPECT_EQ(points[0].frame, 2u);
    EXPECT_EQ(points[0].color[0], 20);
    EXPECT_NEAR(points[0].p_world.z(), 0.06f, kPositionTolerance);
    EXPECT_NEAR(points[0].distance2, 0.01 * 0.01, 1e-9);
  }
}

TEST(VoxelCloudTest, MergeShiftsFrameIndicesAndUnitesVoxels) {
  Strip strip;
  strip.range.data = {1.f, 1.f, 1.f, 0.f};  // pixel 3 sees nothing
  const FrameVoxels voxels = VoxelizeFrame(0, strip.range, strip.rgb, strip.rays, SE3d(), kVoxel);
  VoxelCloud first(kVoxel), second(kVoxel), merged(kVoxel);
  first.Insert(voxels);
  second.Insert(VoxelizeFrame(0, strip.range, strip.rgb, strip.rays,
                              SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(5.0, 0.0, 0.0)), kVoxel));
  merged.Merge(first);
  merged.Merge(second, 7);
  EXPECT_EQ(merged.size(), first.size() + second.size());
  const auto points = merged.SortedPoints();
  const auto shifted =
      std::count_if(points.begin(), points.end(), [](const VoxelPoint& p) { return p.frame == 7; });
  EXPECT_EQ(static_cast<size_t>(shifted), second.size());
}

TEST(VoxelCloudTest, PixelsWithoutARangeAddNothing) {
  Strip strip;
  strip.range.data = {0.f, std::nanf(""), -1.f, 0.f};
  EXPECT_TRUE(VoxelizeFrame(0, strip.range, strip.rgb, strip.rays, SE3d(), kVoxel).empty());
}

// The plainest VoxelizeFrame: every pixel's candidate, sorted by key and
// then BetterThan, the first of each key kept. Positions are stored as
// floats before keys and distances are taken from them, as the real one does.
FrameVoxels ReferenceVoxelizeFrame(uint32_t frame, const ImageF32& range, const ImageRgb8& rgb,
                                   const RayTable& rays, const SE3d& T_world_camera, double voxel_size) {
  std::vector<std::pair<size_t, Eigen::Vector3f>> hits;
  for (size_t i = 0; i < range.data.size(); ++i) {
    const float r = range.data[i];
    if (!(r > 0.f) || !std::isfinite(r)) continue;
    const Eigen::Vector3f p_camera = rays.directions[i] * r;
    hits.emplace_back(i, (T_world_camera * p_camera.cast<double>()).cast<float>());
  }
  FrameVoxels voxels;
  for (const auto& [i, p_world] : hits) {
    const Eigen::Vector3d p = p_world.cast<double>();
    const Eigen::Vector3d cell = (p / voxel_size).array().floor();
    VoxelPoint point;
    point.distance2 = (p - (cell.array() + 0.5).matrix() * voxel_size).squaredNorm();
    point.frame = frame;
    point.pixel = static_cast<uint32_t>(i);
    point.p_world = p_world;
    point.color = {rgb.data[3 * i], rgb.data[3 * i + 1], rgb.data[3 * i + 2]};
    voxels.emplace_back(VoxelKey(p, voxel_size), point);
  }
  std::sort(voxels.begin(), voxels.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first < b.first : a.second.BetterThan(b.second);
  });
  voxels.erase(std::unique(voxels.begin(), voxels.end(),
                           [](const auto& a, const auto& b) { return a.first == b.first; }),
               voxels.end());
  return voxels;
}

TEST(VoxelizeFrameTest, KeepsTheSameWinnersAsAPlainSortOnRandomFrames) {
  constexpr int kWidth = 37, kHeight = 23;
  Rng rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    // Rays in a cone around +z; some pixels repeat another's ray so that two
    // candidates tie exactly and the lower pixel must win, next to it or not.
    RayTable rays;
    rays.width = kWidth;
    rays.height = kHeight;
    for (int i = 0; i < kWidth * kHeight; ++i) {
      const bool repeat = i > 0 && rng.Bernoulli(0.1);
      const Eigen::Vector3f d = repeat ? rays.directions[static_cast<size_t>(rng.UniformInt(0, i - 1))]
                                       : Eigen::Vector3f(static_cast<float>(rng.Uniform(-0.6, 0.6)),
                                                         static_cast<float>(rng.Uniform(-0.4, 0.4)), 1.f)
                                             .normalized();
      rays.directions.push_back(d);
      rays.z_over_range.push_back(d.z());
    }
    ImageF32 range(kWidth, kHeight, 1);
    ImageRgb8 rgb(kWidth, kHeight, 3);
    for (size_t i = 0; i < range.data.size(); ++i) {
      const double u = rng.Uniform();
      // A few range levels, so many pixels share voxels; and pixels without a hit.
      range.data[i] = u < 0.05   ? 0.f
                      : u < 0.07 ? std::nanf("")
                      : u < 0.08 ? INFINITY
                      : u < 0.09 ? -1.f
                                 : static_cast<float>(0.5 + 0.25 * rng.UniformInt(0, 8));
    }
    for (uint8_t& c : rgb.data) c = static_cast<uint8_t>(rng.UniformInt(0, 255));
    const SE3d T_world_camera(
        Eigen::Quaterniond(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1)),
        Eigen::Vector3d(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-1, 2)));
    const double voxel = trial % 2 ? 0.01 : rng.Uniform(0.02, 0.5);
    const auto frame = static_cast<uint32_t>(trial);
    const FrameVoxels expected = ReferenceVoxelizeFrame(frame, range, rgb, rays, T_world_camera, voxel);
    const FrameVoxels actual = VoxelizeFrame(frame, range, rgb, rays, T_world_camera, voxel);
    ASSERT_EQ(actual.size(), expected.size()) << "trial " << trial;
    for (size_t k = 0; k < expected.size(); ++k) {
      const VoxelPoint& a = actual[k].second;
      const VoxelPoint& e = expected[k].second;
      ASSERT_EQ(actual[k].first, expected[k].first) << "trial " << trial << ", voxel " << k;
      ASSERT_EQ(a.pixel, e.pixel) << "trial " << trial << ", voxel " << k;
      ASSERT_EQ(a.distance2, e.distance2);
      ASSERT_EQ(a.frame, e.frame);
      ASSERT_EQ(a.p_world, e.p_world);
      ASSERT_EQ(a.color, e.color);
    }
  }
}

TEST(OccupancyGridTest, BandPointsOccupyFloorPointsFreeTheRestIsUnknown) {
  Box3 bounds;
  bounds.Extend({0.f, 0.f, 0.f});
  bounds.Extend({1.f, 1.f, 2.f});
  GridOptions options;
  options.resolution = 0.1;
  options.floor_z = 0.0;
  const std::vector<Eigen::Vector3f> points = {
      {0.55f, 0.55f, 0.0f},   // floor: free
      {0.25f, 0.25f, 0.01f},  // floor ...
      {0.25f, 0.25f, 1.0f},   // ... and a band point above it: occupied wins
      {0.75f, 0.25f, 2.2f},   // above the band (a lamp, the ceiling): nothing
      {0.75f, 0.75f, 0.06f},  // between floor tolerance and band: nothing
  };
  const OccupancyGrid grid = BuildOccupancyGrid(points, bounds, options);
  // Origin one cell below the bounds' snapped minimum.
  EXPECT_NEAR(grid.origin.x(), -0.1, 1e-12);
  EXPECT_NEAR(grid.origin.y(), -0.1, 1e-12);
  const auto cell = [&](double x, double y) {
    int cx = 0, cy = 0;
    EXPECT_TRUE(grid.WorldToCell({x, y}, &cx, &cy));
    return grid.at(cx, cy);
  };
  EXPECT_EQ(cell(0.55, 0.55), OccupancyGrid::kFree);
  EXPECT_EQ(cell(0.25, 0.25), OccupancyGrid::kOccupied);
  EXPECT_EQ(cell(0.75, 0.25), OccupancyGrid::kUnknown);
  EXPECT_EQ(cell(0.75, 0.75), OccupancyGrid::kUnknown);
  const auto occupied = std::count(grid.cells.begin(), grid.cells.end(), OccupancyGrid::kOccupied);
  const auto free = std::count(grid.cells.begin(), grid.cells.end(), OccupancyGrid::kFree);
  EXPECT_EQ(occupied, 1);
  EXPECT_EQ(free, 1);
}

TEST(CellIoUTest, KnownSets) {
  const std::vector<Eigen::Vector3f> a = {{0.1f, 0.1f, 0.f}, {1.1f, 0.1f, 0.f}, {2.1f, 0.1f, 5.f}};
  const std::vector<Eigen::Vector3f> b = {{1.9f, 0.9f, 1.f}, {3.5f, 0.5f, 0.f}};
  const auto cells_a = ObservedCells(a, 1.0);
  const auto cells_b = ObservedCells(b, 1.0);
  EXPECT_EQ(cells_a.size(), 3u);
  // Shared: cell (1, 0); union: (0,0), (1,0), (2,0), (3,0).
  EXPECT_DOUBLE_EQ(CellIoU(cells_a, cells_b), 1.0 / 4.0);
  EXPECT_DOUBLE_EQ(CellIoU(cells_a, cells_a), 1.0);
  EXPECT_DOUBLE_EQ(CellIoU({}, {}), 0.0);
}

TEST(SampleSurfaceTest, DensityColourAndNormalOfOneSquareMetre) {
  Scene scene;
  scene.materials.push_back(Material{});
  scene.materials[0].base_color = {1.f, 0.f, 0.f};
  Mesh mesh;
  mesh.positions = {{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {1.f, 1.f, 0.f}, {0.f, 1.f, 0.f}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  scene.meshes.push_back(mesh);
  constexpr double kDensity = 10000.0;
  const PlyData samples = SampleSurface(scene, kDensity, 3);
  // Two triangles of 0.5 m^2 each: 5000 samples each, exactly (no fraction).
  EXPECT_EQ(samples.positions.size(), 10000u);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < samples.positions.size(); ++i) {
    const Eigen::Vector3f& p = samples.positions[i];
    EXPECT_GE(p.x(), 0.f);
    EXPECT_LE(p.x(), 1.f);
    EXPECT_EQ(p.z(), 0.f);
    mean += p.cast<double>();
    EXPECT_EQ(samples.colors[i], (std::array<uint8_t, 3>{255, 0, 0}));
    EXPECT_EQ(samples.normals[i], Eigen::Vector3f(0.f, 0.f, 1.f));
  }
  mean /= static_cast<double>(samples.positions.size());
  // Uniform over the square: the mean is its centre within ~4 sigma (sigma = 0.29 / 100).
  EXPECT_NEAR(mean.x(), 0.5, 0.012);
  EXPECT_NEAR(mean.y(), 0.5, 0.012);
  // Same seed, same samples.
  EXPECT_EQ(SampleSurface(scene, kDensity, 3).positions, samples.positions);
}

}  // namespace
}  // namespace simslam
