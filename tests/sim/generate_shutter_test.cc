// Motion blur and rolling shutter through `simslam generate`: a blurred
// sequence has softer images than the same sequence without, keeps the
// exact ground truth of the sharp one, is byte-identical run to run, and
// records the shutter in calibration.yaml.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include "generate_fixture.h"
#include "simslam/core/image.h"
#include "simslam/sim/generate.h"

namespace simslam {
namespace {

using ::testing::IsEmpty;
using namespace simslam::testing;

// A 0.1 s exposure (one frame interval at 10 Hz) of the robot's tour
// smears the 80x60 images: the mean gradient falls by ~20 % (9.2 -> 7.3
// grey levels per pixel; frames at rest at the ends stay sharp). The fast
// preset has no sampling noise, so half that drop is a clear margin.
constexpr double kMaxBlurredGradientRatio = 0.9;

// The fixture's tour with no sensor noise (noise would add gradient of its
// own) and the given sensor.rgb map; "" = no sensor models at all.
std::string ShutterConfig(const std::string& rgb) {
  std::string text = TestConfigText();
  const std::string sensor = "sensor:\n  depth: {model: kinect_v1}\n  rgb: {noise: {shot_gain: 0.001}}\n";
  const size_t at = text.find(sensor);
  SIMSLAM_CHECK(at != std::string::npos);
  return text.replace(at, sensor.size(), rgb.empty() ? "" : "sensor:\n  rgb: " + rgb + "\n");
}

// Mean central-difference gradient magnitude of the grey (channel mean)
// images of rgb/, over every frame.
double MeanGradient(const std::string& dir) {
  std::istringstream list(ReadFileBytes(dir + "/rgb.txt"));
  double sum = 0.0;
  long count = 0;
  for (std::string line; std::getline(list, line);) {
    if (line.empty() || line[0] == '#') continue;
    const ImageRgb8 rgb = ReadImageRgb8(dir + "/" + line.substr(line.find(' ') + 1));
    const auto grey = [&](int x, int y) {
      return (rgb.at(x, y, 0) + rgb.at(x, y, 1) + rgb.at(x, y, 2)) / 3.0;
    };
    for (int y = 1; y + 1 < rgb.height; ++y) {
      for (int x = 1; x + 1 < rgb.width; ++x) {
        sum += 0.5 * std::hypot(grey(x + 1, y) - grey(x - 1, y), grey(x, y + 1) - grey(x, y - 1));
        ++count;
      }
    }
  }
  return sum / static_cast<double>(count);
}

class GenerateShutterTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    Run("", "sharp");
    Run("{motion_blur: {exposure_time: 0.1, samples: 8}}", "blurred");
  }
  static void TearDownTestSuite() { delete dir_; }

  static void Run(const std::string& rgb, const std::string& out) {
    ConfigOverrides overrides;
    overrides.max_frames = kTestFrames;
    // One config path for all: the manifest records the file's name.
    const GenerateConfig config = LoadGenerateConfig(WriteConfig(*dir_, ShutterConfig(rgb)), overrides);
    Generate(config, QuietOptions(*dir_ / out));
  }
  static std::string Out(const std::string& name) { return *dir_ / name; }

  static TempDir* dir_;
};
TempDir* GenerateShutterTest::dir_ = nullptr;

TEST_F(GenerateShutterTest, MotionBlurSoftensTheImages) {
  const double sharp = MeanGradient(Out("sharp"));
  const double blurred = MeanGradient(Out("blurred"));
  RecordProperty("mean_gradient_sharp", std::to_string(sharp));
  RecordProperty("mean_gradient_blurred", std::to_string(blurred));
  EXPECT_LT(blurred, kMaxBlurredGradientRatio * sharp) << "sharp " << sharp << ", blurred " << blurred;
}

// Files under `folder`/ of a dataset, relative path -> bytes.
std::map<std::string, std::string> FolderFiles(const std::string& dir, const std::string& folder) {
  std::map<std::string, std::string> files;
  for (const auto& [name, bytes] : FolderBytes(dir)) {
    if (name.starts_with(folder + "/")) files[name] = bytes;
  }
  return files;
}

// Ground truth is rendered at the timestamp, the middle of the exposure, so
// it is the sharp sequence's to the byte; the images are not.
void ExpectSameGroundTruthOtherImages(const std::string& sharp, const std::string& other) {
  for (const char* folder : {"depth", "range", "normals", "instance"}) {
    const auto files = FolderFiles(sharp, folder);
    EXPECT_EQ(files.size(), static_cast<size_t>(kTestFrames)) << folder;
    EXPECT_TRUE(files == FolderFiles(other, folder)) << folder;
  }
  for (const char* file : {"groundtruth.txt", "gt_grid.pgm"}) {
    EXPECT_EQ(ReadFileBytes(sharp + "/" + file), ReadFileBytes(other + "/" + file)) << file;
  }
  const auto sharp_rgb = FolderFiles(sharp, "rgb"), other_rgb = FolderFiles(other, "rgb");
  int differ = 0;
  for (const auto& [name, bytes] : sharp_rgb) differ += other_rgb.at(name) != bytes;
  EXPECT_GT(differ, kTestFrames / 2);
}

TEST_F(GenerateShutterTest, MotionBlurKeepsTheSharpGroundTruth) {
  ExpectSameGroundTruthOtherImages(Out("sharp"), Out("blurred"));
}

TEST_F(GenerateShutterTest, MotionBlurIsDeterministic) {
  Run("{motion_blur: {exposure_time: 0.1, samples: 8}}", "blurred_again");
  EXPECT_THAT(Differences(Out("blurred"), Out("blurred_again")), IsEmpty());
}

TEST_F(GenerateShutterTest, CalibrationRecordsTheShutterAndNoMaxRangeWithoutADepthSensor) {
  const YAML::Node blurred = YAML::LoadFile(Out("blurred") + "/calibration.yaml");
  EXPECT_TRUE(blurred["rgb_sensor"]["motion_blur"].as<bool>());
  EXPECT_EQ(blurred["rgb_sensor"]["exposure_time"].as<double>(), 0.1);
  EXPECT_EQ(blurred["rgb_sensor"]["motion_blur_samples"].as<int>(), 8);
  EXPECT_FALSE(blurred["rgb_sensor"]["rolling_shutter"].as<bool>());
  // Exact depth has no range limit to report (eval then uses its default).
  EXPECT_FALSE(blurred["max_range"]);
}

TEST_F(GenerateShutterTest, RollingShutterWithBlurKeepsGlobalShutterGroundTruth) {
  Run("{motion_blur: {exposure_time: 0.02, samples: 3},"
      " rolling_shutter: {readout_time: 0.05, time_samples: 4}}",
      "rolling");
  ExpectSameGroundTruthOtherImages(Out("sharp"), Out("rolling"));
  const YAML::Node calibration = YAML::LoadFile(Out("rolling") + "/calibration.yaml");
  EXPECT_TRUE(calibration["rgb_sensor"]["rolling_shutter"].as<bool>());
  EXPECT_EQ(calibration["rgb_sensor"]["readout_time"].as<double>(), 0.05);
  EXPECT_EQ(calibration["rgb_sensor"]["rolling_shutter_time_samples"].as<int>(), 4);
}

}  // namespace
}  // namespace simslam
