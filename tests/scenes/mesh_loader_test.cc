// Mesh loading through assimp on files the tests write themselves (OBJ+MTL
// with a texture, PLY with vertex colours, glTF, GLB with an embedded PNG,
// COLLADA, FBX): known triangle counts, up-axis and unit conversion, materials,
// textures, lights; and the error for every kind of broken input.
#include "simslam/scenes/mesh_loader.h"

#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "test_support.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

// Coordinates in the test files are small decimals; after one exact axis
// permutation and a scale they are off by float rounding only.
constexpr float kPositionTol = 1e-5f;
constexpr float kNormalTol = 1e-5f;
constexpr float kMaterialTol = 1e-6f;
// A Blinn-Phong exponent of 98 maps to roughness (2 / 100)^(1/4).
constexpr float kRoughnessNs98 = 0.376060309f;

// A 4x2 texture with a distinct colour per pixel.
ImageRgb8 TestTexture() {
  ImageRgb8 image(4, 2, 3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      image.at(x, y, 0) = static_cast<uint8_t>(40 * x);
      image.at(x, y, 1) = static_cast<uint8_t>(100 + 50 * y);
      image.at(x, y, 2) = static_cast<uint8_t>(200 - 30 * x);
    }
  }
  return image;
}

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t chunk = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) chunk |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) chunk |= static_cast<uint8_t>(bytes[i + 2]);
    out += kAlphabet[(chunk >> 18) & 63];
    out += kAlphabet[(chunk >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(chunk >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[chunk & 63] : '=';
  }
  return out;
}

template <typename T>
void AppendRaw(std::string* out, const std::vector<T>& values) {
  out->append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

void PadTo4(std::string* s, char fill) {
  while (s->size() % 4 != 0) *s += fill;
}

const Mesh* FindMesh(const Scene& scene, const std::string& name) {
  for (const Mesh& mesh : scene.meshes) {
    if (mesh.name == name) return &mesh;
  }
  return nullptr;
}

const Material* FindMaterial(const Scene& scene, const std::string& name) {
  for (const Material& m : scene.materials) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

void ExpectVecNear(const Eigen::Vector3f& actual, const Eigen::Vector3f& expected, float tol) {
  EXPECT_NEAR(actual.x(), expected.x(), tol) << actual.transpose();
  EXPECT_NEAR(actual.y(), expected.y(), tol) << actual.transpose();
  EXPECT_NEAR(actual.z(), expected.z(), tol) << actual.transpose();
}

// The InputError message of `fn`, or "" when it does not throw one.
template <typename Fn>
std::string InputErrorOf(Fn fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

class MeshLoaderTest : public test::TempDirTest {
 protected:
  // A y-up room piece: a textured 2 x 3 m floor quad at y = 0 and an
  // emissive table top triangle at y = 1.
  std::string WriteRoomObj(const std::string& texture_name = "tex.png") const {
    WriteImage((dir_ / "tex.png").string(), TestTexture());
    Write("room.mtl", "newmtl wood\nKd 0.5 0.25 1.0\nNs 98\nmap_Kd " + texture_name +
                          "\n"
                          "newmtl plain\nKd 0.2 0.4 0.6\nKe 1 2 3\n");
    return Write("room.obj",
                 "mtllib room.mtl\n"
                 "o floor\n"
                 "v 0 0 0\nv 2 0 0\nv 2 0 -3\nv 0 0 -3\n"
                 "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                 "usemtl wood\n"
                 "f 1/1 2/2 3/3 4/4\n"
                 "o table\n"
                 "v 0 1 0\nv 1 1 0\nv 0 1 -1\n"
                 "usemtl plain\n"
                 "f 5 6 7\n");
  }
};

TEST_F(MeshLoaderTest, ObjWithMtlAndTextureComesOutZUpWithMaterials) {
  const Scene scene = LoadMeshFile(WriteRoomObj());
  EXPECT_EQ(scene.name, "room");
  EXPECT_EQ(scene.TriangleCount(), 3u);
  ASSERT_EQ(scene.meshes.size(), 2u);

  // y-up (x, y, z) becomes z-up (x, -z, y): the floor spans y in [0, 3].
  const Box3 bounds = scene.Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(0, 0, 0), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(2, 3, 1), kPositionTol);

  const Mesh* floor = FindMesh(scene, "floor");
  const Mesh* table = FindMesh(scene, "table");
  ASSERT_NE(floor, nullptr);
  ASSERT_NE(table, nullptr);
  EXPECT_EQ(floor->semantic, SemanticClass::kFloor);
  EXPECT_EQ(table->semantic, SemanticClass::kTable);
  EXPECT_NE(floor->instance_id, table->instance_id);
  EXPECT_GE(std::min(floor->instance_id, table->instance_id), 1);
  EXPECT_NEAR(scene.FloorArea(), 6.0, kPositionTol);

  // The floor faces up in the z-up world, and its uvs stayed with the corners.
  ASSERT_EQ(floor->normals.size(), floor->positions.size());
  ASSERT_EQ(floor->uvs.size(), floor->positions.size());
  for (const Eigen::Vector3f& n : floor->normals) ExpectVecNear(n, Eigen::Vector3f::UnitZ(), kNormalTol);
  int far_corner_uvs = 0;
  for (size_t i = 0; i < floor->positions.size(); ++i) {
    if ((floor->positions[i] - Eigen::Vector3f(2, 3, 0)).norm() < kPositionTol) {
      EXPECT_NEAR(floor->uvs[i].x(), 1.f, kMaterialTol);
      EXPECT_NEAR(floor->uvs[i].y(), 1.f, kMaterialTol);
      ++far_corner_uvs;
    }
  }
  EXPECT_EQ(far_corner_uvs, 1);

  ASSERT_EQ(scene.textures.size(), 1u);
  EXPECT_EQ(scene.textures[0].image, TestTexture());
  const Material& wood = scene.materials.at(floor->material);
  EXPECT_EQ(wood.name, "wood");
  EXPECT_EQ(wood.texture, 0);
  ExpectVecNear(wood.base_color, Eigen::Vector3f(0.5f, 0.25f, 1.f), kMaterialTol);
  EXPECT_NEAR(wood.roughness, kRoughnessNs98, kMaterialTol);
  const Material& plain = scene.materials.at(table->material);
  EXPECT_EQ(plain.texture, -1);
  ExpectVecNear(plain.base_color, Eigen::Vector3f(0.2f, 0.4f, 0.6f), kMaterialTol);
  ExpectVecNear(plain.emission, Eigen::Vector3f(1, 2, 3), kMaterialTol);

  // No lights in the file: the default sun and ceiling lamp.
  ASSERT_EQ(scene.lights.size(), 2u);
  EXPECT_EQ(scene.lights[0].type, Light::Type::kSun);
  EXPECT_EQ(scene.lights[1].type, Light::Type::kPoint);
  std::string why;
  EXPECT_TRUE(scene.IsValid(&why)) << why;
}

TEST_F(MeshLoaderTest, ScaleAndOffsetApplyAfterTheAxisConversion) {
  MeshLoadOptions options;
  options.scale = 2.0;
  options.offset = Eigen::Vector3d(1, -1, 0.5);
  const Scene scene = LoadMeshFile(WriteRoomObj(), options);
  const Box3 bounds = scene.Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(1, -1, 0.5f), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(5, 5, 2.5f), kPositionTol);
  EXPECT_NEAR(scene.FloorArea(), 24.0, kPositionTol);
}

TEST_F(MeshLoaderTest, ForcedZUpKeepsFileCoordinates) {
  // Explicit metres per unit win over the file.
  const MeshLoadOptions options{.up_axis = "z", .unit_scale = 0.5};
  const Box3 bounds = LoadMeshFile(WriteRoomObj(), options).Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(0, 0, -1.5f), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(1, 0.5f, 0), kPositionTol);
}

TEST_F(MeshLoaderTest, AsciiPlyKeepsVertexColoursAndIsZUp) {
  const std::string path = Write("quad.ply",
                                 "ply\nformat ascii 1.0\n"
                                 "element vertex 4\n"
                                 "property float x\nproperty float y\nproperty float z\n"
                                 "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                                 "element face 2\nproperty list uchar int vertex_indices\n"
                                 "end_header\n"
                                 "0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 2 0 0 255\n0 1 2 10 20 30\n"
                                 "3 0 1 2\n3 0 2 3\n");
  const Scene scene = LoadMeshFile(path);
  EXPECT_EQ(scene.TriangleCount(), 2u);
  EXPECT_EQ(scene.VertexCount(), 4u);
  const Box3 bounds = scene.Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(0, 0, 0), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(1, 1, 2), kPositionTol);
  ASSERT_EQ(scene.meshes.size(), 1u);
  const Mesh& mesh = scene.meshes[0];
  ASSERT_EQ(mesh.colors.size(), 4u);
  const std::vector<std::pair<Eigen::Vector3f, std::array<uint8_t, 3>>> expected = {
      {{0, 0, 0}, {255, 0, 0}},
      {{1, 0, 0}, {0, 255, 0}},
      {{1, 1, 2}, {0, 0, 255}},
      {{0, 1, 2}, {10, 20, 30}}};
  for (const auto& [position, color] : expected) {
    bool found = false;
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      if ((mesh.positions[i] - position).norm() < kPositionTol) {
        EXPECT_EQ(mesh.colors[i], color) << position.transpose();
        found = true;
      }
    }
    EXPECT_TRUE(found) << position.transpose();
  }
}

TEST_F(MeshLoaderTest, GltfIsYUpAndAppliesNodeTransformsAndLights) {
  // One triangle in the x-y plane of the file, moved 2 m along file -z (which
  // is world +y), a base colour and a point light at file (1, 2, 3).
  std::string buffer;
  AppendRaw(&buffer, std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0});
  AppendRaw(&buffer, std::vector<uint16_t>{0, 1, 2, 0});  // last index is padding
  const std::string json = R"({
    "asset": {"version": "2.0"},
    "extensionsUsed": ["KHR_lights_punctual"],
    "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1, 0.5, 0.25], "intensity": 4}]}},
    "scene": 0,
    "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"name": "tri", "mesh": 0, "translation": [0, 0, -2]},
              {"name": "lamp", "translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}}],
    "meshes": [{"name": "tri", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
    "materials": [{"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0.25, 0.5, 0.75, 1],
                   "metallicFactor": 0, "roughnessFactor": 0.3}}],
    "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,)" +
                           Base64(buffer) + R"("}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                    {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]},
                  {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]
  })";
  const Scene scene = LoadMeshFile(Write("tri.gltf", json));
  ASSERT_EQ(scene.TriangleCount(), 1u);
  const Box3 bounds = scene.Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(0, 2, 0), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(1, 2, 1), kPositionTol);
  const Mesh& mesh = scene.meshes[0];
  // The file triangle faces file +z; in the world that is -y.
  for (const Eigen::Vector3f& n : mesh.normals) ExpectVecNear(n, Eigen::Vector3f(0, -1, 0), kNormalTol);
  const Material& m = scene.materials.at(mesh.material);
  ExpectVecNear(m.base_color, Eigen::Vector3f(0.25f, 0.5f, 0.75f), kMaterialTol);
  EXPECT_NEAR(m.roughness, 0.3f, kMaterialTol);

  ASSERT_EQ(scene.lights.size(), 1u);  // the file's light replaces the defaults
  const Light& light = scene.lights[0];
  EXPECT_EQ(light.type, Light::Type::kPoint);
  ExpectVecNear(light.position, Eigen::Vector3f(1, -3, 2), kPositionTol);
  EXPECT_NEAR(light.intensity, 4.f, kMaterialTol);
  ExpectVecNear(light.color, Eigen::Vector3f(1, 0.5f, 0.25f), kMaterialTol);
}

TEST_F(MeshLoaderTest, GlbEmbeddedPngTextureIsDecoded) {
  const std::string png_path = (dir_ / "embedded.png").string();
  WriteImage(png_path, TestTexture());
  const std::string png = ReadFileBytes(png_path);
  fs::remove(png_path);  // the loader must not find it as a file

  std::string bin;
  AppendRaw(&bin, std::vector<float>{0, 0, 0, 1, 0, 0, 1, 0, -1, 0, 0, -1});  // y = 0 quad
  AppendRaw(&bin, std::vector<float>{0, 0, 1, 0, 1, 1, 0, 1});
  AppendRaw(&bin, std::vector<uint16_t>{0, 1, 2, 0, 2, 3});
  const size_t png_offset = bin.size();
  bin += png;
  PadTo4(&bin, '\0');
  std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "meshes": [{"name": "rug", "primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2,
                "material": 0}]}],
    "materials": [{"name": "rug", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
    "textures": [{"source": 0}],
    "images": [{"bufferView": 3, "mimeType": "image/png"}],
    "buffers": [{"byteLength": )" +
                     std::to_string(bin.size()) + R"(}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                    {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                    {"buffer": 0, "byteOffset": 80, "byteLength": 12},
                    {"buffer": 0, "byteOffset": )" +
                     std::to_string(png_offset) + R"(, "byteLength": )" + std::to_string(png.size()) + R"(}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                   "min": [0, 0, -1], "max": [1, 0, 0]},
                  {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                  {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}]})";
  PadTo4(&json, ' ');
  std::string glb = "glTF";
  const auto u32 = [&glb](uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  u32(static_cast<uint32_t>(json.size()));
  glb += "JSON";
  glb += json;
  u32(static_cast<uint32_t>(bin.size()));
  glb += std::string("BIN\0", 4);
  glb += bin;

  const Scene scene = LoadMeshFile(Write("rug.glb", glb));
  EXPECT_EQ(scene.TriangleCount(), 2u);
  const Box3 bounds = scene.Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(0, 0, 0), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(1, 1, 0), kPositionTol);
  ASSERT_EQ(scene.textures.size(), 1u);
  EXPECT_EQ(scene.textures[0].image, TestTexture());
  const Material& m = scene.materials.at(scene.meshes[0].material);
  EXPECT_EQ(m.texture, 0);
  ExpectVecNear(m.base_color, Eigen::Vector3f::Ones(), kMaterialTol);
}

TEST_F(MeshLoaderTest, ColladaZUpCentimetresComeOutZUpMetres) {
  // assimp applies <unit> and turns COLLADA to y-up; "auto" turns it back.
  const std::string path = Write("tri.dae", R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri">
      <mesh>
        <source id="tri-pos">
          <float_array id="tri-pos-array" count="9">0 0 0 100 0 0 0 0 200</float_array>
          <technique_common>
            <accessor source="#tri-pos-array" count="3" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
        <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="tri-node" name="tri"><instance_geometry url="#tri"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)");
  const Scene scene = LoadMeshFile(path);
  EXPECT_EQ(scene.TriangleCount(), 1u);
  const Box3 bounds = scene.Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(0, 0, 0), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(1, 0, 2), kPositionTol);
}

// An ASCII FBX of one y-up triangle (written by assimp's exporter) with its
// UpAxis and UnitScaleFactor (centimetres per unit) set as given.
std::string FbxText(const fs::path& dir, int up_axis, double cm_per_unit) {
  const std::string obj = (dir / "fbx_source.obj").string();
  std::ofstream(obj) << "o tri\nv 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n";
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(obj, 0);
  const std::string fbx = (dir / "fbx_source.fbx").string();
  if (scene == nullptr || Assimp::Exporter().Export(scene, "fbxa", fbx) != AI_SUCCESS) return "";
  std::string text = ReadFileBytes(fbx);
  const auto set = [&text](const std::string& property, const std::string& value) {
    const size_t start = text.find("P: \"" + property + "\"");
    const size_t comma = text.rfind(',', text.find('\n', start));
    if (start == std::string::npos || comma < start) return false;
    text.replace(comma + 1, text.find('\n', start) - comma - 1, " " + value);
    return true;
  };
  if (!set("UpAxis", std::to_string(up_axis)) || !set("UnitScaleFactor", std::to_string(cm_per_unit)))
    return "";
  return text;
}

TEST_F(MeshLoaderTest, FbxFollowsItsUpAxisAndUnitMetadata) {
  // Metres, y-up (Blender's export): 1 x 2 m, standing up in the world.
  const std::string y_up_m = FbxText(dir_, 1, 100.0);
  ASSERT_FALSE(y_up_m.empty());
  Box3 bounds = LoadMeshFile(Write("y_up_m.fbx", y_up_m)).Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(0, 0, 0), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(1, 0, 2), kPositionTol);
  // Centimetres, z-up (3ds Max style): the file's y stays y, at 1/100.
  const std::string z_up_cm = FbxText(dir_, 2, 1.0);
  ASSERT_FALSE(z_up_cm.empty());
  bounds = LoadMeshFile(Write("z_up_cm.fbx", z_up_cm)).Bounds();
  ExpectVecNear(bounds.min, Eigen::Vector3f(0, 0, 0), kPositionTol);
  ExpectVecNear(bounds.max, Eigen::Vector3f(0.01f, 0.02f, 0), kPositionTol);
  // An explicit unit_scale wins over the metadata.
  MeshLoadOptions options;
  options.unit_scale = 1.0;
  bounds = LoadMeshFile((dir_ / "z_up_cm.fbx").string(), options).Bounds();
  ExpectVecNear(bounds.max, Eigen::Vector3f(1, 2, 0), kPositionTol);
}

TEST_F(MeshLoaderTest, MissingTextureWarnsOnceAndFallsBackToBaseColour) {
  const std::string path = WriteRoomObj("no_such_texture.png");
  // A second material using the same missing file must not warn again.
  Write("room.mtl",
        "newmtl wood\nKd 0.5 0.25 1.0\nmap_Kd no_such_texture.png\n"
        "newmtl plain\nKd 0.2 0.4 0.6\nmap_Kd no_such_texture.png\n");
  testing::internal::CaptureStderr();
  const Scene scene = LoadMeshFile(path);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(scene.TriangleCount(), 3u);
  EXPECT_TRUE(scene.textures.empty());
  const Material* wood = FindMaterial(scene, "wood");
  ASSERT_NE(wood, nullptr);
  EXPECT_EQ(wood->texture, -1);
  ExpectVecNear(wood->base_color, Eigen::Vector3f(0.5f, 0.25f, 1.f), kMaterialTol);
  EXPECT_NE(err.find("no_such_texture.png"), std::string::npos) << err;
  EXPECT_NE(err.find(path), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST_F(MeshLoaderTest, MissingFileNamesIt) {
  const std::string path = (dir_ / "nope.obj").string();
  EXPECT_EQ(InputErrorOf([&] { LoadMeshFile(path); }), path + ": no such file");
}

TEST_F(MeshLoaderTest, EmptyFileIsAnError) {
  const std::string path = Write("empty.obj", "");
  EXPECT_EQ(InputErrorOf([&] { LoadMeshFile(path); }), path + ": file is empty");
}

TEST_F(MeshLoaderTest, GarbageIsAnErrorNamingTheFile) {
  std::string garbage;
  for (int i = 0; i < 512; ++i) garbage += static_cast<char>((i * 7919 + 13) % 256);
  const std::string path = Write("garbage.ply", garbage);
  const std::string message = InputErrorOf([&] { LoadMeshFile(path); });
  // PLY files are checked by simslam's own reader before assimp sees them.
  EXPECT_EQ(message, path + ": not a PLY file (first line is not 'ply')");
  const std::string stl = Write("garbage.stl", garbage);
  const std::string stl_message = InputErrorOf([&] { LoadMeshFile(stl); });
  EXPECT_EQ(stl_message.rfind(stl + ": cannot load mesh: ", 0), 0u) << stl_message;
  EXPECT_EQ(stl_message.find('\n'), std::string::npos) << stl_message;
}

TEST_F(MeshLoaderTest, TextWithoutFacesContainsNoTriangles) {
  const std::string words = Write("words.obj", "this is not an obj file at all, just some words\nand more\n");
  EXPECT_EQ(InputErrorOf([&] { LoadMeshFile(words); }), words + ": contains no triangles");
  const std::string lines = Write("lines.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nl 1 2 3\n");
  EXPECT_EQ(InputErrorOf([&] { LoadMeshFile(lines); }), lines + ": contains no triangles");
}

TEST_F(MeshLoaderTest, NanVertexIsNamed) {
  const std::string path = Write("broken.obj", "o broken\nv 0 0 0\nv 1 0 0\nv 1 nan 1\nf 1 2 3\n");
  EXPECT_EQ(InputErrorOf([&] { LoadMeshFile(path); }), path + ": vertex 2 of mesh 'broken' is not finite");
  const std::string inf = Write("inf.obj", "o far\nv 0 0 0\nv inf 0 0\nv 1 1 1\nf 1 2 3\n");
  EXPECT_EQ(InputErrorOf([&] { LoadMeshFile(inf); }), inf + ": vertex 1 of mesh 'far' is not finite");
}

TEST_F(MeshLoaderTest, NoDefaultLightsWhenAskedNot) {
  MeshLoadOptions options;
  options.add_default_lights = false;
  EXPECT_TRUE(LoadMeshFile(WriteRoomObj(), options).lights.empty());
}

TEST(MeshLoadOptionsTest, IsValidRejectsBadValues) {
  std::string why;
  EXPECT_TRUE(MeshLoadOptions{}.IsValid(&why)) << why;
  MeshLoadOptions o;
  o.up_axis = "x";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("up_axis"), std::string::npos);
  o = {};
  o.scale = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("scale"), std::string::npos);
  o = {};
  o.unit_scale = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.offset.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(InputErrorOf([&] { LoadMeshFile("whatever.obj", o); }).find("whatever.obj: offset"),
            std::string::npos);
}

TEST(AddDefaultLightsTest, LampHangsUnderTheCeilingAtTheCentre) {
  constexpr float kRoomHeight = 2.5f;
  Scene scene;
  Mesh box;
  box.positions = {{0, 0, 0}, {4, 0, 0}, {4, 2, kRoomHeight}};
  box.triangles = {{0, 1, 2}};
  scene.meshes.push_back(box);
  scene.materials.emplace_back();
  AddDefaultLights(&scene);
  ASSERT_EQ(scene.lights.size(), 2u);
  const Light& sun = scene.lights[0];
  EXPECT_EQ(sun.type, Light::Type::kSun);
  EXPECT_NEAR(sun.direction.norm(), 1.f, kNormalTol);
  EXPECT_LT(sun.direction.z(), 0.f);  // from above
  const Light& lamp = scene.lights[1];
  EXPECT_EQ(lamp.type, Light::Type::kPoint);
  ExpectVecNear(lamp.position, Eigen::Vector3f(2, 1, kRoomHeight - 0.3f), kPositionTol);
  EXPECT_FLOAT_EQ(lamp.intensity, Light{}.intensity);  // a 2.5 m room keeps the default
}

}  // namespace
}  // namespace simslam
