// MAOMaps-like pairs: for several seeds the rendered pair's observed-area IoU
// lies in the requested range, pair.json reports it, and the merged cloud is
// exactly the union of the two sequences' voxels.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "generate_fixture.h"
#include "simslam/core/error.h"
#include "simslam/core/ply.h"
#include "simslam/sim/generate.h"
#include "simslam/sim/ground_truth.h"

namespace simslam {
namespace {

using namespace simslam::testing;

constexpr double kIouMin = 0.2;
constexpr double kIouMax = 0.6;
constexpr double kVoxel = 0.02;

std::string PairConfig() {
  return "scene: {type: procedural, num_rooms: 3, total_area: 40, texture_resolution: 32, seed: 1}\n"
         "trajectory: {type: tour, rate_hz: 4, max_speed: 0.7, camera_height: 0.8}\n"
         "camera: {width: 64, height: 48, hfov_deg: 90}\n"
         "renderer: {preset: fast}\n"
         "output: {gt_cloud_voxel: 0.02}\n"
         "pair: {iou_min: 0.2, iou_max: 0.6, attempts: 40}\n";
}

std::set<uint64_t> Voxels(const PlyData& cloud) {
  std::set<uint64_t> keys;
  for (const auto& p : cloud.positions) keys.insert(VoxelKey(p.cast<double>(), kVoxel));
  return keys;
}

TEST(PairTest, IouLiesInTheRangeForSeveralSeedsAndTheMergedCloudIsTheUnion) {
  TempDir dir;
  const std::string path = WriteConfig(dir, PairConfig());
  for (uint64_t seed : {1, 2, 3}) {
    ConfigOverrides overrides;
    overrides.seed = seed;
    const std::string out = dir / ("pair_" + std::to_string(seed));
    const GenerateSummary summary = Generate(LoadGenerateConfig(path, overrides), QuietOptions(out));
    ASSERT_EQ(summary.pairs.size(), 1u);
    const PairSummary& pair = summary.pairs[0];
    EXPECT_GE(pair.iou, kIouMin) << "seed " << seed;
    EXPECT_LE(pair.iou, kIouMax) << "seed " << seed;
    EXPECT_TRUE(pair.in_range);
    const nlohmann::json json = nlohmann::json::parse(ReadFileBytes(out + "/pair.json"));
    EXPECT_DOUBLE_EQ(json["iou"].get<double>(), pair.iou);
    EXPECT_GT(json["first"]["length_m"].get<double>(), 0.5);
    EXPECT_GT(json["second"]["length_m"].get<double>(), 0.5);

    const std::set<uint64_t> first = Voxels(ReadPly(out + "/first/gt_cloud.ply"));
    const std::set<uint64_t> second = Voxels(ReadPly(out + "/second/gt_cloud.ply"));
    const PlyData merged_cloud = ReadPly(out + "/gt_cloud_merged.ply");
    std::set<uint64_t> united = first;
    united.insert(second.begin(), second.end());
    EXPECT_EQ(Voxels(merged_cloud), united);
    EXPECT_EQ(merged_cloud.positions.size(), united.size());
    EXPECT_EQ(json["merged"]["gt_cloud_points"].get<size_t>(), united.size());
    EXPECT_TRUE(fs::exists(out + "/gt_grid_merged.yaml"));
    EXPECT_TRUE(fs::exists(out + "/manifest.json"));
  }
}

// Attempts whose tours are too short or too long are skipped, and a range
// no tour can meet is a one-line error naming the keys.
TEST(PairTest, TourLengthsStayInTheConfiguredRange) {
  constexpr double kMinLength = 3.0, kMaxLength = 9.0;
  TempDir dir;
  std::string config = PairConfig();
  config.replace(config.find("attempts: 40}"), 13, "attempts: 40, min_length: 3, max_length: 9}");
  const std::string out = dir / "pair";
  Generate(LoadGenerateConfig(WriteConfig(dir, config), {}), QuietOptions(out));
  const nlohmann::json json = nlohmann::json::parse(ReadFileBytes(out + "/pair.json"));
  for (const char* sequence : {"first", "second"}) {
    EXPECT_GE(json[sequence]["length_m"].get<double>(), kMinLength) << sequence;
    EXPECT_LE(json[sequence]["length_m"].get<double>(), kMaxLength) << sequence;
  }

  std::string impossible = PairConfig();
  impossible.replace(impossible.find("attempts: 40}"), 13, "attempts: 5, max_length: 0.1}");
  EXPECT_THAT(
      [&] { Generate(LoadGenerateConfig(WriteConfig(dir, impossible), {}), QuietOptions(dir / "none")); },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("outside pair.min_length/max_length")));
}

}  // namespace
}  // namespace simslam
