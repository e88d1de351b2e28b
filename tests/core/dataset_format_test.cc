// The dataset format's owner: calibration.yaml written by the emitter reads
// back to the same calibration with the same bytes; manifest.json written by
// WriteDatasetManifest reads back, and checks find missing, resized and
// altered files.
#include "simslam/core/dataset_format.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "simslam/core/fs.h"
#include "simslam/core/hash.h"
#include "test_support.h"

namespace simslam {
namespace {

class DatasetFormatTest : public test::TempDirTest {
 protected:
  // A sequence folder with two files and the manifest generate would write.
  void WriteSequence(const std::string& prefix) const;
};

SequenceCalibration FullCalibration() {
  SequenceCalibration c;
  c.camera.width = 320;
  c.camera.height = 240;
  c.camera.fx = 160.00000000000003;  // needs all 17 digits to read back
  c.camera.fy = 159.5;
  c.camera.cx = 159.5;
  c.camera.cy = 119.5;
  c.camera.distortion = DistortionModel::kRadTan;
  c.camera.coeffs = {0.05, -0.02, 0.001, -0.002, 0.0};
  c.max_range_m = 4.5;
  c.camera_height_m = 0.8;
  c.floor_z_m = -0.01;
  c.has_range = true;
  c.has_depth_sensor = true;
  c.depth_sensor = {{"model", {"kinect_v1"}}, {"min_depth", {"0.4"}}, {"seed", {"18446744073709551615"}}};
  c.rgb_sensor = {{"tone_map", {"true"}},
                  {"vignetting_coefficients", {"0.1", "-0.05"}, true},
                  {"exposure_time", {"0.01"}, false, "s, centred on the timestamp"}};
  return c;
}

TEST_F(DatasetFormatTest, CalibrationRoundTripsThroughTheEmitter) {
  const SequenceCalibration written = FullCalibration();
  const std::string bytes = CalibrationYaml(written);
  EXPECT_EQ(bytes, CalibrationYaml(written));  // determinism
  const SequenceCalibration read = ReadSequenceCalibration(Write("calibration.yaml", bytes));
  EXPECT_EQ(read.camera.width, 320);
  EXPECT_EQ(read.camera.height, 240);
  EXPECT_EQ(read.camera.fx, written.camera.fx);  // shortest round trip: exact
  EXPECT_EQ(read.camera.fy, written.camera.fy);
  EXPECT_EQ(read.camera.cx, written.camera.cx);
  EXPECT_EQ(read.camera.cy, written.camera.cy);
  EXPECT_EQ(read.camera.distortion, DistortionModel::kRadTan);
  EXPECT_EQ(read.camera.coeffs, written.camera.coeffs);
  EXPECT_EQ(read.depth_scale, kTumDepthScale);
  EXPECT_EQ(read.max_range_m, written.max_range_m);
  EXPECT_EQ(read.camera_height_m, written.camera_height_m);
  EXPECT_EQ(read.floor_z_m, written.floor_z_m);
  EXPECT_TRUE(read.has_range);
  EXPECT_TRUE(read.has_depth_sensor);
  EXPECT_EQ(read.depth_sensor, written.depth_sensor);
  EXPECT_EQ(read.rgb_sensor, written.rgb_sensor);
}

TEST_F(DatasetFormatTest, CalibrationBytesAreTheDocumentedLayout) {
  SequenceCalibration c;
  c.camera.width = 4;
  c.camera.height = 3;
  c.camera.fx = c.camera.fy = 2.0;
  c.camera.cx = 1.5;
  c.camera.cy = 1.0;
  c.floor_z_m = 0.0;
  EXPECT_EQ(CalibrationYaml(c),
            "# simslam calibration: intrinsics (OpenCV pinhole, pixel centres at integer coordinates),\n"
            "# depth encoding and the sensor models applied.\n"
            "\n"
            "width: 4\nheight: 3\nfx: 2\nfy: 2\ncx: 1.5\ncy: 1\ndistortion: none\ncoeffs: []\n"
            "depth_scale: 5000  # depth/<t>.png = depth_z [m] * depth_scale, 0 = no measurement\n"
            "depth_kind: depth_z  # distance along the optical axis (ground truth, noise-free)\n"
            "floor_z: 0\n");
}

void DatasetFormatTest::WriteSequence(const std::string& prefix) const {
  nlohmann::ordered_json manifest;
  manifest["format"] = "simslam-dataset";
  manifest["kind"] = "sequence";
  manifest["version"] = "0.1.0";
  manifest["seed"] = 7;
  manifest["trajectory"] = {{"frames", 2}, {"length_m", 1.25}};
  manifest["counts"] = {{"frames", 2}, {"gt_cloud_points", 10}};
  for (const std::string name : {"rgb.txt", "groundtruth.txt"}) {
    const std::string bytes = "# " + name + "\n1.0 x\n";
    Write(prefix + name, bytes);
    manifest["files"][name] = {{"bytes", bytes.size()},
                               {"fnv1a64", HexDigest(Fnv1a64(bytes.data(), bytes.size()))}};
  }
  Write(prefix + "manifest.json", manifest.dump(1));
}

TEST_F(DatasetFormatTest, ManifestReadsAndACompleteFolderChecksClean) {
  WriteSequence("");
  const DatasetManifest manifest = ReadDatasetManifest(dir_.string());
  EXPECT_EQ(manifest.kind, "sequence");
  EXPECT_EQ(manifest.seed, 7u);
  EXPECT_EQ(manifest.frames, 2);
  EXPECT_EQ(manifest.length_m, 1.25);
  EXPECT_EQ(manifest.gt_cloud_points, 10);
  ASSERT_EQ(manifest.files.size(), 2u);
  EXPECT_EQ(manifest.files[0].path, "groundtruth.txt");  // sorted
  EXPECT_TRUE(CheckDataset(dir_.string()).empty());
}

TEST_F(DatasetFormatTest, WrittenManifestReadsBackAndLeavesUnsetKeysOut) {
  DatasetManifest written;
  written.kind = "sequence";
  written.version = "0.1.0";
  written.source = "simslam explore --record";
  written.config_file = "explore.yaml";
  written.config_text = "seed: 3\n";
  written.config_seed = 3;
  written.config_scene_seed = 9;
  written.seed = 3;
  written.scene_name = "apartment";
  written.scene_seed = 9;
  written.scene_hash = "00ff00ff00ff00ff";
  written.scene_triangles = 1234;
  written.frames = 2;
  written.length_m = 0.1 + 0.2;  // not a short decimal: the double must survive
  written.duration_s = 1.0 / 3.0;
  written.camera_height_m = 0.6;
  written.gt_cloud_points = 10;
  for (const std::string name : {"rgb.txt", "groundtruth.txt"}) {
    const std::string bytes = "# " + name + "\n";
    Write(name, bytes);
    written.files.push_back({name, bytes.size(), HexDigest(Fnv1a64(bytes.data(), bytes.size()))});
  }
  std::sort(written.files.begin(), written.files.end(),
            [](const ManifestFile& a, const ManifestFile& b) { return a.path < b.path; });
  WriteDatasetManifest(dir_.string(), written);

  const DatasetManifest read = ReadDatasetManifest(dir_.string());
  EXPECT_EQ(read.kind, written.kind);
  EXPECT_EQ(read.version, written.version);
  EXPECT_EQ(read.source, written.source);
  EXPECT_EQ(read.config_file, written.config_file);
  EXPECT_EQ(read.config_text, written.config_text);
  EXPECT_EQ(read.config_seed, written.config_seed);
  EXPECT_EQ(read.config_scene_seed, written.config_scene_seed);
  EXPECT_EQ(read.config_trajectory_seed, std::nullopt);
  EXPECT_EQ(read.seed, written.seed);
  EXPECT_EQ(read.scene_name, written.scene_name);
  EXPECT_EQ(read.scene_seed, written.scene_seed);
  EXPECT_EQ(read.scene_hash, written.scene_hash);
  EXPECT_EQ(read.scene_triangles, written.scene_triangles);
  EXPECT_EQ(read.frames, written.frames);
  EXPECT_EQ(read.length_m, written.length_m);
  EXPECT_EQ(read.duration_s, written.duration_s);
  EXPECT_EQ(read.camera_height_m, written.camera_height_m);
  EXPECT_EQ(read.gt_cloud_points, written.gt_cloud_points);
  EXPECT_EQ(read.grid_free_cells, std::nullopt);
  ASSERT_EQ(read.files.size(), 2u);
  EXPECT_EQ(read.files[0].path, "groundtruth.txt");
  EXPECT_EQ(read.files[1].fnv1a64, written.files[1].fnv1a64);
  EXPECT_TRUE(CheckDataset(dir_.string()).empty());

  // Parsed independently: unset keys are absent, format comes first and files last.
  const std::string text = ReadFileBytes((dir_ / "manifest.json").string());
  const nlohmann::ordered_json json = nlohmann::ordered_json::parse(text);
  EXPECT_EQ(json.begin().key(), "format");
  EXPECT_EQ(std::prev(json.end()).key(), "files");
  EXPECT_FALSE(json["counts"].contains("grid_free_cells"));
  EXPECT_FALSE(json["config"].contains("trajectory_seed"));
  EXPECT_EQ(json["source"], "simslam explore --record");
}

TEST_F(DatasetFormatTest, TamperedFilesAreOneLineEach) {
  WriteSequence("");
  std::filesystem::remove(dir_ / "rgb.txt");
  Write("groundtruth.txt", "# groundtruth.txt\n2.0 x\n");  // same size, other bytes
  const std::vector<std::string> problems = CheckDataset(dir_.string());
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("groundtruth.txt: content differs"), std::string::npos);
  EXPECT_EQ(problems[1], "rgb.txt: missing");
  EXPECT_TRUE(CheckDataset(dir_.string(), /*hashes=*/false).size() == 1u);  // sizes only: the swap is unseen
  Write("groundtruth.txt", "short\n");
  EXPECT_NE(CheckDataset(dir_.string(), false)[0].find("groundtruth.txt: 6 bytes, the manifest says 24"),
            std::string::npos);
}

TEST_F(DatasetFormatTest, PairChecksBothSequencesAndAnUnfinishedRunSaysResume) {
  std::filesystem::create_directories(dir_ / "first");
  std::filesystem::create_directories(dir_ / "second/.simslam");
  WriteSequence("first/");
  Write("second/.simslam/state.json", "{}");
  nlohmann::json manifest = {
      {"format", "simslam-dataset"}, {"kind", "pair"}, {"files", nlohmann::json::object()}};
  Write("manifest.json", manifest.dump());
  EXPECT_TRUE(IsPairFolder(dir_.string()));
  const std::vector<std::string> problems = CheckDataset(dir_.string());
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("second/manifest.json: missing (generate has not finished"), std::string::npos);
}

TEST_F(DatasetFormatTest, ForeignManifestIsAnInputError) {
  Write("manifest.json", R"({"format": "something-else"})");
  EXPECT_NE(
      test::InputErrorMessage([&] { ReadDatasetManifest(dir_.string()); }).find("not a simslam manifest"),
      std::string::npos);
  EXPECT_NE(test::InputErrorMessage([&] { ReadPairInfo(dir_.string()); }).find("pair.json: missing"),
            std::string::npos);
}

}  // namespace
}  // namespace simslam
