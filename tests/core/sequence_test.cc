// TUM-layout sequence reading: associations, the associate.py fallback and
// calibration.yaml.
#include "simslam/core/sequence.h"

#include <gtest/gtest.h>

#include "simslam/core/tum.h"
#include "test_support.h"

namespace simslam {
namespace {

using SequenceTest = test::TempDirTest;

TEST_F(SequenceTest, ReadsAssociationsInFileOrder) {
  Write("associations.txt",
        "# t_rgb rgb t_depth depth\n"
        "1305031102.175304 rgb/a.png 1305031102.160407 depth/a.png\n"
        "1305031102.211214 rgb/b.png 1305031102.226738 depth/b.png\n");
  const std::vector<SequenceFrame> frames = ReadSequenceFrames(dir_.string());
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].t_rgb_ns, 1305031102175304000);
  EXPECT_EQ(frames[0].t_depth_ns, 1305031102160407000);
  EXPECT_EQ(frames[1].rgb_path, (dir_ / "rgb/b.png").string());
  EXPECT_EQ(frames[1].depth_path, (dir_ / "depth/b.png").string());
}

TEST_F(SequenceTest, AssociatesRgbAndDepthListsLikeAssociatePy) {
  // TUM fr1-like stamps: depth runs ahead by 5-15 ms, one depth frame has no
  // RGB partner, one RGB frame is farther than 20 ms from any depth.
  Write("rgb.txt", "# rgb\n10.000 rgb/0.png\n10.033 rgb/1.png\n10.066 rgb/2.png\n10.200 rgb/3.png\n");
  Write("depth.txt",
        "# depth\n9.990 depth/0.png\n10.028 depth/1.png\n10.040 depth/x.png\n10.070 depth/2.png\n");
  const std::vector<SequenceFrame> frames = ReadSequenceFrames(dir_.string());
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].depth_path, (dir_ / "depth/0.png").string());
  EXPECT_EQ(frames[1].depth_path, (dir_ / "depth/1.png").string());  // 5 ms beats x's 7 ms
  EXPECT_EQ(frames[2].depth_path, (dir_ / "depth/2.png").string());
  EXPECT_EQ(frames[2].t_rgb_ns, SecondsToNs(10.066));
}

TEST_F(SequenceTest, MissingListsAndBadLinesAreOneLineErrors) {
  EXPECT_NE(
      test::InputErrorMessage([&] { ReadSequenceFrames(dir_.string()); }).find("not a TUM RGB-D sequence"),
      std::string::npos);
  Write("associations.txt", "1.0 rgb/a.png 1.0\n");
  EXPECT_NE(test::InputErrorMessage([&] { ReadSequenceFrames(dir_.string()); }).find("associations.txt:1:"),
            std::string::npos);
  Write("associations.txt", "one rgb/a.png 1.0 depth/a.png\n");
  EXPECT_NE(test::InputErrorMessage([&] {
              ReadSequenceFrames(dir_.string());
            }).find("timestamp 'one' is not a number of seconds"),
            std::string::npos);
}

// Regression (issue 16): rgb.txt / depth.txt in ROS nanoseconds aborted `slam`
// in an internal check; they are read exactly and associated as seconds would be.
TEST_F(SequenceTest, NanosecondListsAreReadAndAssociated) {
  Write("rgb.txt", "1403636579763555584 rgb/0.png\n1403636579813555456 rgb/1.png\n");
  Write("depth.txt", "1403636579768555584 depth/0.png\n1403636579818555456 depth/1.png\n");
  const std::vector<SequenceFrame> frames = ReadSequenceFrames(dir_.string());
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].t_rgb_ns, 1403636579813555456);
  EXPECT_EQ(frames[1].t_depth_ns, 1403636579818555456);
  Write("associations.txt", "1403636579763555584 rgb/0.png 9300000000.25 depth/0.png\n");
  EXPECT_NE(test::InputErrorMessage([&] {
              ReadSequenceFrames(dir_.string());
            }).find("associations.txt:1: timestamp '9300000000.25' is not an integer number of nanoseconds"),
            std::string::npos);
}

TEST_F(SequenceTest, FindsTheSequencesOfPairsAndSetsOfPairs) {
  for (const char* seq : {"set_001/second", "set_000/first", "set_000/second", "set_001/first"}) {
    std::filesystem::create_directories(dir_ / seq);
    Write(std::string(seq) + "/rgb.txt", "# rgb\n");
  }
  std::filesystem::create_directories(dir_ / ".simslam/first");
  Write(".simslam/first/rgb.txt", "# work folder, not a sequence\n");
  EXPECT_EQ(FindSequenceFolders(dir_.string()),
            (std::vector<std::string>{"set_000/first", "set_000/second", "set_001/first", "set_001/second"}));
  EXPECT_EQ(FindSequenceFolders((dir_ / "set_000/first").string()), std::vector<std::string>{""});
  EXPECT_TRUE(FindSequenceFolders((dir_ / "nowhere").string()).empty());
}

TEST_F(SequenceTest, CalibrationReadsOptionalHeightAndRange) {
  const std::string path = Write("calibration.yaml",
                                 "width: 320\nheight: 240\nfx: 160\nfy: 160\ncx: 159.5\ncy: 119.5\n"
                                 "camera_height: 0.55\nmax_range: 4.5\n");
  const SequenceCalibration c = ReadSequenceCalibration(path);
  EXPECT_EQ(c.camera.width, 320);
  EXPECT_DOUBLE_EQ(c.camera_height_m.value(), 0.55);
  EXPECT_DOUBLE_EQ(c.max_range_m.value(), 4.5);
  EXPECT_DOUBLE_EQ(c.depth_scale, 5000.0);
  Write("calibration.yaml",
        "width: 320\nheight: 240\nfx: 160\nfy: 160\ncx: 159.5\ncy: 119.5\ncamera_height: -1\n");
  EXPECT_NE(
      test::InputErrorMessage([&] { ReadSequenceCalibration(path); }).find(":7: camera_height: must be > 0"),
      std::string::npos);
}

}  // namespace
}  // namespace simslam
