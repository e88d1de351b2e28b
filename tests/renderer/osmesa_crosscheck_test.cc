// The rasterizer and the ray tracer agree on the geometry of the default
// apartment: two independent renderers, one truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "simslam/renderer/renderer.h"
#include "simslam/scenes/scene_config.h"

namespace simslam {
namespace {

constexpr double kMaxMedianDifference = 0.001;  // metres
constexpr double kPixelTolerance = 0.01;        // metres
constexpr double kMinFractionWithin = 0.99;
constexpr int kEdgeMargin = 2;  // pixels excluded around depth edges
// A neighbour this much nearer or farther (relative) marks a depth edge.
constexpr double kEdgeJumpRatio = 0.02;
constexpr double kMinInstanceAgreement = 0.99;
constexpr double kCameraHeight = 1.2;  // metres above the floor

// Pixels within kEdgeMargin of a depth discontinuity or a no-hit pixel in
// `depth`, where a rasterizer and a ray tracer may legitimately pick
// different surfaces for a pixel centre on a silhouette.
std::vector<bool> NearEdges(const ImageF32& depth) {
  const int w = depth.width, h = depth.height;
  std::vector<bool> edge(static_cast<size_t>(w) * h, false);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float z = depth.at(x, y);
      bool jump = z <= 0.0f;
      if (x + 1 < w) jump |= std::abs(depth.at(x + 1, y) - z) > kEdgeJumpRatio * z;
      if (y + 1 < h) jump |= std::abs(depth.at(x, y + 1) - z) > kEdgeJumpRatio * z;
      if (!jump) continue;
      for (int v = std::max(y - kEdgeMargin, 0); v <= std::min(y + kEdgeMargin + 1, h - 1); ++v) {
        for (int u = std::max(x - kEdgeMargin, 0); u <= std::min(x + kEdgeMargin + 1, w - 1); ++u) {
          edge[static_cast<size_t>(v) * w + u] = true;
        }
      }
    }
  }
  return edge;
}

TEST(OsmesaCrossCheckTest, DepthMatchesEmbreeInsideTheDefaultApartment) {
  const Scene scene = DefaultScene();
  ASSERT_FALSE(scene.rooms.empty());
  RenderOptions options = RenderOptions::Preset("fast");
  options.gt_only = true;
  auto embree = CreateRenderer("embree", scene, options);
  auto osmesa = CreateRenderer("osmesa", scene, options);
  const CameraModel camera = CameraModel::FromHfov(160, 120, 70.0 * std::numbers::pi / 180.0);

  int poses = 0;
  for (const Room& room : scene.rooms) {
    const Eigen::Vector2f centre = 0.5f * (room.min + room.max);
    for (double yaw : {0.3, 2.2, 4.1}) {
      const Eigen::Vector3d position(centre.x(), centre.y(), kCameraHeight);
      const Eigen::Vector3d target = position + Eigen::Vector3d(std::cos(yaw), std::sin(yaw), -0.15);
      const SE3d T_world_camera = LookAt(position, target);
      const Frame reference = embree->Render(camera, T_world_camera);
      const Frame frame = osmesa->Render(camera, T_world_camera);
      const std::vector<bool> edge = NearEdges(reference.depth_z);
      std::vector<double> differences;
      int within = 0, same_instance = 0;
      for (size_t i = 0; i < edge.size(); ++i) {
        if (edge[i]) continue;
        const double difference = std::abs(frame.depth_z.data[i] - reference.depth_z.data[i]);
        differences.push_back(difference);
        within += difference < kPixelTolerance;
        same_instance += frame.instance.data[i] == reference.instance.data[i];
      }
      ASSERT_GT(differences.size(), edge.size() / 2) << room.name << " yaw " << yaw;
      std::nth_element(differences.begin(), differences.begin() + differences.size() / 2, differences.end());
      const double n = static_cast<double>(differences.size());
      EXPECT_LT(differences[differences.size() / 2], kMaxMedianDifference) << room.name << " yaw " << yaw;
      EXPECT_GE(within / n, kMinFractionWithin) << room.name << " yaw " << yaw;
      EXPECT_GE(same_instance / n, kMinInstanceAgreement) << room.name << " yaw " << yaw;
      ++poses;
    }
  }
  EXPECT_GE(poses, 6);
}

}  // namespace
}  // namespace simslam
