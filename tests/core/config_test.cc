// Tests for config loading: typed access and the exact "file:line: key:
// problem" messages users see for bad configs.
#include "simslam/core/config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "simslam/core/error.h"

namespace simslam {
namespace {

// The InputError message `f` throws; any other exception fails the test.
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

ConfigNode Load(const std::string& text) { return ConfigNode::LoadString(text, "cfg.yaml"); }

class ConfigFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::path(::testing::TempDir()) / ("simslam_config_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_ / "configs");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path dir_;
};

TEST(Config, ReadsTypedValues) {
  const ConfigNode root = Load(
      "camera:\n"
      "  fx: 525.5\n"
      "  width: 640\n"
      "  name: kinect\n"
      "  rgb: true\n"
      "  position: [1, 2.5, -3]\n"
      "seed: 18446744073709551615\n");
  const ConfigNode camera = root["camera"];
  EXPECT_EQ(camera.Require<double>("fx"), 525.5);
  EXPECT_EQ(camera.Require<int>("width"), 640);
  EXPECT_EQ(camera.Require<std::string>("name"), "kinect");
  EXPECT_TRUE(camera.Require<bool>("rgb"));
  EXPECT_EQ(camera.Require<Eigen::Vector3d>("position"), Eigen::Vector3d(1.0, 2.5, -3.0));
  EXPECT_EQ(root.Require<uint64_t>("seed"), 18446744073709551615ull);
  EXPECT_EQ(camera.Get<double>("fy", 500.0), 500.0);
  EXPECT_EQ(camera.path(), "camera");
  EXPECT_EQ(camera["fx"].path(), "camera.fx");
  EXPECT_EQ(camera["fx"].Location(), "cfg.yaml:2");
}

TEST(Config, MissingRequiredKeyNamesFileLineAndKey) {
  const ConfigNode root = Load(
      "seed: 1\n"
      "camera:\n"
      "  fx: 525\n");
  EXPECT_EQ(ErrorOf([&] { root["camera"].Require<double>("fy"); }),
            "cfg.yaml:3: camera: missing required key 'fy'");
  EXPECT_EQ(ErrorOf([&] { root.Require<int>("frames"); }), "cfg.yaml:1: missing required key 'frames'");
}

TEST(Config, WrongTypeNamesTheLineOfTheValue) {
  const ConfigNode root = Load(
      "seed: 1\n"
      "camera:\n"
      "  fx: abc\n"
      "  width: 3.5\n"
      "  height: -1\n");
  const ConfigNode camera = root["camera"];
  EXPECT_EQ(ErrorOf([&] { camera.Require<double>("fx"); }),
            "cfg.yaml:3: camera.fx: expected a number, got 'abc'");
  EXPECT_EQ(ErrorOf([&] { camera.Require<int>("width"); }),
            "cfg.yaml:4: camera.width: expected an integer, got '3.5'");
  EXPECT_EQ(ErrorOf([&] { camera.Require<uint64_t>("height"); }),
            "cfg.yaml:5: camera.height: expected a non-negative integer, got '-1'");
  EXPECT_EQ(ErrorOf([&] { root.Require<std::vector<double>>("camera"); }),
            "cfg.yaml:3: camera: expected a list of numbers");
}

TEST(Config, ListErrorsNameTheElement) {
  const ConfigNode root = Load(
      "pair: [1, 2]\n"
      "k:\n"
      "  - 1\n"
      "  - 2\n"
      "  - x\n");
  EXPECT_EQ(ErrorOf([&] { root.Require<std::vector<double>>("k"); }),
            "cfg.yaml:5: k[2]: expected a number, got 'x'");
  EXPECT_EQ(ErrorOf([&] { root.Require<Eigen::Vector3d>("pair"); }),
            "cfg.yaml:1: pair: expected a list of 3 numbers, got 2");
  EXPECT_EQ(ErrorOf([&] { root["k"][3]; }), "cfg.yaml:3: k: index 3 out of range");
}

TEST(Config, UnknownKeySuggestsTheClosestAllowedKey) {
  const ConfigNode root = Load(
      "camera:\n"
      "  fx: 525\n"
      "  fxx: 1\n");
  EXPECT_EQ(ErrorOf([&] {
              root["camera"].ExpectKeys({"fx", "fy", "cx", "cy"});
            }),
            "cfg.yaml:3: camera.fxx: unknown key (did you mean 'fx'?)");
  // No suggestion when nothing allowed is a near miss.
  EXPECT_EQ(ErrorOf([&] { root.ExpectKeys({"scene", "trajectory"}); }), "cfg.yaml:1: camera: unknown key");
  EXPECT_EQ(ErrorOf([&] { root.ExpectKeys({"camera"}); }), "no error");
}

// Regression: yaml-cpp kept the first of two equal keys and dropped the
// second without a word.
TEST(Config, DuplicateKeyIsAnError) {
  const ConfigNode root = Load(
      "camera:\n"
      "  fx: 525\n"
      "  fx: 600\n");
  EXPECT_EQ(ErrorOf([&] { root["camera"].ExpectKeys({"fx"}); }), "cfg.yaml:3: camera.fx: duplicate key");
}

// Regression: reading a key of a section the file does not have threw
// YAML::InvalidNode instead of returning a null node.
TEST(Config, MissingSectionIsANullNodeNotAYamlException) {
  const ConfigNode root = Load("seed: 1\n");
  EXPECT_TRUE(root["lens"].IsNull());
  EXPECT_EQ(root["lens"].Get<double>("k1", 0.5), 0.5);
  EXPECT_EQ(ErrorOf([&] { root["lens"]["k1"].As<double>(); }),
            "cfg.yaml:1: lens.k1: missing value, expected a number");
  EXPECT_EQ(ErrorOf([&] { root["name"].As<std::string>(); }),
            "cfg.yaml:1: name: missing value, expected a string");
}

// Regression: a map used as a key escaped as a yaml-cpp conversion error.
TEST(Config, NonScalarKeyIsAnInputError) {
  const ConfigNode root = Load(
      "? [a, b]\n"
      ": 1\n");
  EXPECT_EQ(ErrorOf([&] { root.ExpectKeys({"a"}); }), "cfg.yaml:1: map keys must be plain strings");
}

TEST(Config, YamlSyntaxErrorNamesFileAndLine) {
  EXPECT_EQ(ErrorOf([] { Load("a: 1\nb:\n  c: 2\n   d: 3\n"); }),
            "cfg.yaml:4: YAML syntax error: illegal map value");
  EXPECT_EQ(ErrorOf([] { Load("a: 1\n\tb: 2\n"); }),
            "cfg.yaml:2: YAML syntax error: illegal tab when looking for indentation");
}

TEST_F(ConfigFileTest, MissingFileIsACleanInputError) {
  const std::string path = (dir_ / "absent.yaml").string();
  EXPECT_EQ(ErrorOf([&] { ConfigNode::LoadFile(path); }), path + ": cannot open config file (no such file)");
}

// Regression: a directory opened as an ifstream read as an empty config.
TEST_F(ConfigFileTest, DirectoryIsNotAConfig) {
  const std::string path = (dir_ / "configs").string();
  EXPECT_EQ(ErrorOf([&] { ConfigNode::LoadFile(path); }),
            path + ": cannot open config file (is a directory)");
}

TEST_F(ConfigFileTest, LoadsFileAndResolvesPathsAgainstItsDirectory) {
  const std::filesystem::path config = dir_ / "configs" / "room.yaml";
  std::ofstream(config) << "scene:\n  mesh: ../meshes/room.obj\n";
  const ConfigNode root = ConfigNode::LoadFile(config.string());
  EXPECT_EQ(root["scene"]["mesh"].Location(), config.string() + ":2");
  EXPECT_EQ(root.Directory(), (dir_ / "configs").string());
  EXPECT_EQ(root.ResolvePath(root["scene"].Require<std::string>("mesh")),
            (dir_ / "meshes" / "room.obj").string());
  EXPECT_EQ(root.ResolvePath("textures/wood.png"), (dir_ / "configs" / "textures" / "wood.png").string());
  EXPECT_EQ(root.ResolvePath("/abs/mesh.ply"), "/abs/mesh.ply");
}

}  // namespace
}  // namespace simslam

namespace simslam {
namespace {

// Regression (issue 16): numbers had no upper bounds (rate_hz: 1e5, total_area 2^31).
TEST(ConfigRange, OutOfRangeNamesFileLineKeyValueAndRange) {
  const ConfigNode root =
      ConfigNode::LoadString("rate_hz: 1e5\nok: 30\nn: 3.5\nbig: 1e300\nlow: 0\nnan: .nan\n", "cfg.yaml");
  const NumberRange rate{0.0, 1000.0, true};
  EXPECT_EQ(GetNumberInRange(root, "ok", 1.0, rate, "Hz"), 30.0);
  EXPECT_EQ(GetNumberInRange(root, "missing", 7.0, rate, "Hz"), 7.0);  // the default is not checked
  EXPECT_EQ(ErrorOf([&] { GetNumberInRange(root, "rate_hz", 1.0, rate, "Hz"); }),
            "cfg.yaml:1: rate_hz: 100000 is outside (0, 1000] Hz");
  EXPECT_EQ(ErrorOf([&] { GetNumberInRange(root, "low", 1.0, rate); }),
            "cfg.yaml:5: low: 0 is outside (0, 1000]");
  EXPECT_EQ(ErrorOf([&] {
              GetNumberInRange(root, "nan", 1.0, {0.0, 1.0});
            }),
            "cfg.yaml:6: nan: nan is not a finite number in [0, 1]");
  EXPECT_EQ(GetIntegerInRange(root, "ok", 1, 1, 64), 30);
  EXPECT_EQ(ErrorOf([&] { GetIntegerInRange(root, "n", 1, 1, 64); }),
            "cfg.yaml:3: n: must be a whole number in [1, 64]");
  EXPECT_EQ(ErrorOf([&] { GetIntegerInRange(root, "big", 1, 1, 64, "px"); }),
            "cfg.yaml:4: big: 1e+300 is outside [1, 64] px");
  EXPECT_TRUE((NumberRange{0.0, 1.0, false, true}).Contains(0.0));
  EXPECT_FALSE((NumberRange{0.0, 1.0, false, true}).Contains(1.0));
  EXPECT_EQ((NumberRange{0.0, 1.0, false, true}).ToString(), "[0, 1)");
}

}  // namespace
}  // namespace simslam
