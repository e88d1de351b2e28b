// AME_nn known answers, floor removal and the point-cloud readers.
#include "simslam/eval/map_metric.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "simslam/core/error.h"
#include "simslam/eval/cloud_io.h"
#include "test_support.h"

namespace simslam {
namespace {

constexpr double kFloatTolerance = 1e-6;  // coordinates stored as float (~1e-7 relative at a few metres)

// A wall x = 0, y and z in [0, 2] m on a 2 cm grid.
std::vector<Eigen::Vector3f> Wall(float x) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i <= 100; ++i) {
    for (int j = 0; j <= 100; ++j) points.emplace_back(x, 0.02f * i, 0.02f * j);
  }
  return points;
}

// A square room: floor [-floor_half, floor_half]^2 at z = 0 on a 2 cm grid,
// walls at +-wall_half up to 2.5 m on a 5 cm grid, so the floor dominates.
std::vector<Eigen::Vector3f> Room(float floor_half, float wall_half) {
  std::vector<Eigen::Vector3f> points;
  const int n = static_cast<int>(2 * floor_half / 0.02f + 0.5f);
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) points.emplace_back(-floor_half + 0.02f * i, -floor_half + 0.02f * j, 0.0f);
  }
  const int m = static_cast<int>(2 * wall_half / 0.05f + 0.5f);
  for (int k = 0; k < m; ++k) {
    const float s = -wall_half + 0.05f * k;
    for (int h = 0; h < 50; ++h) {
      const float z = 0.025f + 0.05f * h;
      points.emplace_back(s, -wall_half, z);
      points.emplace_back(wall_half, s, z);
      points.emplace_back(-s, wall_half, z);
      points.emplace_back(-wall_half, -s, z);
    }
  }
  return points;
}

TEST(MapMetricTest, SelfComparisonIsExactlyZero) {
  const std::vector<Eigen::Vector3f> room = Room(4.0f, 4.0f);
  const MapEvalResult result = EvaluateMap(room, room);
  EXPECT_EQ(result.ame_nn.rmse, 0.0);
  EXPECT_EQ(result.ame_nn.max, 0.0);
  EXPECT_EQ(result.ame_nn.n, room.size());
  ASSERT_TRUE(result.floor_removed);
  EXPECT_EQ(result.ame_nn_no_floor.rmse, 0.0);
}

TEST(MapMetricTest, WallShiftedAlongItsNormalScoresTheShift) {
  for (const float d : {0.005f, 0.01f, 0.03f}) {
    MapEvalOptions options;
    options.without_floor = false;
    const MapEvalResult result = EvaluateMap(Wall(0.0f), Wall(d), options);
    EXPECT_NEAR(result.ame_nn.rmse, d, kFloatTolerance) << d;
    EXPECT_NEAR(result.ame_nn.min, d, kFloatTolerance) << d;
    EXPECT_NEAR(result.ame_nn.max, d, kFloatTolerance) << d;
  }
}

TEST(MapMetricTest, FloorHidesMisplacedWalls) {
  // The estimate's walls stand 1 m inside the true ones. Over the floor each
  // wall point at height h < 1 m finds the GT floor h below it, and the exact
  // floor dominates the count: AME_nn looks good. Without floors every wall
  // point is >= 1 m from the GT walls.
  const std::vector<Eigen::Vector3f> gt = Room(4.0f, 4.0f);
  const std::vector<Eigen::Vector3f> est = Room(4.0f, 3.0f);
  const MapEvalResult result = EvaluateMap(gt, est);
  EXPECT_LT(result.ame_nn.rmse, 0.4);
  ASSERT_TRUE(result.floor_removed) << result.note;
  EXPECT_EQ(result.floor_rule, FloorRule::kRansac);
  EXPECT_NEAR(result.floor.offset, 0.0, kFloatTolerance);
  EXPECT_NEAR(result.floor.normal.z(), 1.0, kFloatTolerance);
  EXPECT_GE(result.ame_nn_no_floor.min, 1.0 - kFloatTolerance);
  EXPECT_GT(result.ame_nn_no_floor.rmse, 1.0);
  // The band (|z| <= 0.05 m) takes the lowest of the 50 wall rows, z = 0.025 m.
  EXPECT_EQ(result.est_points_no_floor, 4u * 120u * 49u);
}

TEST(MapMetricTest, FloorPlaneIgnoresAStrayPointFarBelow) {
  std::vector<Eigen::Vector3f> room = Room(2.0f, 2.0f);
  room.emplace_back(0.0f, 0.0f, -100.0f);
  const std::optional<FloorPlane> floor = DetectFloorPlane(room, FloorOptions{});
  ASSERT_TRUE(floor.has_value());
  EXPECT_NEAR(floor->Height(Eigen::Vector3f::Zero()), 0.0, kFloatTolerance);
  // A wall alone has no horizontal plane.
  EXPECT_FALSE(DetectFloorPlane(Wall(0.0f), FloorOptions{}).has_value());
}

// A room whose floor holds 12 % of the points, spread by noise over three
// 2 cm slices of under 5 % each (the case that once made the slice rule take
// the ceiling, z = 2.56 m), under a ceiling holding 30 %.
std::vector<Eigen::Vector3f> NoisyFloorStrongCeiling() {
  std::vector<Eigen::Vector3f> points;
  uint64_t state = 12345;
  const auto uniform = [&state] {  // a fixed LCG: the test's own noise
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<float>(state >> 40) / static_cast<float>(1 << 24);
  };
  for (int i = 0; i < 12000; ++i)
    points.emplace_back(4 * uniform(), 4 * uniform(), 0.03f * (2 * uniform() - 1));
  for (int i = 0; i < 30000; ++i) points.emplace_back(4 * uniform(), 4 * uniform(), 2.56f);
  for (int i = 0; i < 58000; ++i) {
    const float s = 4 * uniform();
    const float z = 2.56f * uniform();
    points.push_back(i % 2 ? Eigen::Vector3f(s, 0, z) : Eigen::Vector3f(0, s, z));
  }
  return points;
}

TEST(MapMetricTest, FloorSpreadOverSlicesUnderAStrongCeilingIsStillTheFloor) {
  const std::vector<Eigen::Vector3f> gt = NoisyFloorStrongCeiling();
  const MapEvalResult result = EvaluateMap(gt, gt);
  ASSERT_TRUE(result.floor_removed) << result.note;
  EXPECT_EQ(result.floor_rule, FloorRule::kRansac);
  EXPECT_NEAR(result.floor.Height(Eigen::Vector3f(2, 2, 0)), 0.0, FloorOptions{}.inlier_distance_m);
  // The floor's 12000 points go (plus the walls' lowest few cm), the ceiling stays.
  const size_t removed = result.gt_points - result.gt_points_no_floor;
  EXPECT_GE(removed, 11500u);
  EXPECT_LE(removed, 12000u + 58000u * 0.1 / 2.56);
  EXPECT_TRUE(result.warnings.empty());
}

TEST(MapMetricTest, APlaneAboveTheCamerasIsNeverTheFloor) {
  // Without its floor, the room's lowest horizontal plane is the ceiling:
  // above the cameras at 1.2 m it is refused, and there is no floor cut.
  std::vector<Eigen::Vector3f> no_floor;
  for (const Eigen::Vector3f& p : NoisyFloorStrongCeiling())
    if (p.z() > 0.05f) no_floor.push_back(p);
  MapEvalOptions options;
  options.max_floor_z = 1.2;
  const MapEvalResult result = EvaluateMap(no_floor, no_floor, options);
  EXPECT_FALSE(result.floor_removed);
  EXPECT_EQ(result.floor_rule, FloorRule::kNone);
  EXPECT_NE(result.note.find("no floor"), std::string::npos);
}

TEST(MapMetricTest, DatasetFloorRuleCutsBothCloudsAtFloorZ) {
  // The dataset says the floor is at z = 0: an estimate without a floor of
  // its own loses only the walls' lowest row (1 of 50), the GT its floor too.
  const std::vector<Eigen::Vector3f> gt = Room(4.0f, 4.0f);
  std::vector<Eigen::Vector3f> walls_only;
  for (const Eigen::Vector3f& p : gt)
    if (p.z() >= 0.01f) walls_only.push_back(p);
  MapEvalOptions options;
  options.floor_z = 0.0;
  const MapEvalResult result = EvaluateMap(gt, walls_only, options);
  ASSERT_TRUE(result.floor_removed);
  EXPECT_EQ(result.floor_rule, FloorRule::kDataset);
  EXPECT_EQ(result.ame_nn_no_floor.rmse, 0.0);
  EXPECT_EQ(result.est_points - result.est_points_no_floor, 4u * 160u);  // the z = 0.025 m row
  EXPECT_EQ(result.gt_points - result.gt_points_no_floor, 401u * 401u + 4u * 160u);
}

TEST(MapMetricTest, AFloorCutTakingAlmostEverythingIsWarnedAbout) {
  // A floor-only map: the cut removes 100 % of the estimate.
  std::vector<Eigen::Vector3f> floor_only;
  for (const Eigen::Vector3f& p : Room(4.0f, 4.0f))
    if (p.z() == 0.0f) floor_only.push_back(p);
  MapEvalOptions options;
  options.floor_z = 0.0;
  const MapEvalResult result = EvaluateMap(Room(4.0f, 4.0f), floor_only, options);
  EXPECT_FALSE(result.floor_removed);
  // Both are said: the GT loses its floor (83.7 % of its points), the estimate everything.
  ASSERT_EQ(result.warnings.size(), 2u);
  EXPECT_NE(result.warnings[0].find("83.7 % of the ground truth"), std::string::npos) << result.warnings[0];
  EXPECT_NE(result.warnings[1].find("100.0 % of the estimate"), std::string::npos) << result.warnings[1];
}

TEST(MapMetricTest, EmptyCloudsAndBadOptionsAreInputErrors) {
  EXPECT_THROW(EvaluateMap({}, Wall(0.0f)), InputError);
  EXPECT_THROW(EvaluateMap(Wall(0.0f), {}), InputError);
  MapEvalOptions options;
  options.floor.band_m = -1.0;
  EXPECT_THROW(EvaluateMap(Wall(0.0f), Wall(0.0f), options), InputError);
}

class CloudIoTest : public test::TempDirTest {
 protected:
  std::string ErrorOf(const std::string& name, const std::string& bytes) {
    try {
      ReadPointCloud(Write(name, bytes));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(CloudIoTest, PcdAsciiWithExtraFieldsAndNanPoints) {
  const std::vector<Eigen::Vector3f> cloud =
      ReadPointCloud(Write("a.pcd",
                           "# .PCD v0.7\nVERSION 0.7\nFIELDS rgb x y z\n"
                           "SIZE 4 4 4 4\nTYPE U F F F\nCOUNT 1 1 1 1\n"
                           "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
                           "POINTS 3\nDATA ascii\n"
                           "7 1 2 3\n7 nan nan nan\n7 -1.5 0 2.25\n"));
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(cloud[1], Eigen::Vector3f(-1.5f, 0, 2.25f));
}

TEST_F(CloudIoTest, PcdBinaryFloatAndDouble) {
  std::string bytes =
      "VERSION 0.7\nFIELDS x y z intensity\nSIZE 8 8 8 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
      "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  for (const double v : {0.5, -2.0}) {
    const double xyz[3] = {v, 2 * v, 3 * v};
    const float intensity = 1.0f;
    bytes.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
    bytes.append(reinterpret_cast<const char*>(&intensity), sizeof intensity);
  }
  const std::vector<Eigen::Vector3f> cloud = ReadPointCloud(Write("b.pcd", bytes));
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud[1], Eigen::Vector3f(-2, -4, -6));
  EXPECT_NE(ErrorOf("t.pcd", bytes.substr(0, bytes.size() - 4)).find("truncated"), std::string::npos);
}

TEST_F(CloudIoTest, XyzTextWithExtraColumnsAndComments) {
  const std::vector<Eigen::Vector3f> cloud =
      ReadPointCloud(Write("c.xyz", "# x y z r g b\n1 2 3 255 0 0\n\n4,5,6\n"));
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud[1], Eigen::Vector3f(4, 5, 6));
}

TEST_F(CloudIoTest, BadCloudsNameTheProblem) {
  EXPECT_NE(ErrorOf("d.xyz", "1 2 3\n1 2\n").find("d.xyz:2: expected at least 3 values"), std::string::npos);
  EXPECT_NE(ErrorOf("e.xyz", "1 2 inf\n").find(":1: non-finite"), std::string::npos);
  EXPECT_NE(ErrorOf("f.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nPOINTS 0\nDATA ascii\n")
                .find("lack x, y and z"),
            std::string::npos);
  EXPECT_NE(ErrorOf("g.pcd",
                    "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\nDATA binary_compressed\n")
                .find("not supported"),
            std::string::npos);
  EXPECT_NE(ErrorOf("h.obj", "v 1 2 3\n").find("unknown point-cloud extension"), std::string::npos);
  EXPECT_NE(ErrorOf("i.xyz", "# nothing\n").find("no points"), std::string::npos);
}

}  // namespace
}  // namespace simslam
