// Scene configs: every configs/scenes/*.yaml loads, the mesh-file example
// has its known size, procedural options pass through unchanged, lights
// parse, and every kind of mistake is reported as "file:line: key: problem".
#include "simslam/scenes/scene_config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "simslam/core/error.h"
#include "simslam/scenes/procedural.h"
#include "test_support.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

constexpr float kPositionTol = 1e-5f;
constexpr float kValueTol = 1e-6f;
constexpr double kAreaTol = 1e-4;
constexpr float kDegToRad = std::numbers::pi_v<float> / 180.f;

const fs::path kScenesDir = fs::path(SIMSLAM_SOURCE_DIR) / "configs" / "scenes";
const std::string kRoomObj = (kScenesDir / "assets" / "room.obj").string();

// Options small enough that generating takes milliseconds.
const char* kSmallProcedural =
    "scene:\n"
    "  type: procedural\n"
    "  num_rooms: 1\n"
    "  total_area: 20\n"
    "  texture_resolution: 8\n";

// LoadScene on YAML text named "test.yaml", so messages have known lines.
Scene LoadText(const std::string& text) {
  return LoadScene(ConfigNode::LoadString(text, "test.yaml")["scene"]);
}

template <typename Fn>
std::string InputErrorOf(Fn fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string ErrorOfText(const std::string& text) {
  return InputErrorOf([&] { LoadText(text); });
}

// A file-type scene around the committed room mesh, plus `extra` lines.
std::string RoomScene(const std::string& extra) {
  return "scene:\n  type: file\n  file: " + kRoomObj + "\n" + extra;
}

class SceneConfigFileTest : public test::TempDirTest {};

TEST(SceneConfigTest, EveryCommittedSceneConfigLoads) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(kScenesDir)) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const Scene scene = LoadSceneFromPath(entry.path().string());
    std::string why;
    EXPECT_TRUE(scene.IsValid(&why)) << why;
    EXPECT_GT(scene.TriangleCount(), 0u);
    EXPECT_FALSE(scene.lights.empty());
    EXPECT_EQ(scene.name, entry.path().stem().string());
    ++count;
  }
  EXPECT_GE(count, 2);  // small_apartment.yaml and mesh_file.yaml at least
}

TEST(SceneConfigTest, MeshFileExampleHasItsKnownSize) {
  const Scene scene = LoadSceneFromPath((kScenesDir / "mesh_file.yaml").string());
  // Floor, four walls and ceiling (2 triangles each), a lamp panel (2), and
  // a table of five boxes (12 each).
  EXPECT_EQ(scene.TriangleCount(), 6u * 2u + 2u + 5u * 12u);
  const Box3 bounds = scene.Bounds();
  EXPECT_LT((bounds.min - Eigen::Vector3f(-2, -1.5f, 0)).norm(), kPositionTol);
  EXPECT_LT((bounds.max - Eigen::Vector3f(2, 1.5f, 2.5f)).norm(), kPositionTol);
  EXPECT_NEAR(scene.FloorArea(), 12.0, kAreaTol);
  EXPECT_EQ(scene.textures.size(), 2u);
  ASSERT_EQ(scene.lights.size(), 2u);  // the config's, not the defaults
  EXPECT_EQ(scene.lights[0].type, Light::Type::kArea);
  EXPECT_EQ(scene.lights[1].type, Light::Type::kPoint);
  EXPECT_NEAR(scene.ambient, 0.1f, kValueTol);
}

TEST(SceneConfigTest, DefaultSceneIsTheSmallApartmentConfig) {
  const Scene from_config = LoadSceneFromPath((kScenesDir / "small_apartment.yaml").string());
  const Scene embedded = DefaultScene();
  EXPECT_EQ(embedded.Hash(), from_config.Hash());
  EXPECT_EQ(embedded.name, from_config.name);
}

TEST(SceneConfigTest, ProceduralOptionsPassThroughUnchanged) {
  ProceduralOptions o;
  o.num_rooms = 1;
  o.total_area = 20.0;
  o.texture_resolution = 8;
  EXPECT_EQ(LoadText(kSmallProcedural).Hash(), GenerateProceduralScene(o).Hash());
  o.seed = 7;
  EXPECT_EQ(LoadText(std::string(kSmallProcedural) + "  seed: 7\n").Hash(),
            GenerateProceduralScene(o).Hash());
  o.layout = "office";
  o.num_rooms = 2;
  o.total_area = 40.0;
  o.furniture_density = 0.2;
  o.texture_set = "plain";
  o.wall_height_min = 2.9;
  o.wall_height_max = 3.1;
  o.wall_thickness = 0.2;
  o.door_width = 1.0;
  o.door_height = 2.2;
  o.windows = false;
  const Scene from_text = LoadText(
      "scene:\n  type: procedural\n  layout: office\n  num_rooms: 2\n  total_area: 40\n"
      "  furniture_density: 0.2\n  texture_set: plain\n  wall_height_min: 2.9\n  wall_height_max: 3.1\n"
      "  wall_thickness: 0.2\n  door_width: 1.0\n  door_height: 2.2\n  windows: false\n"
      "  texture_resolution: 8\n  seed: 7\n");
  EXPECT_EQ(from_text.Hash(), GenerateProceduralScene(o).Hash());
}

TEST(SceneConfigTest, LightsReplaceTheGeneratorsAndParseEveryType) {
  const Scene scene = LoadText(std::string(kSmallProcedural) +
                               "  ambient: 0.3\n"
                               "  lights:\n"
                               "    - type: spot\n"
                               "      position: [1, 2, 2.5]\n"
                               "      direction: [0, 0, -2]\n"
                               "      inner_angle_deg: 20\n"
                               "      outer_angle_deg: 40\n"
                               "      color: [1, 0.5, 0.25]\n"
                               "      intensity: 7\n"
                               "    - type: area\n"
                               "      position: [0, 0, 2.4]\n"
                               "      size: [1.0, 0.5]\n"
                               "    - type: sun\n"
                               "      direction: [3, 0, -4]\n"
                               "      intensity: 2\n"
                               "    - type: point\n");
  ASSERT_EQ(scene.lights.size(), 4u);
  EXPECT_NEAR(scene.ambient, 0.3f, kValueTol);
  const Light& spot = scene.lights[0];
  EXPECT_EQ(spot.type, Light::Type::kSpot);
  EXPECT_LT((spot.position - Eigen::Vector3f(1, 2, 2.5f)).norm(), kPositionTol);
  EXPECT_LT((spot.direction - Eigen::Vector3f(0, 0, -1)).norm(), kValueTol);  // normalised
  EXPECT_NEAR(spot.spot_inner_rad, 20 * kDegToRad, kValueTol);
  EXPECT_NEAR(spot.spot_outer_rad, 40 * kDegToRad, kValueTol);
  EXPECT_LT((spot.color - Eigen::Vector3f(1, 0.5f, 0.25f)).norm(), kValueTol);
  EXPECT_NEAR(spot.intensity, 7.f, kValueTol);
  // A downward area light: half-extents along x and y, perpendicular to its normal.
  const Light& area = scene.lights[1];
  EXPECT_EQ(area.type, Light::Type::kArea);
  EXPECT_NEAR(area.area_u.norm(), 0.5f, kValueTol);
  EXPECT_NEAR(area.area_v.norm(), 0.25f, kValueTol);
  EXPECT_NEAR(std::abs(area.area_u.x()), 0.5f, kValueTol);
  EXPECT_NEAR(area.area_u.dot(area.direction), 0.f, kValueTol);
  EXPECT_NEAR(area.area_v.dot(area.direction), 0.f, kValueTol);
  const Light& sun = scene.lights[2];
  EXPECT_EQ(sun.type, Light::Type::kSun);
  EXPECT_LT((sun.direction - Eigen::Vector3f(0.6f, 0, -0.8f)).norm(), kValueTol);
  const Light& point = scene.lights[3];
  EXPECT_EQ(point.type, Light::Type::kPoint);
  EXPECT_NEAR(point.intensity, Light{}.intensity, kValueTol);
}

TEST(SceneConfigTest, OneSpotAngleMovesTheOthersDefaultOutOfItsWay) {
  const std::string head = std::string(kSmallProcedural) + "  lights:\n    - type: spot\n";
  const Light wide = LoadText(head + "      inner_angle_deg: 70\n").lights.at(0);
  EXPECT_NEAR(wide.spot_inner_rad, 70 * kDegToRad, kValueTol);
  EXPECT_NEAR(wide.spot_outer_rad, 70 * kDegToRad, kValueTol);
  const Light narrow = LoadText(head + "      outer_angle_deg: 10\n").lights.at(0);
  EXPECT_NEAR(narrow.spot_inner_rad, 10 * kDegToRad, kValueTol);
  EXPECT_NEAR(narrow.spot_outer_rad, 10 * kDegToRad, kValueTol);
}

TEST(SceneConfigTest, EmptyLightListMeansNoLights) {
  EXPECT_TRUE(LoadText(RoomScene("  lights: []\n")).lights.empty());
  EXPECT_EQ(LoadText(RoomScene("")).lights.size(), 2u);  // no key: the default sun and lamp
}

TEST(SceneConfigTest, FileOptionsApply) {
  const Scene scene = LoadText(RoomScene("  up_axis: z\n  scale: 2\n  offset: [1, 0, 0]\n"));
  // Forced z-up keeps the OBJ's own axes: y in [0, 2.5] and z in [-3, 0], doubled.
  const Box3 bounds = scene.Bounds();
  EXPECT_LT((bounds.min - Eigen::Vector3f(1, 0, -6)).norm(), kPositionTol);
  EXPECT_LT((bounds.max - Eigen::Vector3f(9, 5, 0)).norm(), kPositionTol);
}

TEST(SceneConfigTest, WrongTypeUnknownKeyAndBadValuesNameFileLineAndKey) {
  EXPECT_EQ(ErrorOfText("scene:\n  type: magic\n"),
            "test.yaml:2: scene.type: unknown scene type 'magic' (expected procedural or file)");
  EXPECT_EQ(ErrorOfText("scene:\n  num_rooms: 3\n"), "test.yaml:2: scene: missing required key 'type'");
  EXPECT_EQ(ErrorOfText("scene: 5\n"), "test.yaml:1: scene: expected a map with a scene 'type'");
  EXPECT_EQ(ErrorOfText("scene:\n  type: procedural\n  num_room: 3\n"),
            "test.yaml:3: scene.num_room: unknown key (did you mean 'num_rooms'?)");
  EXPECT_EQ(ErrorOfText("scene:\n  type: procedural\n  num_rooms: three\n"),
            "test.yaml:3: scene.num_rooms: expected an integer, got 'three'");
  EXPECT_EQ(ErrorOfText("scene:\n  type: procedural\n  total_area: .nan\n"),
            "test.yaml:3: scene.total_area: nan is not a finite number in (0, 10000] m^2");
  EXPECT_EQ(ErrorOfText(RoomScene("  scale: 0\n")), "test.yaml:4: scene.scale: 0 is outside (0, 10000]");
  EXPECT_EQ(ErrorOfText(RoomScene("  up_axis: x\n")),
            "test.yaml:4: scene.up_axis: must be auto, y or z, not 'x'");
  EXPECT_EQ(ErrorOfText(RoomScene("  offset: [1, 2]\n")),
            "test.yaml:4: scene.offset: expected a list of 3 numbers, got 2");
  EXPECT_EQ(ErrorOfText(RoomScene("  layout: office\n")), "test.yaml:4: scene.layout: unknown key");
  EXPECT_EQ(ErrorOfText(RoomScene("  ambient: -1\n")), "test.yaml:4: scene.ambient: -1 is outside [0, 1000]");
}

// Regression (issue 16): total_area >= 2^31 aborted inside procedural.cc, a
// light or offset at 1e20 m in Embree; every number now has an upper bound.
TEST(SceneConfigTest, UpperBoundsAreOneLineErrors) {
  EXPECT_EQ(ErrorOfText("scene:\n  type: procedural\n  total_area: 2147483648\n"),
            "test.yaml:3: scene.total_area: 2147483648 is outside (0, 10000] m^2");
  EXPECT_EQ(ErrorOfText(RoomScene("  offset: [1e20, 0, 0]\n")),
            "test.yaml:4: scene.offset: coordinates must be in [-1e+05, 1e+05] m");
  EXPECT_EQ(ErrorOfText(RoomScene("  scale: 1e9\n")),
            "test.yaml:4: scene.scale: 1000000000 is outside (0, 10000]");
  const std::string head = std::string(kSmallProcedural) + "  lights:\n";
  EXPECT_EQ(ErrorOfText(head + "    - type: point\n      position: [0, 0, 1e20]\n"),
            "test.yaml:8: scene.lights[0].position: coordinates must be in [-1e+05, 1e+05] m");
  EXPECT_EQ(ErrorOfText(head + "    - type: point\n      intensity: 1e300\n"),
            "test.yaml:8: scene.lights[0].intensity: 1e+300 is outside [0, 1000000]");
}

TEST(SceneConfigTest, ProceduralRangeErrorsPointAtTheKey) {
  // The ranges are ProceduralOptions::IsValid's; the location is ours.
  const std::string rooms = ErrorOfText("scene:\n  type: procedural\n  num_rooms: 0\n");
  EXPECT_EQ(rooms.rfind("test.yaml:3: scene.num_rooms: must be", 0), 0u) << rooms;
  const std::string density = ErrorOfText("scene:\n  type: procedural\n  seed: 3\n  furniture_density: 2\n");
  EXPECT_EQ(density.rfind("test.yaml:4: scene.furniture_density: must be", 0), 0u) << density;
  const std::string layout = ErrorOfText("scene:\n  type: procedural\n  layout: castle\n");
  EXPECT_EQ(layout.rfind("test.yaml:3: scene.layout: ", 0), 0u) << layout;
  EXPECT_NE(layout.find("castle"), std::string::npos) << layout;
}

TEST(SceneConfigTest, BadLightsNameTheLightAndKey) {
  const std::string head = std::string(kSmallProcedural) + "  lights:\n";
  EXPECT_EQ(
      ErrorOfText(head + "    - type: laser\n"),
      "test.yaml:7: scene.lights[0].type: unknown light type 'laser' (expected point, spot, area or sun)");
  EXPECT_EQ(ErrorOfText(head + "    - type: point\n    - type: point\n      intensity: -1\n"),
            "test.yaml:9: scene.lights[1].intensity: -1 is outside [0, 1000000]");
  EXPECT_EQ(ErrorOfText(head + "    - type: point\n      size: [1, 1]\n"),
            "test.yaml:8: scene.lights[0].size: only area lights have a size, not point");
  EXPECT_EQ(
      ErrorOfText(head + "    - type: sun\n      position: [0, 0, 1]\n"),
      "test.yaml:8: scene.lights[0].position: only point, spot and area lights have a position, not sun");
  EXPECT_EQ(ErrorOfText(head + "    - type: spot\n      inner_angle_deg: 50\n      outer_angle_deg: 40\n"),
            "test.yaml:8: scene.lights[0].inner_angle_deg: must be in [0, outer_angle_deg]");
  EXPECT_EQ(ErrorOfText(head + "    - type: spot\n      direction: [0, 0, 0]\n"),
            "test.yaml:8: scene.lights[0].direction: must not be the zero vector");
  EXPECT_EQ(ErrorOfText(head + "    - type: area\n      size: [1, 0]\n"),
            "test.yaml:8: scene.lights[0].size: width and height must be in (0, 100] m");
  EXPECT_EQ(ErrorOfText(head + "    - type: point\n      colour: [1, 1, 1]\n"),
            "test.yaml:8: scene.lights[0].colour: unknown key (did you mean 'color'?)");
  EXPECT_EQ(ErrorOfText(std::string(kSmallProcedural) + "  lights: 3\n"),
            "test.yaml:6: scene.lights: expected a list of lights");
}

TEST_F(SceneConfigFileTest, TopLevelKeysAndMissingSceneAreErrors) {
  const std::string extra = Write("extra.yaml", std::string(kSmallProcedural) + "camera: {}\n");
  EXPECT_EQ(InputErrorOf([&] { LoadSceneFromPath(extra); }), extra + ":6: camera: unknown key");
  const std::string empty = Write("empty.yaml", "");
  EXPECT_EQ(InputErrorOf([&] { LoadSceneFromPath(empty); }), empty + ":1: missing required key 'scene'");
}

TEST_F(SceneConfigFileTest, MeshFileIsRelativeToTheConfigAndItsErrorsAreWrapped) {
  fs::create_directories(dir_ / "assets");
  fs::copy(kScenesDir / "assets", dir_ / "assets", fs::copy_options::recursive);
  const std::string good = Write("good.yaml", "scene:\n  type: file\n  file: assets/room.obj\n");
  EXPECT_EQ(LoadSceneFromPath(good).TriangleCount(), 74u);

  const std::string missing = Write("missing.yaml", "scene:\n  type: file\n  file: nope.obj\n");
  EXPECT_EQ(InputErrorOf([&] { LoadSceneFromPath(missing); }),
            missing + ":3: scene.file: no such file '" + (dir_ / "nope.obj").string() + "'");

  Write("empty.obj", "");
  const std::string empty = Write("empty_mesh.yaml", "scene:\n  type: file\n  file: empty.obj\n");
  EXPECT_EQ(InputErrorOf([&] { LoadSceneFromPath(empty); }),
            empty + ":3: scene.file: " + (dir_ / "empty.obj").string() + ": file is empty");
}

TEST_F(SceneConfigFileTest, NonYamlPathsAreMeshFiles) {
  fs::copy(kScenesDir / "assets", dir_, fs::copy_options::recursive);
  const Scene scene = LoadSceneFromPath((dir_ / "room.obj").string());
  EXPECT_EQ(scene.TriangleCount(), 74u);
  EXPECT_EQ(scene.name, "room");
  EXPECT_EQ(scene.lights.size(), 2u);  // defaults: a mesh file given directly has no config lights
}

}  // namespace
}  // namespace simslam
