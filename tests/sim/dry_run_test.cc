// generate --dry-run on a fixed small config: the plan agrees with what
// generate then renders (frames, lengths, the pair's IoU estimate), the
// image has the size its layout gives, estimates are positive and scale
// with the frame count; --frames cutting a closed tour says the loop no
// longer closes. And the rerun after a config that failed before its first
// frame: nothing is left that refuses the fixed config.
#include "simslam/sim/dry_run.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "generate_fixture.h"
#include "simslam/core/image.h"

namespace simslam::testing {
namespace {

// The estimates come from a few sample frames; the totals must be exactly
// frames x per-frame figures (the arithmetic is the test, not the timing).
constexpr double kRelTol = 1e-9;
// Frames per sequence of the test pair: enough for tours from two rooms to
// see a common doorway, few enough to render in a second or two.
constexpr int kPairFrames = 60;

DryRunOptions Options(const TempDir& dir) {
  DryRunOptions options;
  options.plan_dir = dir / "plan";
  options.map_px = 400;
  options.sample_frames = 1;
  options.sample_max_pixels = 40 * 30;
  return options;
}

TEST(DryRunTest, PairPlanMatchesWhatGenerateRenders) {
  TempDir dir;
  std::string text = TestConfigText("pair: {iou_min: 0.01, iou_max: 0.99, attempts: 20}\n");
  const std::string path = WriteConfig(dir, text);
  ConfigOverrides overrides;
  overrides.max_frames = kPairFrames;
  const GenerateConfig config = LoadGenerateConfig(path, overrides);
  const DryRunSummary plan = DryRun(config, Options(dir));

  ASSERT_EQ(plan.sets.size(), 1u);
  const DryRunSet& set = plan.sets[0];
  ASSERT_EQ(set.sequences.size(), 2u);
  EXPECT_EQ(set.rooms.size(), 3u);  // two rooms and the hall
  EXPECT_EQ(plan.frames_total, 2 * kPairFrames);
  EXPECT_TRUE(fs::exists(set.image_path));
  EXPECT_TRUE(fs::exists(dir / "plan/plan.txt"));
  const ImageRgb8 image = ReadImageRgb8(set.image_path);
  EXPECT_EQ(image.width, set.image_width);
  EXPECT_EQ(image.height, set.image_height);
  EXPECT_GE(image.width, 400);  // the map's longest side is map_px, plus margins

  // Estimates: positive, and the totals are frames x per frame.
  EXPECT_GT(plan.bytes_per_frame, 0.0);
  EXPECT_GT(plan.render_s_per_frame, 0.0);
  EXPECT_GT(plan.sensor_s_per_frame, 0.0);  // the test config has Kinect depth and RGB noise
  EXPECT_NEAR(plan.disk_bytes, 2 * kPairFrames * plan.bytes_per_frame + 2 * plan.scene_ply_bytes,
              kRelTol * plan.disk_bytes);
  EXPECT_NEAR(
      plan.time_s,
      2 * kPairFrames *
          (plan.render_s_per_frame + (plan.sensor_s_per_frame + plan.encode_s_per_frame) / plan.threads),
      kRelTol * plan.time_s);
  EXPECT_EQ(plan.sample_width, 40);
  EXPECT_EQ(plan.sample_height, 30);

  // generate plans with the same code: same frames, lengths and estimate.
  const GenerateSummary made = Generate(config, QuietOptions(dir / "pair"));
  ASSERT_EQ(made.pairs.size(), 1u);
  EXPECT_EQ(made.pairs[0].iou_estimate, set.iou_estimate);
  EXPECT_EQ(made.pairs[0].attempt, set.attempt);
  const auto pair = nlohmann::json::parse(ReadFileBytes(dir / "pair/pair.json"));
  for (const DryRunSequence& q : set.sequences) {
    EXPECT_EQ(pair[q.name]["frames"].get<int>(), q.frames) << q.name;
    EXPECT_DOUBLE_EQ(pair[q.name]["length_m"].get<double>(), q.length_m) << q.name;
  }
  // The plan folder is not the dataset: the summary names every cut.
  EXPECT_EQ(set.cut_notes.size(), 2u);
  EXPECT_NE(plan.text.find("--frames 60 keeps 60 of"), std::string::npos) << plan.text;
}

TEST(DryRunTest, FramesCuttingAClosedTourSaysTheLoopNoLongerCloses) {
  TempDir dir;
  std::string text = TestConfigText();
  text.replace(text.find("  type: tour\n"), 13, "  type: tour\n  tour: {close_loop: true}\n");
  const std::string path = WriteConfig(dir, text);
  const DryRunSummary whole = DryRun(LoadGenerateConfig(path), Options(dir));
  ASSERT_EQ(whole.sets[0].sequences.size(), 1u);
  const DryRunSequence& full = whole.sets[0].sequences[0];
  EXPECT_TRUE(full.closes_loop);
  EXPECT_TRUE(whole.sets[0].cut_notes.empty());
  EXPECT_EQ(full.frames, full.planned_frames);

  ConfigOverrides overrides;
  overrides.max_frames = full.frames / 2;
  const DryRunSummary cut = DryRun(LoadGenerateConfig(path, overrides), Options(dir));
  const DryRunSequence& half = cut.sets[0].sequences[0];
  EXPECT_EQ(half.frames, full.frames / 2);
  EXPECT_EQ(half.planned_frames, full.frames);
  EXPECT_FALSE(half.closes_loop);
  ASSERT_EQ(cut.sets[0].cut_notes.size(), 1u);
  EXPECT_NE(cut.sets[0].cut_notes[0].find("the tour's loop no longer closes"), std::string::npos)
      << cut.sets[0].cut_notes[0];
  EXPECT_LT(half.length_m, full.length_m);
}

// Regression: a generate that failed on a bad config left .simslam/state.json
// behind, and the fixed config was then refused as "a different config".
TEST(GenerateRerunTest, ConfigThatFailedBeforeItsFirstFrameLeavesNothingBehind) {
  TempDir dir;
  std::string bad = TestConfigText();
  bad.replace(bad.find("  type: tour\n"), 13, "  type: tour\n  tour: {start_room: attic}\n");
  const std::string out = dir / "out";
  ConfigOverrides overrides;
  overrides.max_frames = 4;
  EXPECT_THROW(Generate(LoadGenerateConfig(WriteConfig(dir, bad, "bad.yaml"), overrides), QuietOptions(out)),
               InputError);
  EXPECT_FALSE(fs::exists(out));
  fs::create_directories(out);  // an empty folder the user made stays, and stays empty
  EXPECT_THROW(Generate(LoadGenerateConfig(WriteConfig(dir, bad, "bad.yaml"), overrides), QuietOptions(out)),
               InputError);
  EXPECT_TRUE(fs::is_directory(out));
  EXPECT_TRUE(fs::is_empty(out));

  const std::string good = WriteConfig(dir, TestConfigText(), "good.yaml");
  EXPECT_NO_THROW(Generate(LoadGenerateConfig(good, overrides), QuietOptions(out)));
  EXPECT_TRUE(fs::exists(fs::path(out) / "manifest.json"));
}

TEST(GenerateRerunTest, StateWithoutFramesFromAnOlderRunDoesNotBlock) {
  TempDir dir;
  const std::string out = dir / "out";
  WriteFileAtomic((fs::path(out) / ".simslam/state.json").string(), "{\"config_hash\": \"old\"}\n");
  ConfigOverrides overrides;
  overrides.max_frames = 4;
  const std::string good = WriteConfig(dir, TestConfigText(), "good.yaml");
  EXPECT_NO_THROW(Generate(LoadGenerateConfig(good, overrides), QuietOptions(out)));
  EXPECT_TRUE(fs::exists(fs::path(out) / "manifest.json"));
}

TEST(GenerateRerunTest, FramesFromAnotherConfigAreRefusedWithWhatToDo) {
  TempDir dir;
  const std::string out = dir / "out";
  ConfigOverrides overrides;
  overrides.max_frames = 4;
  GenerateOptions options = QuietOptions(out);
  options.stop_after_frames = 2;  // an interrupted run: frames on disk, no manifest
  Generate(LoadGenerateConfig(WriteConfig(dir, TestConfigText(), "a.yaml"), overrides), options);
  const std::string other = WriteConfig(dir, TestConfigText(), "b.yaml");
  overrides.max_frames = 3;  // a different frame count: a different dataset
  try {
    Generate(LoadGenerateConfig(other, overrides), QuietOptions(out));
    FAIL() << "mixed two configs' frames";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("different config"), std::string::npos) << what;
    EXPECT_NE(what.find("--resume"), std::string::npos) << what;
    EXPECT_NE(what.find("--force"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace simslam::testing
