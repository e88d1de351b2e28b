// Scene export: PLY read back with ReadPly (counts, bounds, colours from
// material x texture mean, provenance comments), OBJ reloaded through the
// mesh loader (same triangles, bounds, textures, materials), and nothing
// left behind when an export fails.
#include "simslam/scenes/export.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "simslam/core/error.h"
#include "simslam/core/ply.h"
#include "simslam/scenes/mesh_loader.h"
#include "test_support.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

// Binary PLY stores the floats themselves; OBJ text uses shortest round-trip
// decimals and the y-up permutation is exact, so both come back exactly up
// to float rounding of the decimal parse.
constexpr float kPositionTol = 1e-6f;
constexpr float kNormalTol = 1e-5f;
constexpr float kMaterialTol = 1e-5f;
// Roughness goes through a Blinn-Phong exponent and back in float.
constexpr float kRoughnessTol = 1e-4f;
// Checker texels 0 and 255 average to 0.5 linear; times a 0.5 base colour
// that is 0.25 linear = sRGB 0.537 = byte 137.
constexpr uint8_t kCheckerTimesHalfSrgb = 137;
// Linear 0.25 alone (the third material's blue) is the same byte.
constexpr uint8_t kQuarterLinearSrgb = 137;

ImageRgb8 Checker() {
  ImageRgb8 image(2, 2, 3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 2; ++x) {
      for (int c = 0; c < 3; ++c) image.at(x, y, c) = (x + y) % 2 == 0 ? 0 : 255;
    }
  }
  return image;
}

// A 4 x 3 m textured floor, a vertex-coloured triangle without normals, and
// an emissive lamp triangle.
Scene TestScene() {
  Scene scene;
  scene.name = "test scene";
  scene.textures.push_back({"checker", Checker()});
  Material wood;
  wood.name = "wood";
  wood.base_color = Eigen::Vector3f::Constant(0.5f);
  wood.texture = 0;
  wood.roughness = 0.6f;
  Material red;
  red.name = "red";
  red.base_color = Eigen::Vector3f(1, 0, 0);
  Material glow;
  glow.name = "glow";
  glow.base_color = Eigen::Vector3f(0, 1, 0.25f);
  glow.emission = Eigen::Vector3f(2, 2, 1);
  scene.materials = {wood, red, glow};

  Mesh floor;
  floor.name = "floor";
  floor.positions = {{0, 0, 0}, {4, 0, 0}, {4, 3, 0}, {0, 3, 0}};
  floor.normals.assign(4, Eigen::Vector3f::UnitZ());
  floor.uvs = {{0, 0}, {2, 0}, {2, 1.5f}, {0, 1.5f}};
  floor.triangles = {{0, 1, 2}, {0, 2, 3}};
  floor.material = 0;
  floor.instance_id = 1;
  floor.semantic = SemanticClass::kFloor;
  Mesh box;
  box.name = "box";
  box.positions = {{1, 1, 0.5f}, {2, 1, 0.5f}, {1, 1, 1.5f}};
  box.colors = {{{10, 20, 30}}, {{40, 50, 60}}, {{70, 80, 90}}};
  box.triangles = {{0, 1, 2}};
  box.material = 1;
  box.instance_id = 2;
  Mesh lamp;
  lamp.name = "lamp";
  lamp.positions = {{-1, 2, 2.4f}, {-0.5f, 2, 2.4f}, {-1, 2.5f, 2.4f}};
  lamp.normals.assign(3, -Eigen::Vector3f::UnitZ());
  lamp.triangles = {{0, 2, 1}};
  lamp.material = 2;
  lamp.instance_id = 3;
  scene.meshes = {floor, box, lamp};
  return scene;
}

std::set<std::string> ListTree(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    names.insert(fs::relative(entry.path(), dir).string());
  return names;
}

class ExportTest : public test::TempDirTest {};

TEST_F(ExportTest, PlyRoundTripsThroughReadPly) {
  const Scene scene = TestScene();
  const std::string path = (dir_ / "nested" / "scene.ply").string();
  ExportScene(scene, path);
  const PlyData ply = ReadPly(path);
  ASSERT_EQ(ply.positions.size(), scene.VertexCount());
  ASSERT_EQ(ply.faces.size(), scene.TriangleCount());
  ASSERT_EQ(ply.colors.size(), ply.positions.size());
  ASSERT_EQ(ply.normals.size(), ply.positions.size());

  Box3 bounds;
  for (const Eigen::Vector3f& p : ply.positions) bounds.Extend(p);
  EXPECT_LT((bounds.min - scene.Bounds().min).norm(), kPositionTol);
  EXPECT_LT((bounds.max - scene.Bounds().max).norm(), kPositionTol);
  // Faces are re-indexed into the one vertex list: the lamp is the last triangle.
  EXPECT_EQ(ply.faces.back(), Eigen::Vector3i(7, 9, 8));

  // Floor: material x texture mean; box: its own vertex colours; lamp: base colour.
  const std::array<uint8_t, 3> floor_color{kCheckerTimesHalfSrgb, kCheckerTimesHalfSrgb,
                                           kCheckerTimesHalfSrgb};
  for (int v = 0; v < 4; ++v) EXPECT_EQ(ply.colors[v], floor_color) << v;
  EXPECT_EQ(ply.colors[4], (std::array<uint8_t, 3>{10, 20, 30}));
  EXPECT_EQ(ply.colors[6], (std::array<uint8_t, 3>{70, 80, 90}));
  EXPECT_EQ(ply.colors[7], (std::array<uint8_t, 3>{0, 255, kQuarterLinearSrgb}));

  // The box has no normals: they are computed from its winding (+x cross +z = -y).
  for (int v = 4; v < 7; ++v) EXPECT_LT((ply.normals[v] - Eigen::Vector3f(0, -1, 0)).norm(), kNormalTol);
  EXPECT_LT((ply.normals[0] - Eigen::Vector3f::UnitZ()).norm(), kNormalTol);

  const auto has_comment = [&](const std::string& text) {
    return std::find(ply.comments.begin(), ply.comments.end(), text) != ply.comments.end();
  };
  EXPECT_TRUE(has_comment(std::string("simslam ") + SIMSLAM_VERSION));
  EXPECT_TRUE(has_comment("scene test_scene"));
}

TEST_F(ExportTest, ObjReloadsWithTheSameGeometryTexturesAndMaterials) {
  const Scene scene = TestScene();
  const fs::path out = dir_ / "obj";
  ExportScene(scene, (out / "scene.obj").string());
  EXPECT_EQ(ListTree(out), (std::set<std::string>{"scene.obj", "scene.mtl", "scene_textures",
                                                  "scene_textures/texture_0.png"}));

  MeshLoadOptions options;
  options.add_default_lights = false;
  const Scene back = LoadMeshFile((out / "scene.obj").string(), options);
  EXPECT_EQ(back.TriangleCount(), scene.TriangleCount());
  EXPECT_LT((back.Bounds().min - scene.Bounds().min).norm(), kPositionTol);
  EXPECT_LT((back.Bounds().max - scene.Bounds().max).norm(), kPositionTol);
  ASSERT_EQ(back.meshes.size(), 3u);
  ASSERT_EQ(back.textures.size(), 1u);
  EXPECT_EQ(back.textures[0].image, Checker());

  for (const Mesh& original : scene.meshes) {
    const auto it = std::find_if(back.meshes.begin(), back.meshes.end(),
                                 [&](const Mesh& m) { return m.name == original.name; });
    ASSERT_NE(it, back.meshes.end()) << original.name;
    EXPECT_EQ(it->triangles.size(), original.triangles.size());
    const Material& want = scene.materials[original.material];
    const Material& got = back.materials.at(it->material);
    EXPECT_EQ(got.name, want.name);
    EXPECT_LT((got.base_color - want.base_color).norm(), kMaterialTol) << want.name;
    EXPECT_LT((got.emission - want.emission).norm(), kMaterialTol) << want.name;
    EXPECT_NEAR(got.roughness, want.roughness, kRoughnessTol) << want.name;
    EXPECT_EQ(got.texture >= 0, want.texture >= 0) << want.name;
  }
  // Colours only in some meshes are left out of the OBJ (readers mis-assign
  // them); the plain meshes must not come back black.
  for (const Mesh& mesh : back.meshes) EXPECT_TRUE(mesh.colors.empty()) << mesh.name;
  // The floor normals point up again after the y-up round trip.
  const Mesh& floor =
      *std::find_if(back.meshes.begin(), back.meshes.end(), [](const Mesh& m) { return m.name == "floor"; });
  for (const Eigen::Vector3f& n : floor.normals) EXPECT_LT((n - Eigen::Vector3f::UnitZ()).norm(), kNormalTol);
  EXPECT_NEAR(back.FloorArea(), scene.FloorArea(), kMaterialTol);
}

TEST_F(ExportTest, ObjKeepsVertexColoursWhenEveryMeshHasThem) {
  Scene scene = TestScene();
  scene.meshes = {scene.meshes[1], scene.meshes[1]};
  scene.meshes[1].name = "box_2";
  for (Eigen::Vector3f& p : scene.meshes[1].positions) p.z() += 1.f;
  const std::string path = (dir_ / "colored.obj").string();
  ExportScene(scene, path);
  const Scene back = LoadMeshFile(path);
  ASSERT_EQ(back.meshes.size(), 2u);
  for (size_t m = 0; m < 2; ++m) {
    const Mesh& original = scene.meshes[m];
    const Mesh& mesh = back.meshes[m];
    ASSERT_EQ(mesh.colors.size(), mesh.positions.size());
    size_t matched = 0;
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      for (size_t j = 0; j < original.positions.size(); ++j) {
        if ((mesh.positions[i] - original.positions[j]).norm() < kPositionTol) {
          EXPECT_EQ(mesh.colors[i], original.colors[j]) << original.name << " vertex " << j;
          ++matched;
        }
      }
    }
    EXPECT_EQ(matched, original.positions.size()) << original.name;
  }
}

TEST_F(ExportTest, ReexportIntoAnExistingTextureFolderKeepsOtherFiles) {
  const fs::path out = dir_ / "obj";
  fs::create_directories(out / "scene_textures");
  std::ofstream(out / "scene_textures" / "mine.txt") << "not ours";
  ExportScene(TestScene(), (out / "scene.obj").string());
  ExportScene(TestScene(), (out / "scene.obj").string());
  EXPECT_EQ(ListTree(out),
            (std::set<std::string>{"scene.obj", "scene.mtl", "scene_textures", "scene_textures/texture_0.png",
                                   "scene_textures/mine.txt"}));
}

TEST_F(ExportTest, FailedObjExportLeavesNothingBehind) {
  // A directory squatting on the OBJ's temporary name makes the last write
  // fail after the textures and the MTL are already written.
  const fs::path blocker = dir_ / (".scene.tmp" + std::to_string(::getpid()) + ".obj");
  fs::create_directories(blocker);
  EXPECT_THROW(ExportScene(TestScene(), (dir_ / "scene.obj").string()), InputError);
  EXPECT_EQ(ListTree(dir_), (std::set<std::string>{blocker.filename().string()}));
}

TEST_F(ExportTest, UnknownExtensionIsAnInputErrorAndWritesNothing) {
  const std::string path = (dir_ / "scene.stl").string();
  try {
    ExportScene(TestScene(), path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": unknown scene export format '.stl' (expected .ply or .obj)");
  }
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(ExportTest, UnwritablePlyPathIsAnInputError) {
  std::ofstream(dir_ / "file") << "x";
  EXPECT_THROW(ExportScene(TestScene(), (dir_ / "file" / "scene.ply").string()), InputError);
  EXPECT_EQ(ListTree(dir_), (std::set<std::string>{"file"}));
}

}  // namespace
}  // namespace simslam
