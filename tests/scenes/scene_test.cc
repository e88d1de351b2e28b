// Scene statistics with known answers (counts, bounds, floor area), the
// fingerprint's sensitivity to every kind of content, and IsValid's reasons.
#include "simslam/scenes/scene.h"

#include <gtest/gtest.h>

#include <limits>
#include <set>
#include <string>

namespace simslam {
namespace {

constexpr double kAreaTol = 1e-6;
constexpr float kPositionTol = 1e-6f;

// A 2 x 3 m floor slab (top and bottom faces), a wall triangle and a
// ramp tilted 60 degrees, with one texture and one light.
Scene TestScene() {
  Scene scene;
  scene.name = "test";
  scene.textures.push_back({"t", ImageRgb8(2, 2, 3, 100)});
  Material floor_material;
  floor_material.texture = 0;
  scene.materials = {floor_material, Material{}};
  Mesh slab;
  slab.name = "floor";
  slab.semantic = SemanticClass::kFloor;
  slab.positions = {{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0}, {0, 0, -0.1f}, {2, 0, -0.1f}, {2, 3, -0.1f}};
  slab.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}};  // two up, one down
  slab.uvs.assign(slab.positions.size(), Eigen::Vector2f(0.5f, 0.5f));
  slab.instance_id = 1;
  Mesh ramp;
  ramp.name = "floor_ramp";
  ramp.semantic = SemanticClass::kFloor;
  // Rises 1 m over 0.577 m: 60 degrees, steeper than a floor.
  ramp.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0.57735f, 1}};
  ramp.triangles = {{0, 1, 2}};
  ramp.instance_id = 2;
  Mesh wall;
  wall.name = "wall";
  wall.semantic = SemanticClass::kWall;
  wall.positions = {{0, 0, 0}, {0, 0, 2.5f}, {5, 0, 0}};
  wall.triangles = {{0, 2, 1}};
  wall.material = 1;
  wall.instance_id = 3;
  scene.meshes = {slab, ramp, wall};
  scene.lights.emplace_back();
  return scene;
}

TEST(SceneTest, CountsAndBounds) {
  const Scene scene = TestScene();
  EXPECT_EQ(scene.TriangleCount(), 5u);
  EXPECT_EQ(scene.VertexCount(), 13u);
  const Box3 bounds = scene.Bounds();
  EXPECT_LT((bounds.min - Eigen::Vector3f(0, 0, -0.1f)).norm(), kPositionTol);
  EXPECT_LT((bounds.max - Eigen::Vector3f(5, 3, 2.5f)).norm(), kPositionTol);
  EXPECT_TRUE(Scene{}.Bounds().Empty());
}

TEST(SceneTest, FloorAreaCountsUpwardFloorTrianglesOrRooms) {
  Scene scene = TestScene();
  // The slab's top only: its underside faces down, the ramp is too steep and
  // the wall is not floor.
  EXPECT_NEAR(scene.FloorArea(), 6.0, kAreaTol);
  // With a floor plan, the room rectangles are the answer.
  scene.rooms.push_back({"a", {0, 0}, {4, 2.5f}, 2.6f});
  scene.rooms.push_back({"b", {4, 0}, {5, 1}, 2.6f});
  EXPECT_NEAR(scene.FloorArea(), 11.0, kAreaTol);
}

TEST(SceneTest, HashSeesEveryKindOfContentButNotTheName) {
  const Scene base = TestScene();
  const uint64_t h = base.Hash();
  EXPECT_EQ(TestScene().Hash(), h);
  Scene renamed = base;
  renamed.name = "other";
  EXPECT_EQ(renamed.Hash(), h);

  std::vector<Scene> changed(9, base);
  changed[0].meshes[0].positions[1].x() += 1e-3f;
  changed[1].meshes[0].uvs[0].y() = 0.25f;
  changed[2].materials[1].base_color.x() = 0.1f;
  changed[3].textures[0].image.at(1, 1, 2) = 101;
  changed[4].lights[0].intensity = 11.f;
  changed[5].rooms.push_back({"r", {0, 0}, {1, 1}, 2.5f});
  changed[6].meshes[2].semantic = SemanticClass::kDoorFrame;
  changed[7].ambient = 0.2f;
  // The same vertices moved from one mesh to the next are different content.
  changed[8].meshes[1].positions.push_back(changed[8].meshes[2].positions.front());
  changed[8].meshes[2].positions.erase(changed[8].meshes[2].positions.begin());
  std::set<uint64_t> hashes{h};
  for (size_t i = 0; i < changed.size(); ++i) {
    EXPECT_TRUE(hashes.insert(changed[i].Hash()).second) << "change " << i << " did not change the hash";
  }
}

TEST(SceneTest, IsValidNamesWhatIsWrong) {
  std::string why;
  EXPECT_TRUE(TestScene().IsValid(&why)) << why;

  Scene bad_index = TestScene();
  bad_index.meshes[2].triangles[0] = {0, 1, 3};
  EXPECT_FALSE(bad_index.IsValid(&why));
  EXPECT_EQ(why, "mesh 'wall': triangle 0 has a vertex index out of range");

  Scene nan = TestScene();
  nan.meshes[1].positions[2].z() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(nan.IsValid(&why));
  EXPECT_EQ(why, "mesh 'floor_ramp': vertex 2 is not finite");

  Scene no_material = TestScene();
  no_material.meshes[0].material = 2;
  EXPECT_FALSE(no_material.IsValid(&why));
  EXPECT_EQ(why, "mesh 'floor' refers to missing material 2");

  Scene no_texture = TestScene();
  no_texture.materials[1].texture = 1;
  EXPECT_FALSE(no_texture.IsValid(&why));
  EXPECT_EQ(why, "material 1 ('') refers to missing texture 1");

  Scene short_normals = TestScene();
  short_normals.meshes[2].normals = {Eigen::Vector3f::UnitY()};
  EXPECT_FALSE(short_normals.IsValid(&why));
  EXPECT_EQ(why, "mesh 'wall': normal count != vertex count");

  Scene dark = TestScene();
  dark.lights[0].intensity = -1.f;
  EXPECT_FALSE(dark.IsValid(&why));
  EXPECT_EQ(why, "point light 0 has negative power");
}

TEST(SceneTest, NamesAreStableAndDistinct) {
  EXPECT_STREQ(SemanticClassName(SemanticClass::kDoorFrame), "door_frame");
  EXPECT_STREQ(SemanticClassName(SemanticClass::kObject), "object");
  std::set<std::string> names;
  for (int c = 0; c <= static_cast<int>(SemanticClass::kObject); ++c) {
    names.insert(SemanticClassName(static_cast<SemanticClass>(c)));
  }
  EXPECT_EQ(names.size(), static_cast<size_t>(SemanticClass::kObject) + 1);
  EXPECT_STREQ(LightTypeName(Light::Type::kPoint), "point");
  EXPECT_STREQ(LightTypeName(Light::Type::kSpot), "spot");
  EXPECT_STREQ(LightTypeName(Light::Type::kArea), "area");
  EXPECT_STREQ(LightTypeName(Light::Type::kSun), "sun");
}

}  // namespace
}  // namespace simslam
