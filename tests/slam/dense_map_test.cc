// Dense map: points of a wall seen from known poses land on the wall with
// their colours, views merge per voxel, the map follows pose updates, the
// occupancy grid of a camera facing a wall, determinism and option checks.
#include "simslam/slam/dense_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

#include "simslam/core/error.h"
#include "test_support.h"

namespace simslam {
namespace {

using ::testing::StartsWith;

// Float positions at a few metres carry ~1e-6 m of rounding.
constexpr double kPlaneTolerance = 1e-4;  // m
constexpr double kPixelTolerance = 1e-3;  // px, projecting a stored point back
// The test camera's pixels are 4 cm apart on a wall at 2 m: a 1 mm voxel
// holds one pixel, so the filters keep every point as it is.
constexpr double kOnePixelVoxel = 0.001;

CameraModel TestCamera() {
  CameraModel camera;
  camera.width = 64;
  camera.height = 48;
  camera.fx = camera.fy = 50.0;
  camera.cx = 31.5;
  camera.cy = 23.5;
  return camera;
}

// World z up; the camera at `position` looks along world +x, or turned left
// by `yaw` about world z.
SE3d CameraLookingAlongX(const Eigen::Vector3d& position, double yaw = 0.0) {
  const Eigen::Matrix3d R_world_yawed = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return SE3d(R_world_yawed * R_world_cvcamera_looking_x(), position);
}

ImageF32 ConstantDepth(const CameraModel& camera, float depth_z) {
  return ImageF32(camera.width, camera.height, 1, depth_z);
}

// A colour that names its pixel, so a stored point can be traced back.
std::array<uint8_t, 3> PixelColor(int x, int y) {
  return {static_cast<uint8_t>(4 * x), static_cast<uint8_t>(5 * y), 200};
}

ImageRgb8 PixelColors(const CameraModel& camera) {
  ImageRgb8 rgb(camera.width, camera.height, 3);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      for (int c = 0; c < 3; ++c) rgb.at(x, y, c) = PixelColor(x, y)[c];
    }
  }
  return rgb;
}

DenseMapOptions EveryPixel() {
  DenseMapOptions options;
  options.voxel_size = kOnePixelVoxel;
  options.pixel_stride = 1;
  // The tests below place single pixels at chosen depths; the silhouette
  // filter has its own test.
  options.max_edge_step = 1e9;
  return options;
}

TEST(DenseMapTest, WallSeenFromAKnownPoseLiesOnItsPlaneWithItsColours) {
  const CameraModel camera = TestCamera();
  DenseMap map(EveryPixel());
  map.AddKeyframe(0, ConstantDepth(camera, 2.0f), PixelColors(camera), camera);
  EXPECT_EQ(map.keyframe_count(), 1u);
  // Camera 1 m up at the origin, facing the wall x = 2.
  const SE3d T_world_camera = CameraLookingAlongX(Eigen::Vector3d(0.0, 0.0, 1.0));
  const PlyData cloud = map.BuildCloud({{0, T_world_camera}});
  ASSERT_EQ(cloud.positions.size(), static_cast<size_t>(camera.width * camera.height));
  ASSERT_EQ(cloud.colors.size(), cloud.positions.size());
  EXPECT_TRUE(cloud.normals.empty());
  Eigen::Vector3f lo = cloud.positions[0], hi = lo;
  for (size_t i = 0; i < cloud.positions.size(); ++i) {
    const Eigen::Vector3f& p_world = cloud.positions[i];
    EXPECT_NEAR(p_world.x(), 2.0, kPlaneTolerance);
    lo = lo.cwiseMin(p_world);
    hi = hi.cwiseMax(p_world);
    const auto pixel = camera.Project(T_world_camera.Inverse() * p_world.cast<double>());
    ASSERT_TRUE(pixel.has_value());
    const int x = static_cast<int>(std::lround(pixel->x())), y = static_cast<int>(std::lround(pixel->y()));
    EXPECT_NEAR(pixel->x(), x, kPixelTolerance);
    EXPECT_NEAR(pixel->y(), y, kPixelTolerance);
    EXPECT_EQ(cloud.colors[i], PixelColor(x, y)) << "pixel " << x << ", " << y;
  }
  // Outermost pixel centres: 31.5 px / 50 px * 2 m across, 23.5 / 50 * 2 up and down.
  EXPECT_NEAR(lo.y(), -1.26, kPlaneTolerance);
  EXPECT_NEAR(hi.y(), 1.26, kPlaneTolerance);
  EXPECT_NEAR(lo.z(), 1.0 - 0.94, kPlaneTolerance);
  EXPECT_NEAR(hi.z(), 1.0 + 0.94, kPlaneTolerance);
}

TEST(DenseMapTest, DistortedCamerasKeepDepthAndPixel) {
  CameraModel radtan = TestCamera();
  radtan.distortion = DistortionModel::kRadTan;
  radtan.coeffs = {-0.28, 0.07, 1e-4, -2e-4, 0.0};
  CameraModel fisheye = TestCamera();
  fisheye.distortion = DistortionModel::kEquidistant;
  fisheye.coeffs = {0.1, -0.02, 0.005, -0.001};
  for (const CameraModel& camera : {radtan, fisheye}) {
    SCOPED_TRACE(DistortionModelName(camera.distortion));
    DenseMap map(EveryPixel());
    map.AddKeyframe(0, ConstantDepth(camera, 2.0f), PixelColors(camera), camera);
    const PlyData cloud = map.BuildCloud({{0, SE3d()}});
    ASSERT_EQ(cloud.positions.size(), static_cast<size_t>(camera.width * camera.height));
    for (size_t i = 0; i < cloud.positions.size(); ++i) {
      // depth is z, not range: the fisheye's unit rays are rescaled.
      EXPECT_NEAR(cloud.positions[i].z(), 2.0, kPlaneTolerance);
      const auto pixel = camera.Project(cloud.positions[i].cast<double>());
      ASSERT_TRUE(pixel.has_value());
      const int x = static_cast<int>(std::lround(pixel->x())), y = static_cast<int>(std::lround(pixel->y()));
      EXPECT_NEAR(pixel->x(), x, kPixelTolerance);
      EXPECT_NEAR(pixel->y(), y, kPixelTolerance);
      EXPECT_EQ(cloud.colors[i], PixelColor(x, y));
    }
  }
}

TEST(DenseMapTest, PixelStrideAndDepthRangeSelectPixels) {
  const CameraModel camera = TestCamera();
  DenseMapOptions options = EveryPixel();
  options.pixel_stride = 2;
  ImageF32 depth = ConstantDepth(camera, 2.0f);
  // On the stride grid: no measurement, too close, too far, NaN, infinity.
  depth.at(0, 0) = 0.0f;
  depth.at(2, 0) = 0.05f;
  depth.at(4, 0) = 4.5f;
  depth.at(6, 0) = NAN;
  depth.at(8, 0) = INFINITY;
  // Off the stride grid, so never read.
  depth.at(1, 1) = 0.0f;
  // The range is inclusive.
  depth.at(10, 0) = static_cast<float>(options.min_depth);
  depth.at(12, 0) = static_cast<float>(options.max_depth);
  DenseMap map(options);
  map.AddKeyframe(0, depth, PixelColors(camera), camera);
  const PlyData cloud = map.BuildCloud({{0, SE3d()}});
  EXPECT_EQ(cloud.positions.size(), static_cast<size_t>(32 * 24 - 5));
  for (size_t i = 0; i < cloud.positions.size(); ++i) {
    const auto pixel = camera.Project(cloud.positions[i].cast<double>());
    ASSERT_TRUE(pixel.has_value());
    EXPECT_EQ(std::lround(pixel->x()) % 2, 0);
    EXPECT_EQ(std::lround(pixel->y()) % 2, 0);
  }
  // 0 stays "no measurement" when the range starts at 0.
  options.min_depth = 0.0;
  DenseMap from_zero(options);
  from_zero.AddKeyframe(0, depth, PixelColors(camera), camera);
  EXPECT_EQ(from_zero.BuildCloud({{0, SE3d()}}).positions.size(), static_cast<size_t>(32 * 24 - 4));
}

TEST(DenseMapTest, SilhouettePixelsStayOutOfTheMap) {
  // A box face at 1 m in front of a wall at 2 m: the pixels on either side
  // of the step are dropped, the rest of both surfaces stays.
  const CameraModel camera = TestCamera();
  DenseMapOptions options = EveryPixel();
  options.max_edge_step = DenseMapOptions().max_edge_step;
  ImageF32 depth = ConstantDepth(camera, 2.0f);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < 20; ++x) depth.at(x, y) = 1.0f;
  }
  DenseMap map(options);
  map.AddKeyframe(0, depth, PixelColors(camera), camera);
  const PlyData cloud = map.BuildCloud({{0, SE3d()}});
  EXPECT_EQ(cloud.positions.size(), static_cast<size_t>(camera.width - 2) * camera.height);
  for (const Eigen::Vector3f& p : cloud.positions) {
    const double u = camera.Project(p.cast<double>())->x();
    EXPECT_TRUE(std::lround(u) < 19 || std::lround(u) > 20) << u;
  }
}

TEST(DenseMapTest, PointsInOneVoxelBecomeTheirMean) {
  const CameraModel camera = TestCamera();
  DenseMapOptions options = EveryPixel();
  options.voxel_size = 1.0;
  ImageF32 depth = ConstantDepth(camera, 0.0f);
  ImageRgb8 rgb(camera.width, camera.height, 3);
  // Four pixels whose points all fall in voxel (0, 0, 2) of the camera frame,
  // which is the world frame here.
  const int xs[] = {40, 41, 40, 41}, ys[] = {30, 30, 31, 31};
  const float depths[] = {2.2f, 2.4f, 2.6f, 2.8f};
  const uint8_t reds[] = {10, 20, 30, 40}, greens[] = {0, 0, 0, 1}, blues[] = {100, 100, 100, 101};
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4; ++i) {
    depth.at(xs[i], ys[i]) = depths[i];
    rgb.at(xs[i], ys[i], 0) = reds[i];
    rgb.at(xs[i], ys[i], 1) = greens[i];
    rgb.at(xs[i], ys[i], 2) = blues[i];
    sum += static_cast<double>(depths[i]) * camera.Unproject(Eigen::Vector2d(xs[i], ys[i]));
  }
  DenseMap map(options);
  map.AddKeyframe(0, depth, rgb, camera);
  const PlyData cloud = map.BuildCloud({{0, SE3d()}});
  ASSERT_EQ(cloud.positions.size(), 1u);
  EXPECT_LT((cloud.positions[0].cast<double>() - sum / 4.0).norm(), kPlaneTolerance);
  // 25, 0.25 and 100.25 round to the nearest value.
  EXPECT_EQ(cloud.colors[0], (std::array<uint8_t, 3>{25, 0, 100}));
}

TEST(DenseMapTest, TwoViewsOneCentimetreApartMergeIntoOneLayer) {
  const CameraModel camera = TestCamera();
  DenseMapOptions options = EveryPixel();
  // 2.5 pixels per voxel side, and the wall in the middle of a voxel layer.
  options.voxel_size = 0.1;
  constexpr double kWallX = 2.05;
  DenseMap map(options);
  map.AddKeyframe(0, ConstantDepth(camera, kWallX), PixelColors(camera), camera);
  map.AddKeyframe(1, ConstantDepth(camera, kWallX), PixelColors(camera), camera);
  const SE3d T_world_a = CameraLookingAlongX(Eigen::Vector3d(0.0, 0.0, 1.0));
  const SE3d T_world_b = CameraLookingAlongX(Eigen::Vector3d(0.0, 0.01, 1.0));
  const size_t single = map.BuildCloud({{0, T_world_a}}).positions.size();
  const PlyData both = map.BuildCloud({{0, T_world_a}, {1, T_world_b}});
  // The 1 cm shift adds at most a column of voxels at one edge (~4% here);
  // without merging the count would double.
  EXPECT_GE(both.positions.size(), single);
  EXPECT_LE(static_cast<double>(both.positions.size()), 1.1 * static_cast<double>(single));
  for (const Eigen::Vector3f& p_world : both.positions) EXPECT_NEAR(p_world.x(), kWallX, kPlaneTolerance);
}

TEST(DenseMapTest, TheMapFollowsPoseUpdates) {
  const CameraModel camera = TestCamera();
  DenseMap map(EveryPixel());
  map.AddKeyframe(7, ConstantDepth(camera, 2.0f), PixelColors(camera), camera);
  const PlyData before = map.BuildCloud({{7, CameraLookingAlongX(Eigen::Vector3d(0.0, 0.0, 1.0))}});
  for (const Eigen::Vector3f& p_world : before.positions) EXPECT_NEAR(p_world.x(), 2.0, kPlaneTolerance);
  // The optimiser moved the keyframe to (1, 2, 1) and turned it to face +y.
  const PlyData after =
      map.BuildCloud({{7, CameraLookingAlongX(Eigen::Vector3d(1.0, 2.0, 1.0), std::numbers::pi / 2)}});
  ASSERT_EQ(after.positions.size(), before.positions.size());
  for (const Eigen::Vector3f& p_world : after.positions) EXPECT_NEAR(p_world.y(), 4.0, kPlaneTolerance);
  // Keyframes without a pose are left out.
  EXPECT_TRUE(map.BuildCloud({}).positions.empty());
  EXPECT_TRUE(map.BuildCloud({{8, SE3d()}}).positions.empty());
}

TEST(DenseMapTest, ReAddingAKeyframeReplacesIt) {
  const CameraModel camera = TestCamera();
  DenseMap map(EveryPixel());
  map.AddKeyframe(3, ConstantDepth(camera, 2.0f), PixelColors(camera), camera);
  map.AddKeyframe(1, ConstantDepth(camera, 1.0f), PixelColors(camera), camera);
  map.AddKeyframe(3, ConstantDepth(camera, 3.0f), PixelColors(camera), camera);
  EXPECT_EQ(map.keyframe_count(), 2u);
  const PlyData cloud = map.BuildCloud({{3, SE3d()}});
  ASSERT_EQ(cloud.positions.size(), static_cast<size_t>(camera.width * camera.height));
  for (const Eigen::Vector3f& p_camera : cloud.positions) EXPECT_NEAR(p_camera.z(), 3.0, kPlaneTolerance);
}

// Twelve keyframes on a 10 cm circle, each turned 0.5 rad further than the
// last (the views overlap), with wavy depth: many points per voxel.
struct Sequence {
  std::vector<int> ids;
  std::map<int, SE3d> T_world_keyframe;
  std::map<int, ImageF32> depth;
};

Sequence WavySequence(const CameraModel& camera) {
  Sequence sequence;
  for (int k = 0; k < 12; ++k) {
    const double yaw = 0.5 * k;
    sequence.ids.push_back(k);
    sequence.T_world_keyframe[k] =
        CameraLookingAlongX(Eigen::Vector3d(0.1 * std::cos(yaw), 0.1 * std::sin(yaw), 1.0), yaw);
    ImageF32 depth(camera.width, camera.height, 1);
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        depth.at(x, y) = static_cast<float>(1.5 + 0.3 * std::sin(0.2 * x + k) * std::cos(0.3 * y));
      }
    }
    sequence.depth[k] = depth;
  }
  return sequence;
}

TEST(DenseMapTest, BuildsAreDeterministicAndIndependentOfInsertionOrder) {
  const CameraModel camera = TestCamera();
  const Sequence sequence = WavySequence(camera);
  DenseMapOptions options;
  options.pixel_stride = 1;
  DenseMap forward(options), backward(options);
  for (auto it = sequence.ids.begin(); it != sequence.ids.end(); ++it) {
    forward.AddKeyframe(*it, sequence.depth.at(*it), PixelColors(camera), camera);
  }
  for (auto it = sequence.ids.rbegin(); it != sequence.ids.rend(); ++it) {
    backward.AddKeyframe(*it, sequence.depth.at(*it), PixelColors(camera), camera);
  }
  const PlyData a = forward.BuildCloud(sequence.T_world_keyframe);
  const PlyData b = forward.BuildCloud(sequence.T_world_keyframe);
  const PlyData c = backward.BuildCloud(sequence.T_world_keyframe);
  PlyData serial;
  {
    const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    serial = forward.BuildCloud(sequence.T_world_keyframe);
  }
  ASSERT_GT(a.positions.size(), 1000u);
  for (const PlyData* other : {&b, &c, static_cast<const PlyData*>(&serial)}) {
    ASSERT_EQ(other->positions.size(), a.positions.size());
    ASSERT_EQ(other->colors.size(), a.colors.size());
    EXPECT_EQ(
        std::memcmp(other->positions.data(), a.positions.data(), a.positions.size() * sizeof(a.positions[0])),
        0);
    EXPECT_EQ(std::memcmp(other->colors.data(), a.colors.data(), a.colors.size() * sizeof(a.colors[0])), 0);
  }
  const OccupancyGrid grid = forward.BuildGrid(sequence.T_world_keyframe, 0.0);
  EXPECT_EQ(forward.BuildGrid(sequence.T_world_keyframe, 0.0), grid);
  EXPECT_EQ(backward.BuildGrid(sequence.T_world_keyframe, 0.0), grid);
}

TEST(DenseMapTest, BuildsInBoundedPiecesGiveTheSameBytes) {
  const CameraModel camera = TestCamera();
  const Sequence sequence = WavySequence(camera);
  auto build = [&](int max_build_points) {
    DenseMapOptions options;
    options.pixel_stride = 1;
    options.max_build_points = max_build_points;
    DenseMap map(options);
    for (int id : sequence.ids) map.AddKeyframe(id, sequence.depth.at(id), PixelColors(camera), camera);
    return map.BuildCloud(sequence.T_world_keyframe);
  };
  const PlyData whole = build(DenseMapOptions{}.max_build_points);
  ASSERT_GT(whole.positions.size(), 1000u);
  // A third of the points at a time, and one bucket at a time (a limit below
  // any bucket's size).
  for (int limit : {static_cast<int>(whole.positions.size() / 3), 1}) {
    const PlyData pieces = build(limit);
    ASSERT_EQ(pieces.positions.size(), whole.positions.size()) << limit;
    EXPECT_EQ(std::memcmp(pieces.positions.data(), whole.positions.data(),
                          whole.positions.size() * sizeof(whole.positions[0])),
              0)
        << limit;
    EXPECT_EQ(
        std::memcmp(pieces.colors.data(), whole.colors.data(), whole.colors.size() * sizeof(whole.colors[0])),
        0)
        << limit;
  }
}

// The state of the cell containing world (x, y).
int8_t CellAt(const OccupancyGrid& grid, double x, double y) {
  int cx = 0, cy = 0;
  SIMSLAM_CHECK(grid.WorldToCell(Eigen::Vector2d(x, y), &cx, &cy));
  return grid.at(cx, cy);
}

// Default voxels and cells; every pixel, 4 cm apart on a wall at 2 m, so
// that the wall leaves no gaps between 5 cm cells.
DenseMapOptions GridOptions() {
  DenseMapOptions options;
  options.pixel_stride = 1;
  return options;
}

TEST(DenseMapTest, GridOfACameraFacingAWall) {
  const CameraModel camera = TestCamera();
  const DenseMapOptions options = GridOptions();
  DenseMap map(options);
  map.AddKeyframe(0, ConstantDepth(camera, 2.0f), PixelColors(camera), camera);
  // Camera at the origin, 1 m above the floor, facing the wall x = 2, which
  // spans y in [-1.26, 1.26] and z in [-0.94, 0.94]: inside the obstacle
  // band [-0.9, 0.5] for most of its height.
  const OccupancyGrid grid = map.BuildGrid({{0, CameraLookingAlongX(Eigen::Vector3d::Zero())}}, -1.0);
  const double res = options.grid_resolution;
  EXPECT_EQ(grid.resolution, res);
  // Bounds: camera and points, the margin around them, snapped to cells.
  EXPECT_LE(grid.origin.x(), -options.grid_margin);
  EXPECT_LE(grid.origin.y(), -1.26 - options.grid_margin);
  EXPECT_NEAR(std::remainder(grid.origin.x(), res), 0.0, 1e-9);
  EXPECT_NEAR(std::remainder(grid.origin.y(), res), 0.0, 1e-9);
  EXPECT_GE(grid.origin.x() + grid.width * res, 2.0 + options.grid_margin);
  EXPECT_GE(grid.origin.y() + grid.height * res, 1.26 + options.grid_margin);
  EXPECT_LT(grid.width * res, 2.0 + 2 * options.grid_margin + 2 * res);

  int occupied = 0;
  for (int cy = 0; cy < grid.height; ++cy) {
    for (int cx = 0; cx < grid.width; ++cx) {
      if (grid.at(cx, cy) != OccupancyGrid::kOccupied) continue;
      ++occupied;
      // x = 2 is a cell boundary: either neighbour may hold the wall.
      EXPECT_NEAR(grid.CellCenter(cx, cy).x(), 2.0, res);
      EXPECT_LE(std::abs(grid.CellCenter(cx, cy).y()), 1.26 + res);
    }
  }
  // 2.52 m of wall at 5 cm per cell.
  EXPECT_NEAR(occupied, 2.52 / res, 3);
  // Along the view direction, and near the edge of the field of view
  // (|y| <= 0.63 x), which reaches y = 1 at x = 1.59.
  for (const auto& [y, first_free_x] : {std::pair{0.02, 0.02}, std::pair{1.0, 1.7}}) {
    for (double x = first_free_x; x < 1.9; x += res) {
      EXPECT_EQ(CellAt(grid, x, y), OccupancyGrid::kFree) << x << ", " << y;
    }
    EXPECT_TRUE(CellAt(grid, 1.98, y) == OccupancyGrid::kOccupied ||
                CellAt(grid, 2.02, y) == OccupancyGrid::kOccupied)
        << y;
    for (double x = 2.08; x < 2.5; x += res) EXPECT_EQ(CellAt(grid, x, y), OccupancyGrid::kUnknown) << x;
  }
  // Outside the field of view, and behind the camera.
  EXPECT_EQ(CellAt(grid, 0.5, 1.0), OccupancyGrid::kUnknown);
  EXPECT_EQ(CellAt(grid, 0.5, -1.0), OccupancyGrid::kUnknown);
  EXPECT_EQ(CellAt(grid, -0.3, 0.02), OccupancyGrid::kUnknown);
}

TEST(DenseMapTest, RaysAboveTheBandClearOnlyBelowItsTopAndFloorRaysClearTheirEnd) {
  const CameraModel camera = TestCamera();
  const DenseMapOptions options = GridOptions();
  constexpr double kFloorZ = -1.0;
  const double band_top = kFloorZ + options.obstacle_max_height;
  ImageF32 depth = ConstantDepth(camera, 0.0f);
  // Two points 2 m ahead, at y = +-0.02: each ray runs along one row of cells.
  depth.at(31, 0) = 2.0f;   // top row: 0.94 m above the camera, above the band
  depth.at(32, 47) = 2.0f;  // bottom row: 0.94 m below, under the band's bottom
  DenseMap map(options);
  map.AddKeyframe(0, depth, PixelColors(camera), camera);
  const SE3d T_world_camera = CameraLookingAlongX(Eigen::Vector3d::Zero());
  const OccupancyGrid grid = map.BuildGrid({{0, T_world_camera}}, kFloorZ);
  for (const int8_t cell : grid.cells) EXPECT_NE(cell, OccupancyGrid::kOccupied);

  const Eigen::Vector3d high = T_world_camera * (2.0 * camera.Unproject(Eigen::Vector2d(31, 0)));
  ASSERT_GT(high.z(), band_top);
  // The ray crosses the band's top at this fraction of its length.
  const double t_top = band_top / high.z();
  const double res = options.grid_resolution;
  EXPECT_EQ(CellAt(grid, 0.5 * t_top * high.x(), high.y()), OccupancyGrid::kFree);
  EXPECT_EQ(CellAt(grid, t_top * high.x() - res, high.y()), OccupancyGrid::kFree);
  EXPECT_EQ(CellAt(grid, t_top * high.x() + 2 * res, high.y()), OccupancyGrid::kUnknown);
  EXPECT_EQ(CellAt(grid, high.x(), high.y()), OccupancyGrid::kUnknown);

  const Eigen::Vector3d low = T_world_camera * (2.0 * camera.Unproject(Eigen::Vector2d(32, 47)));
  ASSERT_LT(low.z(), kFloorZ + options.obstacle_min_height);
  EXPECT_EQ(CellAt(grid, low.x(), low.y()), OccupancyGrid::kFree);
  EXPECT_EQ(CellAt(grid, 0.5 * low.x(), 0.5 * low.y()), OccupancyGrid::kFree);
}

TEST(DenseMapTest, GridWithoutPosedKeyframesIsEmpty) {
  const CameraModel camera = TestCamera();
  DenseMap map(DenseMapOptions{});
  EXPECT_EQ(map.BuildGrid({{0, SE3d()}}, 0.0).cells.size(), 0u);
  map.AddKeyframe(0, ConstantDepth(camera, 2.0f), PixelColors(camera), camera);
  EXPECT_EQ(map.BuildGrid({{1, SE3d()}}, 0.0).width, 0);
}

TEST(DenseMapTest, OptionsRejectEachBadField) {
  std::string why;
  EXPECT_TRUE(DenseMapOptions{}.IsValid(&why)) << why;
  const std::vector<std::pair<std::string, std::function<void(DenseMapOptions*)>>> cases = {
      {"voxel_size", [](DenseMapOptions* o) { o->voxel_size = 0.0; }},
      {"voxel_size", [](DenseMapOptions* o) { o->voxel_size = NAN; }},
      {"min_depth", [](DenseMapOptions* o) { o->min_depth = -0.1; }},
      {"max_depth", [](DenseMapOptions* o) { o->max_depth = o->min_depth; }},
      {"max_depth", [](DenseMapOptions* o) { o->max_depth = INFINITY; }},
      {"pixel_stride", [](DenseMapOptions* o) { o->pixel_stride = 0; }},
      {"max_build_points", [](DenseMapOptions* o) { o->max_build_points = 0; }},
      {"grid_resolution", [](DenseMapOptions* o) { o->grid_resolution = -0.05; }},
      {"obstacle_min_height", [](DenseMapOptions* o) { o->obstacle_min_height = NAN; }},
      {"obstacle_max_height", [](DenseMapOptions* o) { o->obstacle_max_height = o->obstacle_min_height; }},
      {"grid_margin", [](DenseMapOptions* o) { o->grid_margin = -1.0; }},
  };
  for (const auto& [field, spoil] : cases) {
    DenseMapOptions options;
    spoil(&options);
    why.clear();
    EXPECT_FALSE(options.IsValid(&why)) << field;
    EXPECT_THAT(why, StartsWith(field + " "));
    EXPECT_THAT(test::InputErrorMessage([&] { DenseMap map(options); }), StartsWith("map." + field + " "));
  }
}

}  // namespace
}  // namespace simslam
