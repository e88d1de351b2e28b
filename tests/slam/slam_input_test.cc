// Bad and unusual input to `simslam slam`: missing, mis-sized and 8-bit
// images, frames out of order, depth all zero, a real-TUM-like folder (no
// associations, no calibration), and the errors that stop a run.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"
#include "simslam/slam/run_slam.h"
#include "slam_fixture.h"
#include "test_support.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 40;

class SlamInputTest : public test::TempDirTest {
 protected:
  // A private copy of the first kFrames frames of the shared sequence.
  std::string CopySequence() {
    static const std::string shared = test::GeneratedSequence(test::HandheldLoopConfig(), kFrames);
    const std::string seq = Path("seq");
    fs::copy(shared, seq, fs::copy_options::recursive);
    frames_ = ReadSequenceFrames(seq);
    return seq;
  }
  RunSlamResult Run(const std::string& seq, RunSlamOptions o = {}) {
    o.seq_dir = seq;
    o.out_dir = Path("run");
    o.progress = false;
    return RunSlam(o);
  }
  nlohmann::json RunJson() const { return nlohmann::json::parse(ReadFileBytes(Path("run/run.json"))); }

  std::vector<SequenceFrame> frames_;
};

TEST_F(SlamInputTest, UnreadableAndMisSizedFramesAreSkippedAndNamed) {
  const std::string seq = CopySequence();
  fs::remove(frames_[10].rgb_path);
  ImageU16 small;
  small.width = 160;
  small.height = 120;
  small.data.assign(160 * 120, 5000);
  WriteImage(frames_[12].depth_path, small);
  ImageRgb8 eight_bit_depth;  // a depth map saved as 8-bit RGB
  eight_bit_depth.width = 320;
  eight_bit_depth.height = 240;
  eight_bit_depth.channels = 3;
  eight_bit_depth.data.assign(320 * 240 * 3, 7);
  WriteImage(frames_[14].depth_path, eight_bit_depth);

  const RunSlamResult r = Run(seq);
  EXPECT_EQ(r.skipped_frames, 3);
  ASSERT_EQ(r.warnings.size(), 3u);
  EXPECT_NE(r.warnings[0].find(frames_[10].rgb_path), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[1].find("160x120 (depth)"), std::string::npos) << r.warnings[1];
  EXPECT_NE(r.warnings[2].find("16-bit single-channel"), std::string::npos) << r.warnings[2];
  EXPECT_EQ(r.summary.tracked_frames, kFrames - 3);
  EXPECT_EQ(RunJson()["frames_skipped"].get<int>(), 3);
  EXPECT_EQ(ReadTumTrajectory(Path("run/trajectory.txt")).size(), static_cast<size_t>(kFrames - 3));
}

TEST_F(SlamInputTest, FramesOutOfOrderAreSkipped) {
  const std::string seq = CopySequence();
  // Swap two lines of associations.txt.
  std::ifstream in(seq + "/associations.txt");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  const size_t first = lines.size() - kFrames;  // after the header comments
  std::swap(lines[first + 20], lines[first + 21]);
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  WriteFileAtomic(seq + "/associations.txt", text);
  const RunSlamResult r = Run(seq);
  EXPECT_EQ(r.skipped_frames, 1);
  EXPECT_NE(r.warnings.at(0).find("is not after the previous frame"), std::string::npos);
}

TEST_F(SlamInputTest, DepthAllZeroNeverInitialisesButWritesEveryOutput) {
  const std::string seq = CopySequence();
  ImageU16 zero;
  zero.width = 320;
  zero.height = 240;
  zero.data.assign(320 * 240, 0);
  for (const SequenceFrame& f : frames_) WriteImage(f.depth_path, zero);
  const RunSlamResult r = Run(seq);
  EXPECT_EQ(r.summary.tracked_frames, 0);
  for (const char* file : {"trajectory.txt", "keyframes.txt", "map.ply", "timing.json", "run.json"}) {
    EXPECT_TRUE(fs::exists(Path(std::string("run/") + file))) << file;
  }
  EXPECT_EQ(RunJson()["tracked_fraction"].get<double>(), 0.0);
}

TEST_F(SlamInputTest, RealTumLayoutWithoutAssociationsOrCalibrationRunsWithCameraFlag) {
  const std::string seq = CopySequence();
  const SequenceCalibration calibration = ReadSequenceCalibration(seq + "/calibration.yaml");
  fs::remove(seq + "/associations.txt");
  fs::remove(seq + "/calibration.yaml");
  EXPECT_NE(test::InputErrorMessage([&] { Run(seq); }).find("--camera"), std::string::npos);
  RunSlamOptions o;
  o.camera = calibration.camera;
  const RunSlamResult r = Run(seq, o);
  EXPECT_EQ(r.summary.tracked_frames, kFrames);
}

TEST_F(SlamInputTest, RunStoppingErrorsAreOneLine) {
  const std::string seq = CopySequence();
  RunSlamOptions mono;
  mono.depth = DepthSource::kMono;
  EXPECT_NE(test::InputErrorMessage([&] { Run(seq, mono); }).find("--depth mono"), std::string::npos);
  EXPECT_NE(test::InputErrorMessage([&] { Run(Path("nowhere")); }).find("not a folder"), std::string::npos);

  // A folder with someone else's files is left alone.
  fs::create_directories(Path("run"));
  Write("run/notes.txt", "mine");
  EXPECT_NE(test::InputErrorMessage([&] { Run(seq); }).find("--force"), std::string::npos);
  EXPECT_EQ(ReadFileBytes(Path("run/notes.txt")), "mine");
  EXPECT_FALSE(fs::exists(Path("run/run.json")));

  const std::string config = Write("slam.yaml", "tracking:\n  min_inliers: 3\n");
  EXPECT_NE(test::InputErrorMessage([&] {
              ParseSlamOptions(ConfigNode::LoadFile(config));
            }).find("slam.yaml:2: tracking: min_inliers must be >= 6"),
            std::string::npos);
  Write("slam.yaml", "tracking:\n  min_inlier: 30\n");
  EXPECT_NE(
      test::InputErrorMessage([&] { ParseSlamOptions(ConfigNode::LoadFile(config)); }).find("min_inlier"),
      std::string::npos);
}

TEST(SlamOptionsTest, ShippedDefaultConfigEqualsTheBuiltInDefaults) {
  const SlamOptions file =
      ParseSlamOptions(ConfigNode::LoadFile(SIMSLAM_SOURCE_DIR "/configs/slam/default.yaml"));
  EXPECT_EQ(SlamOptionsJson(file).dump(2), SlamOptionsJson(SlamOptions{}).dump(2));
}

}  // namespace
}  // namespace simslam
