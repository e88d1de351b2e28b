// The live occupancy grid: after every update it equals BuildGrid of the same
// keyframes and poses cell for cell, moved keyframes are re-integrated, the
// grid grows when the camera leaves it, and SlamSystem::LiveGrid after a run
// equals the grid built after Finish.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/sequence.h"
#include "simslam/slam/dense_map.h"
#include "simslam/slam/slam.h"
#include "slam_fixture.h"

namespace simslam {
namespace {

// The cameras are 1 m above the floor.
constexpr double kFloorZ = -1.0;

CameraModel TestCamera() {
  CameraModel camera;
  camera.width = 64;
  camera.height = 48;
  camera.fx = camera.fy = 50.0;
  camera.cx = 31.5;
  camera.cy = 23.5;
  return camera;
}

// World z up; the camera at `position` looks along world +x turned left by `yaw`.
SE3d CameraAt(const Eigen::Vector3d& position, double yaw) {
  const Eigen::Matrix3d R_world_yawed = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return SE3d(R_world_yawed * R_world_cvcamera_looking_x(), position);
}

// Depth that varies over the image, so that walls are not fronto-parallel
// and the views' obstacles and free rays overlap and disagree.
ImageF32 WavyDepth(const CameraModel& camera, int k) {
  ImageF32 depth(camera.width, camera.height, 1);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      depth.at(x, y) = static_cast<float>(2.0 + 0.6 * std::sin(0.1 * x + k) * std::cos(0.07 * y));
    }
  }
  return depth;
}

DenseMapOptions EveryPixel() {
  DenseMapOptions options;
  options.pixel_stride = 1;
  return options;
}

// Ten keyframes along a curve, turning as they go.
std::map<int, SE3d> Path() {
  std::map<int, SE3d> T_world_keyframe;
  for (int k = 0; k < 10; ++k)
    T_world_keyframe[k] = CameraAt(Eigen::Vector3d(0.3 * k, 0.1 * k * k, 0.0), 0.4 * k);
  return T_world_keyframe;
}

// The state of world cell (x, y) of the shared lattice: unknown outside the grid.
int8_t CellOnLattice(const OccupancyGrid& grid, int x, int y) {
  const int gx = x - static_cast<int>(std::lround(grid.origin.x() / grid.resolution));
  const int gy = y - static_cast<int>(std::lround(grid.origin.y() / grid.resolution));
  if (gx < 0 || gy < 0 || gx >= grid.width || gy >= grid.height) return OccupancyGrid::kUnknown;
  return grid.at(gx, gy);
}

// Equal on every world cell: grids of different extents agree where they
// overlap and are unknown where only one reaches. Origins must lie on the
// lattice (multiples of the resolution) for the cells to coincide.
::testing::AssertionResult SameCells(const OccupancyGrid& a, const OccupancyGrid& b) {
  if (a.resolution != b.resolution) return ::testing::AssertionFailure() << "resolutions differ";
  constexpr double kOnLattice = 1e-9;  // cells
  int x_lo = 0, x_hi = 0, y_lo = 0, y_hi = 0;
  bool first = true;
  for (const OccupancyGrid* g : {&a, &b}) {
    if (g->width == 0) continue;
    const double ox = g->origin.x() / g->resolution, oy = g->origin.y() / g->resolution;
    if (std::abs(ox - std::round(ox)) > kOnLattice || std::abs(oy - std::round(oy)) > kOnLattice) {
      return ::testing::AssertionFailure() << "origin off the lattice: " << g->origin.transpose();
    }
    const int x0 = static_cast<int>(std::lround(ox)), y0 = static_cast<int>(std::lround(oy));
    x_lo = first ? x0 : std::min(x_lo, x0);
    y_lo = first ? y0 : std::min(y_lo, y0);
    x_hi = first ? x0 + g->width : std::max(x_hi, x0 + g->width);
    y_hi = first ? y0 + g->height : std::max(y_hi, y0 + g->height);
    first = false;
  }
  int differ = 0;
  for (int y = y_lo; y < y_hi; ++y) {
    for (int x = x_lo; x < x_hi; ++x) differ += CellOnLattice(a, x, y) != CellOnLattice(b, x, y);
  }
  if (differ) return ::testing::AssertionFailure() << differ << " cells differ";
  return ::testing::AssertionSuccess();
}

int Count(const OccupancyGrid& grid, int8_t state) {
  return static_cast<int>(std::count(grid.cells.begin(), grid.cells.end(), state));
}

TEST(LiveGridTest, EqualsBuildGridAfterEveryKeyframe) {
  const CameraModel camera = TestCamera();
  DenseMap map(EveryPixel());
  EXPECT_EQ(map.LiveGrid()->width, 0);
  std::map<int, SE3d> T_world_keyframe;
  for (const auto& [id, T_world_camera] : Path()) {
    map.AddKeyframe(id, WavyDepth(camera, id), ImageRgb8(camera.width, camera.height, 3), camera);
    T_world_keyframe[id] = T_world_camera;
    EXPECT_EQ(map.UpdateLiveGrid(T_world_keyframe, kFloorZ), 1);
    EXPECT_TRUE(SameCells(*map.LiveGrid(), map.BuildGrid(T_world_keyframe, kFloorZ))) << "keyframe " << id;
  }
  const OccupancyGrid& live = *map.LiveGrid();
  EXPECT_GT(Count(live, OccupancyGrid::kOccupied), 100);
  EXPECT_GT(Count(live, OccupancyGrid::kFree), 1000);
}

TEST(LiveGridTest, MovedKeyframeIsReintegratedUnderItsNewPose) {
  const CameraModel camera = TestCamera();
  DenseMap map(EveryPixel());
  std::map<int, SE3d> T_world_keyframe = Path();
  for (const auto& [id, T_world_camera] : T_world_keyframe) {
    map.AddKeyframe(id, WavyDepth(camera, id), ImageRgb8(camera.width, camera.height, 3), camera);
  }
  EXPECT_EQ(map.UpdateLiveGrid(T_world_keyframe, kFloorZ), 10);
  const std::shared_ptr<const OccupancyGrid> before = map.LiveGrid();
  const OccupancyGrid before_copy = *before;
  // Nothing moved: nothing to do, the same snapshot.
  EXPECT_EQ(map.UpdateLiveGrid(T_world_keyframe, kFloorZ), 0);
  EXPECT_EQ(map.LiveGrid(), before);

  // A loop closure moves keyframes 6 to 9 by 30 cm and 10 degrees.
  const SE3d correction(Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                        Eigen::Vector3d(0.3, -0.2, 0.0));
  for (int id = 6; id < 10; ++id) T_world_keyframe[id] = correction * T_world_keyframe[id];
  EXPECT_EQ(map.UpdateLiveGrid(T_world_keyframe, kFloorZ), 4);
  EXPECT_TRUE(SameCells(*map.LiveGrid(), map.BuildGrid(T_world_keyframe, kFloorZ)));
  EXPECT_FALSE(SameCells(*map.LiveGrid(), before_copy));
  // A reader still holding the old snapshot sees it unchanged.
  EXPECT_EQ(*before, before_copy);

  // Moving them back gives back the first grid exactly: evidence is taken
  // out exactly, not outvoted.
  for (int id = 6; id < 10; ++id) T_world_keyframe[id] = Path().at(id);
  EXPECT_EQ(map.UpdateLiveGrid(T_world_keyframe, kFloorZ), 4);
  EXPECT_TRUE(SameCells(*map.LiveGrid(), before_copy));
}

TEST(LiveGridTest, ReAddedRemovedAndReflooredKeyframes) {
  const CameraModel camera = TestCamera();
  DenseMap map(EveryPixel());
  std::map<int, SE3d> T_world_keyframe = Path();
  for (const auto& [id, T_world_camera] : T_world_keyframe) {
    map.AddKeyframe(id, WavyDepth(camera, id), ImageRgb8(camera.width, camera.height, 3), camera);
  }
  map.UpdateLiveGrid(T_world_keyframe, kFloorZ);
  // Adding an id again replaces the keyframe's points, at the same pose.
  map.AddKeyframe(4, WavyDepth(camera, 40), ImageRgb8(camera.width, camera.height, 3), camera);
  EXPECT_EQ(map.UpdateLiveGrid(T_world_keyframe, kFloorZ), 1);
  EXPECT_TRUE(SameCells(*map.LiveGrid(), map.BuildGrid(T_world_keyframe, kFloorZ)));
  // A keyframe without a pose leaves the grid.
  T_world_keyframe.erase(2);
  EXPECT_EQ(map.UpdateLiveGrid(T_world_keyframe, kFloorZ), 0);
  EXPECT_TRUE(SameCells(*map.LiveGrid(), map.BuildGrid(T_world_keyframe, kFloorZ)));
  // Another floor moves the obstacle band: all are integrated again.
  constexpr double kHigherFloorZ = -0.5;
  EXPECT_EQ(map.UpdateLiveGrid(T_world_keyframe, kHigherFloorZ), 9);
  EXPECT_TRUE(SameCells(*map.LiveGrid(), map.BuildGrid(T_world_keyframe, kHigherFloorZ)));
  // None left: all unknown.
  map.UpdateLiveGrid({}, kHigherFloorZ);
  EXPECT_EQ(Count(*map.LiveGrid(), OccupancyGrid::kUnknown), static_cast<int>(map.LiveGrid()->cells.size()));
}

TEST(LiveGridTest, GrowsWhenTheCameraLeavesIt) {
  const CameraModel camera = TestCamera();
  DenseMap map(EveryPixel());
  std::map<int, SE3d> T_world_keyframe;
  map.AddKeyframe(0, WavyDepth(camera, 0), ImageRgb8(camera.width, camera.height, 3), camera);
  T_world_keyframe[0] = CameraAt(Eigen::Vector3d::Zero(), 0.0);
  map.UpdateLiveGrid(T_world_keyframe, kFloorZ);
  const OccupancyGrid first = *map.LiveGrid();
  constexpr double kFarM = 30.0;
  ASSERT_LT(first.origin.x() + first.width * first.resolution, kFarM);
  // 30 m away, looking back (-x) and to the left (+y) of the first view.
  for (const auto& [id, yaw] : {std::pair{1, std::numbers::pi}, std::pair{2, 0.5 * std::numbers::pi}}) {
    map.AddKeyframe(id, WavyDepth(camera, id), ImageRgb8(camera.width, camera.height, 3), camera);
    T_world_keyframe[id] = CameraAt(Eigen::Vector3d(kFarM, kFarM, 0.0), yaw);
    map.UpdateLiveGrid(T_world_keyframe, kFloorZ);
  }
  const OccupancyGrid& grown = *map.LiveGrid();
  EXPECT_GT(grown.origin.x() + grown.width * grown.resolution, kFarM + 2.0);
  EXPECT_GT(grown.origin.y() + grown.height * grown.resolution, kFarM + 2.0);
  EXPECT_LE(grown.origin.x(), first.origin.x());
  EXPECT_LE(grown.origin.y(), first.origin.y());
  EXPECT_TRUE(SameCells(grown, map.BuildGrid(T_world_keyframe, kFloorZ)));
  // The first view's cells came along unchanged.
  T_world_keyframe.erase(1);
  T_world_keyframe.erase(2);
  EXPECT_FALSE(SameCells(grown, first));
  map.UpdateLiveGrid(T_world_keyframe, kFloorZ);
  EXPECT_TRUE(SameCells(*map.LiveGrid(), first));
}

// The SLAM on a generated hand-held loop, mapping inline and on its thread:
// the live grid after the last keyframe is the grid built after Finish.
class SlamLiveGridTest : public ::testing::TestWithParam<bool> {};

TEST_P(SlamLiveGridTest, LiveGridAfterFinishEqualsBuildGrid) {
  constexpr int kFrames = 120;
  const std::string seq = test::GeneratedSequence(test::HandheldLoopConfig(), kFrames);
  const SequenceCalibration calibration = ReadSequenceCalibration(seq + "/calibration.yaml");
  ASSERT_TRUE(calibration.camera_height_m.has_value());
  SlamOptions options;
  options.local_ba.threaded = GetParam();
  SlamSystem slam(calibration.camera, options, *calibration.camera_height_m);
  EXPECT_EQ(slam.LiveGrid()->width, 0);
  for (const SequenceFrame& frame : ReadSequenceFrames(seq)) {
    const TrackResult r = slam.Track(frame.t_rgb_ns, ReadImageRgb8(frame.rgb_path),
                                     DecodeDepth(ReadImageU16(frame.depth_path), calibration.depth_scale));
    const std::shared_ptr<const OccupancyGrid> live = slam.LiveGrid();
    // Inline mapping has integrated every keyframe by the time Track returns.
    if (!GetParam() && r.keyframe) {
      EXPECT_GT(Count(*live, OccupancyGrid::kFree), 0);
    }
  }
  const SlamSummary summary = slam.Finish();
  ASSERT_GT(summary.keyframes.size(), 5u);
  ASSERT_EQ(summary.times.live_grid.size(), summary.keyframes.size());
  const OccupancyGrid built = slam.BuildGrid(0.0);
  EXPECT_GT(Count(built, OccupancyGrid::kOccupied), 50);
  EXPECT_TRUE(SameCells(*slam.LiveGrid(), built));
  // A read hands out the shared snapshot, never a copy or a rebuild (its
  // speed is bench_slam's BM_LiveGridRead).
  EXPECT_EQ(slam.LiveGrid().get(), slam.LiveGrid().get());
  std::vector<double> update_ms = summary.times.live_grid;
  std::sort(update_ms.begin(), update_ms.end());
  std::printf("live grid: %zu keyframes, update median %.2f ms, max %.2f ms\n", update_ms.size(),
              update_ms[update_ms.size() / 2], update_ms.back());
}

INSTANTIATE_TEST_SUITE_P(Mapping, SlamLiveGridTest, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? "Threaded" : "Inline";
                         });

}  // namespace
}  // namespace simslam
