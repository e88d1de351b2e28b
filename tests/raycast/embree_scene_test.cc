// The shared Embree scene: known hit distances in a box, packets equal to
// single rays, and the error policy for bad meshes.
#include "simslam/raycast/embree_scene.h"

#include <gtest/gtest.h>

#include <cmath>

namespace simslam {
namespace {

constexpr float kFloatTolerance = 1e-5f;  // float rays over a few metres

// The box [0, 4] x [0, 3] x [0, 2] as 12 triangles.
void AddBox(EmbreeScene* scene) {
  std::vector<Eigen::Vector3f> positions;
  for (int i = 0; i < 8; ++i)
    positions.emplace_back(i & 1 ? 4.0f : 0.0f, i & 2 ? 3.0f : 0.0f, i & 4 ? 2.0f : 0.0f);
  const int faces[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
  std::vector<Eigen::Vector3i> triangles;
  for (const auto& f : faces) {
    triangles.emplace_back(f[0], f[1], f[2]);
    triangles.emplace_back(f[0], f[2], f[3]);
  }
  scene->AddTriangles(0, positions, triangles);
  scene->Commit();
}

TEST(EmbreeSceneTest, RaysFromInsideABoxHitItsWallsAtKnownDistances) {
  EmbreeScene scene;
  AddBox(&scene);
  const Eigen::Vector3f origin(1.0f, 1.0f, 0.5f);
  EXPECT_NEAR(*scene.Cast(origin, Eigen::Vector3f::UnitX()), 3.0f, kFloatTolerance);
  EXPECT_NEAR(*scene.Cast(origin, -Eigen::Vector3f::UnitY()), 1.0f, kFloatTolerance);
  EXPECT_NEAR(*scene.Cast(origin, Eigen::Vector3f::UnitZ()), 1.5f, kFloatTolerance);
  // Towards the corner (4, 3, 2): it is reached at the corner's distance.
  const Eigen::Vector3f to_corner = Eigen::Vector3f(4, 3, 2) - origin;
  EXPECT_NEAR(*scene.Cast(origin, to_corner.normalized()), to_corner.norm(), 1e-4f);
  // Shorter than the wall: no hit.
  EXPECT_FALSE(scene.Cast(origin, Eigen::Vector3f::UnitX(), 2.9f).has_value());
}

TEST(EmbreeSceneTest, PacketsEqualSingleRaysAndMissesAreInfinite) {
  EmbreeScene scene;
  AddBox(&scene);
  const Eigen::Vector3f origin(2.0f, 1.5f, 1.0f);
  std::vector<Eigen::Vector3f> directions;
  for (int i = 0; i < 37; ++i) {  // two full packets and a partial one
    const float a = 0.17f * static_cast<float>(i);
    directions.push_back(Eigen::Vector3f(std::cos(a), std::sin(a), 0.3f * std::sin(3.0f * a)).normalized());
  }
  std::vector<float> distances(directions.size());
  scene.CastFrom(origin, directions.data(), directions.size(), distances.data());
  for (size_t i = 0; i < directions.size(); ++i)
    EXPECT_EQ(distances[i], *scene.Cast(origin, directions[i])) << i;
  // From outside, looking away: nothing.
  const Eigen::Vector3f away(1.0f, 0.0f, 0.0f);
  const Eigen::Vector3f outside(10.0f, 1.0f, 1.0f);
  float miss = 0.0f;
  scene.CastFrom(outside, &away, 1, &miss);
  EXPECT_TRUE(std::isinf(miss));
}

TEST(EmbreeSceneTest, AFaceReferringToAMissingVertexIsAnEmbreeErrorNamingIt) {
  EmbreeScene scene;
  try {
    scene.AddTriangles(3, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 1, 5}});
    FAIL() << "no error";
  } catch (const EmbreeError& e) {
    EXPECT_STREQ(e.what(), "embree: mesh 3 face 1 refers to vertex 5 of 3");
  }
}

}  // namespace
}  // namespace simslam
