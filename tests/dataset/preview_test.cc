// `simslam preview`: the contact sheet's size follows from tiles, columns
// and tile width, its depth half is the colour map of the known depth, and
// the video (mp4v through OpenCV's FFmpeg backend) has every frame.
#include "simslam/dataset/preview.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "test_support.h"
#include "tiny_dataset.h"

namespace simslam {
namespace {

class PreviewTest : public test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    test::WriteTinyPair(dir_ / "pair");
  }
};

TEST_F(PreviewTest, ContactSheetLayout) {
  PreviewOptions options;
  options.png = Path("sheet.png");
  options.tiles = 3;
  options.columns = 2;
  options.tile_width = 80;  // 8x6 frames -> 80x60 halves
  const PreviewSummary summary = WritePreview(Path("pair"), options);
  // Per sequence: 3 tiles in 2 columns = 2 rows of (18 px label + 60 px); 2 sequences.
  EXPECT_EQ(summary.sheet_width, 2 * 160);
  EXPECT_EQ(summary.sheet_height, 2 * 2 * (18 + 60));
  const cv::Mat sheet = cv::imread(options.png, cv::IMREAD_COLOR);
  ASSERT_EQ(sheet.cols, summary.sheet_width);
  ASSERT_EQ(sheet.rows, summary.sheet_height);
  // Pixel (0, 0) has no depth: black in the depth half; others are coloured.
  EXPECT_EQ(sheet.at<cv::Vec3b>(18 + 2, 80 + 2), cv::Vec3b(0, 0, 0));
  EXPECT_NE(sheet.at<cv::Vec3b>(18 + 30, 80 + 40), cv::Vec3b(0, 0, 0));
  // The largest depth sampled is the far end of the map (0.5 + 7 * 0.123457 + 5 * 0.31 + 0.03 m).
  EXPECT_NEAR(summary.max_depth_m, 2.944, 1e-3);
}

TEST_F(PreviewTest, VideoHasEveryFrame) {
  PreviewOptions options;
  options.mp4 = Path("preview.mp4");
  options.tile_width = 64;
  const PreviewSummary summary = WritePreview(Path("pair"), options);
  EXPECT_EQ(summary.video_frames, 7);  // 4 + 3
  cv::VideoCapture video(options.mp4);
  ASSERT_TRUE(video.isOpened());
  int frames = 0;
  for (cv::Mat frame; video.read(frame);) {
    EXPECT_EQ(frame.cols, 128);
    EXPECT_EQ(frame.rows, 48);
    ++frames;
  }
  EXPECT_EQ(frames, 7);
  EXPECT_NEAR(video.get(cv::CAP_PROP_FPS), 10.0, 1e-6);
}

TEST_F(PreviewTest, NeedsAnOutput) {
  EXPECT_NE(test::InputErrorMessage([&] { WritePreview(Path("pair"), PreviewOptions()); }).find("--out"),
            std::string::npos);
}

}  // namespace
}  // namespace simslam
