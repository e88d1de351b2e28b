// `simslam info`: the summary says what the manifests hold, a complete
// dataset checks clean, and a tampered one lists each problem on one line.
#include "simslam/dataset/info.h"

#include <gtest/gtest.h>

#include "simslam/dataset/dataset_reader.h"
#include "test_support.h"
#include "tiny_dataset.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

class InfoTest : public test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    test::WriteTinyPair(dir_ / "pair");
  }
};

TEST_F(InfoTest, CompletePairSummary) {
  const InfoReport report = InspectDataset(Path("pair"));
  EXPECT_TRUE(report.complete());
  const std::string& t = report.text;
  for (const char* expected :
       {"simslam MAOMaps-like pair",
        "IoU 0.420 of observed floor cells at 0.1 m (estimate 0.400, wanted [0.20, 0.60]: in range), attempt "
        "2",
        "merged GT cloud 8 points", "first/:", "second/:", "seed 42; scene 'tiny' (seed 3), 12 triangles",
        "frames: 4 at 10 Hz over 0.30 s", "frames: 3 at 10 Hz over 0.20 s", "camera height 0.80 m",
        "camera: 8x6, fx 4.000000000000001 fy 4.5 cx 3.5 cy 2.5, distortion radtan",
        "depth_sensor/ depth_z from the sensor model (max range 4.5 m)",
        "depth sensor model: model kinect_v1, max_depth 4.5", "GT cloud: 5 points",
        "complete: every file the manifests list is present with its size and FNV-1a hash"}) {
    EXPECT_NE(t.find(expected), std::string::npos) << "missing: " << expected << "\n" << t;
  }
}

TEST_F(InfoTest, TamperedAndIncompleteFoldersListEachProblem) {
  fs::remove(dir_ / "pair/first/rgb/0.100000.png");
  Write("pair/second/groundtruth.txt", "# replaced\n");
  {
    // Same size, other bytes: only the hash sees it.
    const std::string path = Path("pair/second/rgb.txt");
    std::string bytes = ReadFileBytes(path);
    bytes[bytes.size() - 2] ^= 1;
    Write("pair/second/rgb.txt", bytes);
  }
  const InfoReport report = InspectDataset(Path("pair"));
  ASSERT_EQ(report.problems.size(), 3u) << report.text;
  EXPECT_EQ(report.problems[0], "first/rgb/0.100000.png: missing");
  EXPECT_NE(report.problems[1].find("second/groundtruth.txt: 11 bytes, the manifest says"),
            std::string::npos);
  EXPECT_NE(report.problems[2].find("second/rgb.txt: content differs from the manifest"), std::string::npos);
  EXPECT_NE(report.text.find("INCOMPLETE: 3 problems"), std::string::npos);
  InfoOptions sizes_only;
  sizes_only.hashes = false;
  EXPECT_EQ(InspectDataset(Path("pair"), sizes_only).problems.size(), 2u);
  // The readers of every other command refuse it with one line naming the first problem.
  EXPECT_NE(test::InputErrorMessage([&] {
              ReadDataset(Path("pair"));
            }).find("incomplete dataset: first/rgb/0.100000.png: missing (and 1 more)"),
            std::string::npos);
}

TEST_F(InfoTest, AnUnfinishedGenerateIsIncompleteNotACrash) {
  fs::remove(dir_ / "pair/second/manifest.json");
  fs::create_directories(dir_ / "pair/second/.simslam");
  Write("pair/second/.simslam/state.json", "{}");
  const InfoReport report = InspectDataset(Path("pair"));
  ASSERT_FALSE(report.complete());
  EXPECT_EQ(report.problems[0], "second/manifest.json: missing");  // the pair's manifest lists it
  EXPECT_NE(report.problems[1].find("generate has not finished: rerun it with --resume"), std::string::npos);
  EXPECT_NE(report.text.find("second/manifest.json: missing"),
            std::string::npos);  // the block says why it is short
  EXPECT_NE(test::InputErrorMessage([&] { InspectDataset(Path("nowhere")); }).find("not a folder"),
            std::string::npos);
}

}  // namespace
}  // namespace simslam
