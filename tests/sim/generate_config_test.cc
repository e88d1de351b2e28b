// The generate config: known values come through, bad input fails with
// file:line: key: problem, and --seed reaches scene and trajectory alike.
#include "simslam/sim/generate_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "generate_fixture.h"

namespace simslam {
namespace {

using ::testing::HasSubstr;
using namespace simslam::testing;

GenerateConfig Load(const TempDir& dir, const std::string& text, const ConfigOverrides& overrides = {}) {
  return LoadGenerateConfig(WriteConfig(dir, text), overrides);
}

std::string ErrorOf(const std::string& text) {
  TempDir dir;
  const std::string error = InputErrorOf([&] { Load(dir, text); });
  // Messages name the file by its path; compare from the file name on.
  const size_t at = error.find("gen.yaml");
  return at == std::string::npos ? error : error.substr(at);
}

TEST(GenerateConfigTest, KnownValuesComeThrough) {
  TempDir dir;
  const GenerateConfig config =
      Load(dir, TestConfigText("pair: {iou_min: 0.1, iou_max: 0.5, attempts: 3}\n"));
  EXPECT_EQ(config.camera.width, 80);
  EXPECT_DOUBLE_EQ(config.camera.fx, 40.0 / std::tan(40.0 * std::numbers::pi / 180.0));
  EXPECT_EQ(config.render.samples_per_pixel, 1);  // preset fast
  EXPECT_EQ(config.sensor.depth.model, "kinect_v1");
  EXPECT_TRUE(config.sensor.rgb.noise.enabled);
  EXPECT_DOUBLE_EQ(config.sensor.rgb.noise.shot_gain, 0.001);
  EXPECT_TRUE(config.output.normals);
  EXPECT_DOUBLE_EQ(config.output.gt_cloud_voxel, 0.01);
  EXPECT_EQ(config.seed, 11u);
  EXPECT_EQ(config.scene_seed, 4u);
  EXPECT_TRUE(config.pair.enabled);
  EXPECT_EQ(config.pair.attempts, 3);
}

TEST(GenerateConfigTest, SeedOverrideReachesSceneTrajectoryAndGenerator) {
  TempDir dir;
  ConfigOverrides overrides;
  overrides.seed = 9;
  const GenerateConfig config = Load(dir, TestConfigText(), overrides);
  EXPECT_EQ(config.seed, 9u);
  EXPECT_EQ(config.scene_seed, 9u);
  EXPECT_EQ(config.trajectory.seed, 9u);
  // The patched scene is the scene a config with seed: 9 describes.
  std::string text = TestConfigText();
  text.replace(text.find("seed: 4"), 7, "seed: 9");
  const GenerateConfig nine = Load(dir, text);
  EXPECT_EQ(BuildScene(config, config.scene_seed).Hash(), BuildScene(nine, 9).Hash());
  EXPECT_NE(BuildScene(config, 4).Hash(), BuildScene(nine, 9).Hash());
}

TEST(GenerateConfigTest, SeedOverrideAddsTheKeyWhenTheSceneHasNone) {
  TempDir dir;
  std::string text = TestConfigText();
  text.erase(text.find("  seed: 4\n"), 10);
  const GenerateConfig config = Load(dir, text);
  EXPECT_EQ(config.scene_seed, 1u);  // ProceduralOptions' default
  std::string with_seed = TestConfigText();
  with_seed.replace(with_seed.find("seed: 4"), 7, "seed: 5");
  EXPECT_EQ(BuildScene(config, 5).Hash(), BuildScene(Load(dir, with_seed), 5).Hash());
}

TEST(GenerateConfigTest, BadInputNamesFileLineAndKey) {
  EXPECT_EQ(ErrorOf(TestConfigText("colour: red\n")), "gen.yaml:18: colour: unknown key");
  EXPECT_EQ(ErrorOf("scene: {type: procedural}\ncamera: {width: 80, height: 60, hfov_deg: 80}\n"),
            "gen.yaml:1: missing required key 'trajectory'");
  std::string text = TestConfigText();
  text.replace(text.find("max_speed: 0.6"), 14, "max_speed: 0");
  EXPECT_EQ(ErrorOf(text), "gen.yaml:10: trajectory.max_speed: 0 is outside (0, 100] m/s");
  EXPECT_EQ(ErrorOf(TestConfigText("pair: {iou_min: 0.7, iou_max: 0.2}\n")),
            "gen.yaml:18: pair.iou_max: need 0 <= iou_min <= iou_max <= 1");
  text = TestConfigText();
  text.replace(text.find("hfov_deg: 80"), 12, "hfov_deg: 80, fx: 50");
  EXPECT_THAT(ErrorOf(text), HasSubstr("camera.fx: give hfov_deg or fx/fy/cx/cy, not both"));
  text = TestConfigText();
  text.replace(text.find("{model: kinect_v1}"), 18, "{model: icl_nuim, axial_base: 1}");
  EXPECT_THAT(ErrorOf(text), HasSubstr("sensor.depth.axial_base: only allowed with model: kinect_v1"));
  text = TestConfigText();
  text.replace(text.find("output: {"), 9, "output: {grid_height_band: [1, 0.5], ");
  EXPECT_THAT(ErrorOf(text), HasSubstr("output.grid_height_band: need [min, max] with min < max"));
  text = TestConfigText();
  text.replace(text.find("type: tour"), 10, "type: waypoints\n  waypoints: [[1, 1, 1], [2, 1, 1]]");
  EXPECT_THAT(ErrorOf(text + "pair: {}\n"),
              HasSubstr("pair: varying the trajectories needs trajectory type tour"));
}

TEST(GenerateConfigTest, ShutterKeysComeThroughAndBadOnesNameTheirLine) {
  TempDir dir;
  std::string text = TestConfigText();
  text.replace(text.find("{noise: {shot_gain: 0.001}}"), 27,
               "{motion_blur: {exposure_time: 0.02, samples: 5}, rolling_shutter: {readout_time: 0.03}}");
  const GenerateConfig config = Load(dir, text);
  EXPECT_DOUBLE_EQ(config.sensor.shutter.exposure_time, 0.02);
  EXPECT_EQ(config.sensor.shutter.motion_blur.samples, 5);
  EXPECT_DOUBLE_EQ(config.sensor.shutter.readout_time, 0.03);
  EXPECT_EQ(config.sensor.shutter.rolling_shutter.time_samples, RollingShutterOptions{}.time_samples);
  EXPECT_FALSE(config.sensor.rgb_enabled());  // the shutter is part of rendering, not the post-render chain

  const auto with_rgb = [](const std::string& rgb) {
    std::string t = TestConfigText();
    return t.replace(t.find("{noise: {shot_gain: 0.001}}"), 27, rgb);
  };
  EXPECT_EQ(ErrorOf(with_rgb("{motion_blur: {exposure_time: -0.01}}")),
            "gen.yaml:15: sensor.rgb.motion_blur.exposure_time: must be >= 0 (seconds)");
  EXPECT_EQ(ErrorOf(with_rgb("{motion_blur: {exposure_time: 0.01, samples: 0}}")),
            "gen.yaml:15: sensor.rgb.motion_blur.samples: must be in [1, 1024]");
  EXPECT_EQ(ErrorOf(with_rgb("{motion_blur: {samples: 4}}")),
            "gen.yaml:15: sensor.rgb.motion_blur: missing required key 'exposure_time'");
  // rate_hz 10: a readout of 0.5 s is longer than a frame (milliseconds meant?).
  EXPECT_EQ(ErrorOf(with_rgb("{rolling_shutter: {readout_time: 0.5}}")),
            "gen.yaml:15: sensor.rgb.rolling_shutter.readout_time: must be <= the frame interval 1 / "
            "rate_hz = 0.1 s");
  EXPECT_EQ(ErrorOf(with_rgb("{rolling_shutter: {readout_time: 0.01, time_samples: 1}}")),
            "gen.yaml:15: sensor.rgb.rolling_shutter.time_samples: must be in [2, 1024]");
}

TEST(GenerateConfigTest, ShippedConfigsLoad) {
  for (const char* name : {"demo_pair.yaml", "maomaps_like.yaml", "icl_like.yaml", "demo_sequence.yaml"}) {
    const GenerateConfig config = LoadGenerateConfig(std::string(SIMSLAM_SOURCE_DIR) + "/configs/" + name);
    std::string why;
    EXPECT_TRUE(config.IsValid(&why)) << name << ": " << why;
  }
}

}  // namespace
}  // namespace simslam
