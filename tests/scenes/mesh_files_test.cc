// Real-world scene files: Habitat stage and scene-dataset configs give a
// glb its up/front axes and units (a z-up glb made here with assimp's
// exporter, as Habitat's simple_room.glb is); the up-axis warning for a
// scene standing on its side or upside down; textures found
// case-insensitively; and the inputs that crashed or hung inside assimp
// (issue 16), now one InputError each before assimp sees them.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <chrono>
#include <filesystem>
#include <string>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/scenes/mesh_loader.h"
#include "test_support.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

// One exact rotation (or none) and a power-of-two scale: float rounding only.
constexpr float kPositionTol = 1e-5f;
// The malformed-file checks read a few hundred bytes; anything near a
// second means the file's claimed sizes were believed.
constexpr double kMaxCheckSeconds = 1.0;

// A z-up room piece, 3 m (x) by 5 m (y) and 2.5 m high: a floor facing up
// at z = 0 and a ceiling facing down at z = 2.5. Longer in y than its
// height, so read as y-up it stands 5 m tall.
const char* const kZUpRoomObj =
    "o floor\n"
    "v 0 0 0\nv 3 0 0\nv 3 5 0\nv 0 5 0\n"
    "f 1 2 3 4\n"
    "o ceiling\n"
    "v 0 0 2.5\nv 3 0 2.5\nv 3 5 2.5\nv 0 5 2.5\n"
    "f 5 8 7 6\n";

class MeshFilesTest : public test::TempDirTest {
 protected:
  // The room as a .glb in `subdir`, its coordinates as written (z-up), like
  // the glb files of MP3D, HM3D and Habitat's simple_room.
  std::string WriteZUpGlb(const std::string& subdir = "") const {
    fs::create_directories(dir_ / subdir);
    const std::string obj = Write("room_src.obj", kZUpRoomObj);
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(obj, aiProcess_Triangulate);
    EXPECT_NE(scene, nullptr) << importer.GetErrorString();
    const std::string glb = (dir_ / subdir / "room.glb").string();
    Assimp::Exporter exporter;
    EXPECT_EQ(exporter.Export(scene, "glb2", glb), AI_SUCCESS) << exporter.GetErrorString();
    return glb;
  }
};

void ExpectBounds(const Scene& scene, const Eigen::Vector3f& min, const Eigen::Vector3f& max) {
  const Box3 b = scene.Bounds();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(b.min[i], min[i], kPositionTol) << i;
    EXPECT_NEAR(b.max[i], max[i], kPositionTol) << i;
  }
}

TEST_F(MeshFilesTest, ZUpGlbWithoutConfigStandsOnItsSideAndWarns) {
  const std::string glb = WriteZUpGlb();
  MeshLoadReport report;
  const Scene scene = LoadMeshFile(glb, {}, &report);
  // glTF's y-up convention turns file y (5 m) into world z.
  ExpectBounds(scene, {0, -2.5f, 0}, {3, 0, 5});
  EXPECT_NE(report.up_axis_hint.find("largest extent is vertical"), std::string::npos) << report.up_axis_hint;
  EXPECT_NE(report.axes.find("y-up"), std::string::npos) << report.axes;
}

TEST_F(MeshFilesTest, StageConfigBesideTheGlbGivesUpFrontAndUnits) {
  const std::string glb = WriteZUpGlb();
  // As Habitat's simple_room.stage_config.json (plus physics keys we ignore).
  Write("room.stage_config.json",
        R"({"render_asset": "room.glb", "up": [0,0,1], "front": [0,1,0], "margin": 0.03,
            "friction_coefficient": 0.3})");
  MeshLoadReport report;
  const Scene scene = LoadMeshFile(glb, {}, &report);
  ExpectBounds(scene, {0, 0, 0}, {3, 5, 2.5f});
  EXPECT_EQ(report.up_axis_hint, "");
  EXPECT_NE(report.axes.find("room.stage_config.json"), std::string::npos) << report.axes;

  Write("room.stage_config.json", R"({"render_asset": "room.glb", "up": [0,0,1], "units_to_meters": 0.5})");
  ExpectBounds(LoadMeshFile(glb), {0, 0, 0}, {1.5f, 2.5f, 1.25f});

  // Forcing the up axis wins over the config.
  MeshLoadOptions forced;
  forced.up_axis = "y";
  ExpectBounds(LoadMeshFile(glb, forced), {0, -1.25f, 0}, {1.5f, 0, 2.5f});
}

TEST_F(MeshFilesTest, StageConfigFoundByItsRenderAsset) {
  const std::string glb = WriteZUpGlb();
  Write("stage_7.stage_config.json", R"({"render_asset": "./room.glb", "up": [0,0,1], "front": [0,1,0]})");
  ExpectBounds(LoadMeshFile(glb), {0, 0, 0}, {3, 5, 2.5f});
}

TEST_F(MeshFilesTest, SceneDatasetDefaultsApplyToGlbsBelowIt) {
  // MP3D's layout: DATASET/mp3d.scene_dataset_config.json, DATASET/<scene>/<scene>.glb.
  const std::string glb = WriteZUpGlb("17DRP5sb8fy");
  Write("mp3d.scene_dataset_config.json",
        R"({"stages": {"default_attributes": {"up": [0,0,1], "front": [0,1,0], "units_to_meters": 1.0},
                       "paths": {".glb": ["*/*.glb"]}}})");
  MeshLoadReport report;
  ExpectBounds(LoadMeshFile(glb, {}, &report), {0, 0, 0}, {3, 5, 2.5f});
  EXPECT_NE(report.axes.find("mp3d.scene_dataset_config.json"), std::string::npos) << report.axes;

  MeshLoadOptions off;
  off.habitat_config = false;
  ExpectBounds(LoadMeshFile(glb, off), {0, -2.5f, 0}, {3, 0, 5});
}

TEST_F(MeshFilesTest, BadHabitatConfigIsOneErrorNamingIt) {
  const std::string glb = WriteZUpGlb();
  const std::string config = Write("room.stage_config.json", R"({"up": [0,0], "front": [0,1,0]})");
  EXPECT_EQ(test::InputErrorMessage([&] { LoadMeshFile(glb); }),
            config + ": up: expected 3 numbers, e.g. [0, 0, 1]");
  Write("room.stage_config.json", R"({"up": [0,0,1], "front": [0,0.5,1]})");
  EXPECT_NE(test::InputErrorMessage([&] { LoadMeshFile(glb); }).find("must be orthogonal"),
            std::string::npos);
  Write("room.stage_config.json", "{\"up\": [0,0,1],");
  EXPECT_EQ(test::InputErrorMessage([&] { LoadMeshFile(glb); }), config + ": not valid JSON");
}

TEST_F(MeshFilesTest, UpsideDownScanWarnsThatItsLowestPlaneIsACeiling) {
  // A z-up PLY written upside down: the ceiling (facing down) is lowest.
  PlyData ply;
  ply.positions = {{0, 0, 0},    {4, 0, 0},    {4, 5, 0},    {0, 5, 0},
                   {0, 0, 2.5f}, {4, 0, 2.5f}, {4, 5, 2.5f}, {0, 5, 2.5f}};
  ply.faces = {{0, 2, 1},
               {0, 3, 2},  // at z = 0, facing down
               {4, 5, 6},
               {4, 6, 7}};  // at z = 2.5, facing up
  WritePly(Path("flipped.ply"), ply);
  MeshLoadReport report;
  LoadMeshFile(Path("flipped.ply"), {}, &report);
  EXPECT_NE(report.up_axis_hint.find("faces down, like a ceiling"), std::string::npos) << report.up_axis_hint;

  // The same room the right way up: no warning.
  ply.faces = {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}, {4, 7, 6}};
  WritePly(Path("room.ply"), ply);
  LoadMeshFile(Path("room.ply"), {}, &report);
  EXPECT_EQ(report.up_axis_hint, "");
  EXPECT_EQ(CheckUpAxis(LoadMeshFile(Path("room.ply"))), "");
}

TEST_F(MeshFilesTest, TexturePathsMatchCaseInsensitivelyWhenTheExactNameIsMissing) {
  ImageRgb8 texture(2, 2, 3);
  std::fill(texture.data.begin(), texture.data.end(), uint8_t{200});
  fs::create_directories(dir_ / "maps");
  WriteImage(Path("maps/image2.png"), texture);
  Write("box.mtl", "newmtl m\nKd 1 1 1\nmap_Kd Maps/IMAGE2.PNG\n");
  Write("box.obj",
        "mtllib box.mtl\nv 0 0 0\nv 1 0 0\nv 1 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nusemtl m\nf 1/1 2/2 3/3\n");
  const Scene scene = LoadMeshFile(Path("box.obj"));
  ASSERT_EQ(scene.textures.size(), 1u);
  EXPECT_EQ(fs::path(scene.textures[0].name).filename(), "image2.png");
}

// The PLY and MTL inputs issue 16's mutations found crashing or hanging
// inside assimp: each is now one InputError, fast.
class AssimpCrashRegressionTest : public test::TempDirTest {
 protected:
  std::string ErrorOf(const std::string& path) const {
    const auto start = std::chrono::steady_clock::now();
    const std::string message = test::InputErrorMessage([&] { LoadMeshFile(path); });
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
              kMaxCheckSeconds);
    return message;
  }
};

TEST_F(AssimpCrashRegressionTest, BinaryPlyWithoutEndHeaderSegfaulted) {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n";
  bytes += std::string(48, '\x01');  // the body where end_header should have been
  const std::string path = Write("no_end.ply", bytes);
  EXPECT_EQ(ErrorOf(path), path + ": PLY header has no end_header line (truncated or not a PLY file)");
}

TEST_F(AssimpCrashRegressionTest, PlyCutInsideItsHeaderHung) {
  const std::string path = Write("cut.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproper");
  EXPECT_EQ(ErrorOf(path), path + ": PLY header has no end_header line (truncated or not a PLY file)");
}

TEST_F(AssimpCrashRegressionTest, SmallPlyClaimingHundredMillionVerticesTook49Seconds) {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  bytes += std::string(801 - bytes.size(), '\0');
  ASSERT_EQ(bytes.size(), 801u);
  const std::string path = Write("huge.ply", bytes);
  EXPECT_NE(ErrorOf(path).find(path + ": truncated: element 'vertex'"), std::string::npos);
}

TEST_F(AssimpCrashRegressionTest, MtlWithMapKdBeforeNewmtlSegfaulted) {
  Write("tex.png", "");
  const std::string mtl = Write("bad.mtl", "# exported\nmap_Kd tex.png\nnewmtl m\nKd 1 1 1\n");
  const std::string obj = Write("bad.obj", "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
  EXPECT_EQ(ErrorOf(obj),
            mtl +
                ":2: 'map_Kd' before any newmtl (every material statement needs a material; add "
                "'newmtl NAME' above it)");
}

}  // namespace
}  // namespace simslam
