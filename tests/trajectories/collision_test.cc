// CollisionChecker known answers on box rooms built in code.
#include "simslam/trajectories/collision.h"

#include <gtest/gtest.h>

#include <cmath>

#include "box_scenes.h"

namespace simslam {
namespace {

// Vertices are floats: centimetre-scale coordinates carry ~1e-7 relative error.
constexpr double kDistanceTol = 1e-5;

TEST(CollisionCheckerTest, ClearanceIsDistanceToNearestWall) {
  const CollisionChecker checker(testing::BoxRoom());
  // 1.0 to the west wall, 1.2 to the floor, 1.5 to the south wall.
  EXPECT_NEAR(checker.Clearance({1.0, 1.5, 1.2}), 1.0, kDistanceTol);
  const std::optional<ClosestPoint> closest = checker.Closest({1.0, 1.5, 1.2});
  ASSERT_TRUE(closest.has_value());
  EXPECT_NEAR((closest->point - Eigen::Vector3d(0.0, 1.5, 1.2)).norm(), 0.0, kDistanceTol);
  EXPECT_EQ(checker.Clearance({1.0, 1.5, 1.2}, 0.5), 0.5);  // capped: nothing within 0.5 m
  EXPECT_FALSE(checker.Closest({1.0, 1.5, 1.2}, 0.5).has_value());
}

TEST(CollisionCheckerTest, ClearanceToAnEdgeIsDiagonal) {
  Scene scene = testing::BoxRoom();
  testing::AddBox(&scene, {2.0f, 2.0f, 0.0f}, {2.2f, 2.2f, 2.5f}, "pillar");
  const CollisionChecker checker(scene);
  // Nearest is the pillar's vertical edge at (2.2, 2.2): sqrt(0.3^2 + 0.3^2).
  EXPECT_NEAR(checker.Clearance({2.5, 2.5, 1.0}), std::sqrt(0.18), kDistanceTol);
}

TEST(CollisionCheckerTest, RayHitsOppositeWall) {
  const CollisionChecker checker(testing::BoxRoom());
  const std::optional<RayHit> hit = checker.CastRay({1.0, 1.5, 1.2}, {2.0, 0.0, 0.0});
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->distance, 3.0, kDistanceTol);
  EXPECT_NEAR(std::abs(hit->normal.x()), 1.0, kDistanceTol);
  EXPECT_FALSE(checker.CastRay({1.0, 1.5, 1.2}, {1.0, 0.0, 0.0}, 2.5).has_value());
  ASSERT_TRUE(checker.FloorHeight({1.0, 1.5, 1.2}).has_value());
  EXPECT_NEAR(*checker.FloorHeight({1.0, 1.5, 1.2}), 0.0, kDistanceTol);
}

TEST(CollisionCheckerTest, PacketsOfRaysHitWhereSingleRaysDo) {
  Scene scene = testing::BoxRoom();
  testing::AddBox(&scene, {2.0f, 2.0f, 0.0f}, {2.2f, 2.2f, 2.5f}, "pillar");
  const CollisionChecker checker(scene);
  // A fan of 37 rays (two packets and a partial one) from outside the
  // room: those facing it hit its outer wall, the rest miss. CastRay is the
  // independent path.
  const Eigen::Vector3d origin(-1.0, 1.5, 1.2);
  std::vector<Eigen::Vector3f> directions;
  for (int k = 0; k < 37; ++k) {
    const double yaw = 0.17 * k, pitch = -0.6 + 0.05 * k;
    directions.push_back(
        Eigen::Vector3d(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch))
            .cast<float>()
            .normalized());
  }
  std::vector<float> distances;
  checker.CastRays(origin, directions, &distances);
  ASSERT_EQ(distances.size(), directions.size());
  int misses = 0;
  for (size_t k = 0; k < directions.size(); ++k) {
    const std::optional<RayHit> hit = checker.CastRay(origin, directions[k].cast<double>());
    ASSERT_EQ(hit.has_value(), std::isfinite(distances[k])) << "ray " << k;
    if (hit) {
      EXPECT_NEAR(distances[k], hit->distance, kDistanceTol) << "ray " << k;
    }
    misses += !hit;
  }
  EXPECT_GT(misses, 0);  // the fan tests both outcomes
  EXPECT_LT(misses, 37);
}

TEST(CollisionCheckerTest, SegmentSweepFindsClosestApproach) {
  const CollisionChecker checker(testing::BoxRoom());
  // Ends 0.3 m from the east wall (x = 4); everything else is further.
  const SegmentClearance tight = checker.CheckSegment({1.0, 1.5, 1.2}, {3.7, 1.5, 1.2}, 0.5);
  EXPECT_FALSE(tight.clear);
  EXPECT_NEAR(tight.min_clearance_m, 0.3, kDistanceTol);
  EXPECT_NEAR((tight.where - Eigen::Vector3d(3.7, 1.5, 1.2)).norm(), 0.0, kDistanceTol);
  EXPECT_TRUE(checker.CheckSegment({1.0, 1.5, 1.2}, {3.7, 1.5, 1.2}, 0.25).clear);
  // Through the wall and out: touches it.
  const SegmentClearance through = checker.CheckSegment({3.0, 1.5, 1.2}, {5.0, 1.5, 1.2}, 0.3);
  EXPECT_FALSE(through.clear);
  EXPECT_LT(through.min_clearance_m, 0.01);
}

TEST(CollisionCheckerTest, EmptySceneIsFreeEverywhere) {
  const CollisionChecker checker(Scene{});
  EXPECT_TRUE(std::isinf(checker.Clearance({0.0, 0.0, 0.0})));
  EXPECT_FALSE(checker.CastRay({0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}).has_value());
  EXPECT_TRUE(checker.CheckSegment({0.0, 0.0, 0.0}, {5.0, 0.0, 0.0}, 0.3).clear);
}

}  // namespace
}  // namespace simslam
