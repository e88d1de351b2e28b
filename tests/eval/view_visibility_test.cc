// The view metric's visibility test against answers that do not depend on
// it: a GT cloud scored against itself with exact poses scores ~0 at any
// density, a convex room (nothing can hide) equals a field-of-view-only
// reference computed here by analytic ray-box intersection, and a wall
// behind another is hidden.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "simslam/eval/run_eval.h"
#include "simslam/eval/view_metric.h"

namespace simslam {
namespace {

// The targets (METRICS.md 6): a GT cloud against itself < 3 mm, its
// 1/2/5 cm voxelisations within 5 mm of each other, the convex room within
// 2 % of the field-of-view-only figure for every pick.
constexpr double kSelfScoreMax = 0.003;
constexpr double kDensitySpread = 0.005;
constexpr double kConvexRelative = 0.02;
constexpr double kSampleSpacing = 0.01;  // GT clouds drawn from the meshes at 1 cm
constexpr uint64_t kSeed = 7;

// The room [0, 4] x [0, 3] x [0, 2.5] as 12 triangles.
constexpr double kRoom[3] = {4.0, 3.0, 2.5};

void AddBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, PlyData* mesh) {
  const int base = static_cast<int>(mesh->positions.size());
  for (int i = 0; i < 8; ++i)
    mesh->positions.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  // Two triangles per face, corners as bit patterns of (x, y, z).
  const int faces[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
  for (const auto& f : faces) {
    mesh->faces.emplace_back(base + f[0], base + f[1], base + f[2]);
    mesh->faces.emplace_back(base + f[0], base + f[2], base + f[3]);
  }
}

PlyData Room() {
  PlyData mesh;
  AddBox(Eigen::Vector3f::Zero(), Eigen::Vector3f(kRoom[0], kRoom[1], kRoom[2]), &mesh);
  return mesh;
}

// The room with a pillar in it: things hide behind the pillar.
PlyData RoomWithPillar() {
  PlyData mesh = Room();
  AddBox(Eigen::Vector3f(1.8f, 1.2f, 0.0f), Eigen::Vector3f(2.4f, 1.8f, 2.5f), &mesh);
  return mesh;
}

// 320x240, 90 deg horizontal field of view (the robot camera).
CameraModel RobotCamera() {
  CameraModel camera;
  camera.width = 320;
  camera.height = 240;
  camera.fx = camera.fy = 160.0;
  camera.cx = 159.5;
  camera.cy = 119.5;
  return camera;
}

// A level OpenCV camera at `position` with heading `yaw` (0 = +x) and a
// slight downward pitch, so floor, walls and ceiling are all in view.
SE3d Camera(const Eigen::Vector3d& position, double yaw) {
  const Eigen::Matrix3d R_world_body = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                       Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return SE3d(Eigen::Quaterniond(R_world_body * R_world_cvcamera_looking_x()), position);
}

// Cameras around the room, facing across it and along its walls.
std::vector<SE3d> Tour() {
  std::vector<SE3d> poses;
  for (int i = 0; i < 12; ++i) {
    const double a = 2.0 * M_PI * i / 12.0;
    poses.push_back(Camera({2.0 + 1.3 * std::cos(a), 1.5 + 0.9 * std::sin(a), 1.2}, a + 2.0));
  }
  return poses;
}

// The centroid of the cloud's points in each voxel (a voxel-filtered map).
std::vector<Eigen::Vector3f> Voxelise(const std::vector<Eigen::Vector3f>& cloud, double voxel) {
  std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3d, int>> cells;
  for (const Eigen::Vector3f& p : cloud) {
    auto& [sum, count] =
        cells[{static_cast<int>(std::floor(p.x() / voxel)), static_cast<int>(std::floor(p.y() / voxel)),
               static_cast<int>(std::floor(p.z() / voxel))}];
    if (count == 0) sum.setZero();
    sum += p.cast<double>();
    ++count;
  }
  std::vector<Eigen::Vector3f> out;
  for (const auto& [key, cell] : cells) out.push_back((cell.first / cell.second).cast<float>());
  return out;
}

TEST(ViewVisibilityTest, GroundTruthScoredAgainstItselfIsPerfectAtAnyDensity) {
  const PlyData mesh = RoomWithPillar();
  const auto gt = CreateMeshRaycaster(mesh);
  const std::vector<Eigen::Vector3f> cloud = SampleMeshSurface(mesh, kSampleSpacing, kSeed);
  const std::vector<SE3d> poses = Tour();
  // The cloud as sampled (random, 1 cm), then voxel-filtered: voxel centroids
  // at edges and corners lie off the surface, so coarser copies score a few
  // mm, but no longer metres through gaps in the z-buffer.
  std::vector<double> scores;
  for (const double voxel : {0.0, 0.01, 0.02, 0.05}) {
    const ViewMetricResult r =
        EvaluateViewMetric(voxel > 0 ? Voxelise(cloud, voxel) : cloud, poses, poses, RobotCamera(), *gt);
    SCOPED_TRACE("voxel " + std::to_string(voxel));
    EXPECT_TRUE(r.map_spacing_measured);
    EXPECT_GT(r.all.n, r.points / 2);  // the tour sees most of the room
    EXPECT_GT(r.hidden, 0u);           // the pillar does hide something
    if (voxel == 0.0) {
      for (const ViewMetricValues* v : {&r.first, &r.last, &r.closest, &r.all})
        EXPECT_LT(v->ame, kSelfScoreMax);
    }
    scores.push_back(r.all.ame);
  }
  EXPECT_LT(*std::max_element(scores.begin(), scores.end()) - *std::min_element(scores.begin(), scores.end()),
            kDensitySpread);
}

// Distance from `origin` along the unit `direction` to the inside of the
// room box: the smallest positive exit distance over the three slabs.
double RoomExit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
  double t = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (direction[a] > 0) t = std::min(t, (kRoom[a] - origin[a]) / direction[a]);
    if (direction[a] < 0) t = std::min(t, -origin[a] / direction[a]);
  }
  return t;
}

// METRICS.md 6-7 with visibility = field of view and range only, written
// from the definitions: per point the first/last/closest/mean distance over
// the frames that see it, then the RMS over points.
struct Reference {
  double first = 0, last = 0, closest = 0, all = 0;
  size_t n = 0;
};
Reference FieldOfViewReference(const std::vector<Eigen::Vector3f>& map, const std::vector<SE3d>& poses,
                               const CameraModel& camera, double max_range) {
  Reference ref;
  for (const Eigen::Vector3f& m_f : map) {
    const Eigen::Vector3d m = m_f.cast<double>();
    double first = -1, last = 0, closest = 0, closest_range = 1e30, sum = 0;
    int seen = 0;
    for (const SE3d& T : poses) {
      const Eigen::Vector3d p_camera = T.Inverse() * m;
      if (p_camera.z() <= 0 || p_camera.norm() > max_range) continue;
      const long u = std::lround(camera.fx * p_camera.x() / p_camera.z() + camera.cx);
      const long v = std::lround(camera.fy * p_camera.y() / p_camera.z() + camera.cy);
      if (u < 0 || u >= camera.width || v < 0 || v >= camera.height) continue;
      const Eigen::Vector3d ray = (m - T.translation()).normalized();
      const Eigen::Vector3d f = T.translation() + RoomExit(T.translation(), ray) * ray;
      const double d = (m - f).norm();
      if (first < 0) first = d;
      last = d;
      if ((m - T.translation()).norm() < closest_range) {
        closest_range = (m - T.translation()).norm();
        closest = d;
      }
      sum += d;
      ++seen;
    }
    if (seen == 0) continue;
    ++ref.n;
    ref.first += first * first;
    ref.last += last * last;
    ref.closest += closest * closest;
    ref.all += (sum / seen) * (sum / seen);
  }
  for (double* v : {&ref.first, &ref.last, &ref.closest, &ref.all}) *v = std::sqrt(*v / ref.n);
  return ref;
}

TEST(ViewVisibilityTest, ConvexRoomEqualsTheFieldOfViewOnlyReference) {
  // The estimate: the room sampled at 2 cm with its +x wall 5 cm too far
  // out. Exact poses, so every error comes from the moved wall.
  constexpr float kWallShift = 0.05f;
  const auto gt = CreateMeshRaycaster(Room());
  std::vector<Eigen::Vector3f> map = Voxelise(SampleMeshSurface(Room(), kSampleSpacing, kSeed), 0.02);
  for (Eigen::Vector3f& p : map) {
    if (p.x() > kRoom[0] - 0.015f) p.x() += kWallShift;
  }
  const std::vector<SE3d> poses = Tour();
  const ViewMetricOptions options;
  const ViewMetricResult r = EvaluateViewMetric(map, poses, poses, RobotCamera(), *gt, options);
  const Reference ref = FieldOfViewReference(map, poses, RobotCamera(), options.max_range_m);
  ASSERT_GT(ref.all, 0.005);  // the moved wall is in view
  EXPECT_NEAR(static_cast<double>(r.all.n), static_cast<double>(ref.n), kConvexRelative * ref.n);
  EXPECT_NEAR(r.first.ame, ref.first, kConvexRelative * ref.first);
  EXPECT_NEAR(r.last.ame, ref.last, kConvexRelative * ref.last);
  EXPECT_NEAR(r.closest.ame, ref.closest, kConvexRelative * ref.closest);
  EXPECT_NEAR(r.all.ame, ref.all, kConvexRelative * ref.all);
  // The metric's own field-of-view mode is the same reference.
  ViewMetricOptions fov = options;
  fov.visibility = Visibility::kFieldOfView;
  const ViewMetricResult r_fov = EvaluateViewMetric(map, poses, poses, RobotCamera(), *gt, fov);
  EXPECT_EQ(r_fov.all.n, ref.n);
  EXPECT_NEAR(r_fov.all.ame, ref.all, 1e-4);
}

TEST(ViewVisibilityTest, WallBehindAnotherIsHiddenAtAnyDistance) {
  // Two parallel walls facing a camera at x = 0; the front one, at
  // x = near, covers the back one (x = near + 1) in the whole image. The
  // map holds both walls exactly; the GT only the back one, so a back-wall
  // point taken as seen would score against itself (0) and front-wall
  // points score 1 m. Every back-wall point must be hidden.
  const CameraModel camera = RobotCamera();
  for (const float near : {0.4f, 1.0f, 3.0f}) {
    SCOPED_TRACE("front wall at " + std::to_string(near));
    PlyData back;
    AddBox(Eigen::Vector3f(near + 1.0f, -20, -20), Eigen::Vector3f(near + 1.01f, 20, 20), &back);
    const auto gt = CreateMeshRaycaster(back);
    std::vector<Eigen::Vector3f> map;
    constexpr float kSpacing = 0.02f;
    const float half = 1.2f * near + 0.5f;  // the front wall fills the 90 deg view
    size_t front_points = 0;
    for (float y = -half; y <= half; y += kSpacing) {
      for (float z = -half; z <= half; z += kSpacing) {
        map.emplace_back(near, y, z);
        ++front_points;
      }
    }
    for (float y = -half; y <= half; y += kSpacing) {
      for (float z = -half; z <= half; z += kSpacing) map.emplace_back(near + 1.0f, y, z);
    }
    const std::vector<SE3d> poses = {SE3d(R_world_cvcamera_looking_x(), Eigen::Vector3d::Zero())};
    const ViewMetricResult r = EvaluateViewMetric(map, poses, poses, camera, *gt);
    EXPECT_NEAR(r.map_spacing_m, kSpacing, 1e-4);
    // The front-wall points in view, by the field-of-view-only mode on the
    // front wall alone.
    ViewMetricOptions fov;
    fov.visibility = Visibility::kFieldOfView;
    const std::vector<Eigen::Vector3f> front(map.begin(),
                                             map.begin() + static_cast<std::ptrdiff_t>(front_points));
    const size_t front_in_view = EvaluateViewMetric(front, poses, poses, camera, *gt, fov).all.n;
    // Exactly those are scored, each at least 1 m in front of the GT along
    // its ray (a back-wall point taken as seen would score 0).
    EXPECT_EQ(r.all.n, front_in_view);
    EXPECT_GT(r.all.ame_stats.min, 1.0 - 1e-3);
  }
}

}  // namespace
}  // namespace simslam
