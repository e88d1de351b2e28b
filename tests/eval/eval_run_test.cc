// `eval run` on a synthetic box-room dataset built here: a run whose world is
// a known rigid motion of the truth, with a map shifted towards the cameras,
// some frames dropped and biased depth, checked against the known answers;
// the GT fallbacks, bad input and the self-contained report.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <regex>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/core/tum.h"
#include "simslam/eval/run_eval.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

constexpr double kAlignTolerance = 1e-6;  // Umeyama on exact, rigidly moved positions
constexpr double kFloatTolerance = 1e-5;  // float map points and rays over ~5 m
constexpr double kDepthTolerance = 1e-3;  // 16-bit PNG quantisation, 0.2 mm at 5000 per metre
// The sampled mesh surface has random gaps (~5 mm mean NN distance at 1 cm spacing).
constexpr double kSampledGtTolerance = 0.01;
// A voxelised GT cloud puts the hit at the voxel centroid's projection on the ray.
constexpr double kVoxelTolerance = 0.01;

// The room: x in [-2, 3], y in [-1.5, 1.5], z in [0, 2.5].
const Eigen::Vector3d kRoomLo(-2.0, -1.5, 0.0);
const Eigen::Vector3d kRoomHi(3.0, 1.5, 2.5);
constexpr double kCloudSpacing_m = 0.05;
constexpr int kFrames = 20;
// The map is the GT cloud moved this far along -x, towards the cameras.
constexpr double kMapShift_m = 0.05;
// Frames the run did not track.
const std::vector<int> kDroppedFrames = {5, 6, 7, 12};
constexpr float kGtDepth_m = 2.0f;
constexpr float kEstDepth_m = 2.2f;  // AbsRel 0.1

// A narrow camera (half diagonal field of view atan(0.125)) that, looking
// along +x, sees only the far wall x = 3: there, a point kMapShift_m in
// front of the wall is off by kMapShift_m / cos(angle to the axis).
CameraModel NarrowCamera() {
  CameraModel camera;
  camera.width = 40;
  camera.height = 30;
  camera.fx = camera.fy = 200.0;
  camera.cx = 19.5;
  camera.cy = 14.5;
  return camera;
}
const double kMaxViewError_m = kMapShift_m * std::hypot(1.0, std::hypot(20.0, 15.0) / 200.0);

PlyData BoxMesh() {
  PlyData mesh;
  for (int i = 0; i < 8; ++i) {
    mesh.positions.emplace_back((i & 1 ? kRoomHi : kRoomLo).x(), (i & 2 ? kRoomHi : kRoomLo).y(),
                                (i & 4 ? kRoomHi : kRoomLo).z());
  }
  // Two triangles per face of the box; vertex i has bit 0 = x, 1 = y, 2 = z.
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

// Points on a kCloudSpacing_m grid on the six faces of the box.
std::vector<Eigen::Vector3f> BoxCloud() {
  std::vector<Eigen::Vector3f> cloud;
  const Eigen::Vector3d size = kRoomHi - kRoomLo;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3;
    const int v = (axis + 2) % 3;
    const int nu = static_cast<int>(std::lround(size[u] / kCloudSpacing_m));
    const int nv = static_cast<int>(std::lround(size[v] / kCloudSpacing_m));
    for (const double level : {kRoomLo[axis], kRoomHi[axis]}) {
      for (int i = 0; i <= nu; ++i) {
        for (int j = 0; j <= nv; ++j) {
          Eigen::Vector3d p;
          p[axis] = level;
          p[u] = kRoomLo[u] + i * kCloudSpacing_m;
          p[v] = kRoomLo[v] + j * kCloudSpacing_m;
          cloud.push_back(p.cast<float>());
        }
      }
    }
  }
  return cloud;
}

std::vector<StampedPose> GroundTruth() {
  std::vector<StampedPose> poses;
  for (int i = 0; i < kFrames; ++i) {
    const Eigen::Vector3d position(-1.0 + 0.05 * i, 0.15 * std::cos(i / 3.0),
                                   1.25 + 0.15 * std::sin(i / 2.0));
    poses.push_back({SecondsToNs(100.0 + 0.1 * i), SE3d(R_world_cvcamera_looking_x(), position)});
  }
  return poses;
}

// The SLAM's world: the GT world turned 30 degrees about z and moved.
SE3d T_estworld_gtworld() {
  return SE3d(Eigen::Matrix3d(Eigen::AngleAxisd(std::numbers::pi / 6.0, Eigen::Vector3d::UnitZ())),
              Eigen::Vector3d(0.3, -0.2, 0.1));
}

void WriteDepth(const fs::path& path, float depth_m) {
  const CameraModel camera = NarrowCamera();
  WriteImage(path.string(), EncodeDepth(ImageF32(camera.width, camera.height, 1, depth_m)));
}

class EvalRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / (std::string("simslam_eval_run_") +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    seq_ = root_ / "seq";
    run_ = root_ / "run";
    report_ = root_ / "report";
    fs::create_directories(seq_ / "depth");
    fs::create_directories(run_ / "depth");
    WriteSequence();
    WriteRun();
  }
  void TearDown() override { fs::remove_all(root_); }

  void WriteSequence() {
    const std::vector<StampedPose> gt = GroundTruth();
    WriteTumTrajectory((seq_ / "groundtruth.txt").string(), gt);
    std::string associations;
    for (const StampedPose& pose : gt) {
      char stamp[32];
      std::snprintf(stamp, sizeof stamp, "%.6f", NsToSeconds(pose.t_ns));
      associations += std::string(stamp) + " rgb/" + stamp + ".png " + stamp + " depth/" + stamp + ".png\n";
    }
    WriteFileAtomic((seq_ / "associations.txt").string(), associations);
    // As the generator writes it, with keys eval does not use.
    const CameraModel c = NarrowCamera();
    WriteFileAtomic((seq_ / "calibration.yaml").string(),
                    "# test calibration\nwidth: " + std::to_string(c.width) +
                        "\nheight: " + std::to_string(c.height) +
                        "\nfx: 200\nfy: 200\ncx: 19.5\ncy: 14.5\ndistortion: none\ncoeffs: []\n"
                        "depth_scale: 5000\ndepth_kind: depth_z\ncamera_height: 1.25\nfloor_z: 0\n"
                        "depth_sensor:\n  model: none\nrgb_sensor:\n  tone_map: true\n  seed: 7\n");
    WritePly((seq_ / "scene.ply").string(), BoxMesh());
    PlyData cloud;
    cloud.positions = BoxCloud();
    WritePly((seq_ / "gt_cloud.ply").string(), cloud);
    WriteDepth(seq_ / "depth" / "100.000000.png", kGtDepth_m);
    WriteDepth(seq_ / "depth" / "100.100000.png", kGtDepth_m);
  }

  void WriteRun() {
    const SE3d T = T_estworld_gtworld();
    std::vector<StampedPose> est;
    const std::vector<StampedPose> gt = GroundTruth();
    for (int i = 0; i < kFrames; ++i) {
      if (std::find(kDroppedFrames.begin(), kDroppedFrames.end(), i) != kDroppedFrames.end()) continue;
      est.push_back({gt[i].t_ns, T * gt[i].T_world_camera});
    }
    WriteTumTrajectory((run_ / "trajectory.txt").string(), est);
    PlyData map;
    for (const Eigen::Vector3f& p : BoxCloud()) {
      map.positions.push_back((T * (p.cast<double>() - Eigen::Vector3d(kMapShift_m, 0, 0))).cast<float>());
    }
    WritePly((run_ / "map.ply").string(), map);
    WriteDepth(run_ / "depth" / "100.000000.png", kEstDepth_m);
    WriteDepth(run_ / "depth" / "100.100000.png", kEstDepth_m);
    WriteFileAtomic((run_ / "run.json").string(), "{\"tracked_fraction\": 0.8, \"system\": \"test\"}\n");
  }

  nlohmann::json EvaluateAndRead() {
    WriteRunReport(report_.string(), EvaluateRun(seq_.string(), run_.string()));
    return nlohmann::json::parse(ReadFileBytes((report_ / "metrics.json").string()));
  }

  fs::path root_, seq_, run_, report_;
};

TEST_F(EvalRunTest, KnownAnswersOfARigidlyMovedRunWithAShiftedMap) {
  const nlohmann::json m = EvaluateAndRead();
  EXPECT_EQ(m["schema"], "simslam.eval/2");
  EXPECT_EQ(m["kind"], "run");
  const size_t tracked = kFrames - kDroppedFrames.size();
  EXPECT_EQ(m["gt_poses"], kFrames);
  EXPECT_EQ(m["matched"], tracked);
  EXPECT_DOUBLE_EQ(m["tracked_fraction"].get<double>(), static_cast<double>(tracked) / kFrames);
  EXPECT_DOUBLE_EQ(m["run_reported_tracked_fraction"].get<double>(), 0.8);

  // The run's world is a rigid motion of the truth: SE3 alignment undoes it.
  EXPECT_EQ(m["alignment"]["type"], "se3");
  EXPECT_LT(m["ate"]["rmse"].get<double>(), kAlignTolerance);
  EXPECT_LT(m["rpe_trans"]["rmse"].get<double>(), kAlignTolerance);
  for (const char* key : {"rpe_rot_deg", "e_trans", "e_rot_deg_per_m", "kitti", "rpe_delta"})
    EXPECT_TRUE(m.contains(key)) << key;

  // Only the far wall is in view, its points kMapShift_m in front of it.
  for (const char* pick : {"first", "last", "closest", "all"}) {
    for (const char* metric : {"ame_view", "rme_view"}) {
      const double v = m[metric][pick]["rmse"].get<double>();
      EXPECT_GE(v, kMapShift_m - kFloatTolerance) << metric << " " << pick;
      EXPECT_LE(v, kMaxViewError_m + kFloatTolerance) << metric << " " << pick;
    }
    EXPECT_GT(m["view"]["n"][pick].get<size_t>(), 0u);
  }
  EXPECT_EQ(m["view"]["gt_surface"], "scene.ply (mesh)");
  EXPECT_EQ(m["view"]["no_hit"], 0);
  // The other five walls are never in view; they are counted, not dropped.
  EXPECT_GT(m["view"]["never_seen"].get<size_t>(), 0u);
  EXPECT_EQ(m["view"]["never_seen"].get<size_t>() + m["view"]["n"]["all"].get<size_t>(),
            m["view"]["points"].get<size_t>());

  // Walls parallel to the shift stay on their grid; the far wall is kMapShift_m off.
  EXPECT_GT(m["ame_nn"]["rmse"].get<double>(), 0.0);
  EXPECT_LE(m["ame_nn"]["max"].get<double>(), kMapShift_m + kFloatTolerance);
  EXPECT_TRUE(m["ame_nn_no_floor"].is_object());
  EXPECT_EQ(m["map"]["gt_source"], "gt_cloud.ply");

  ASSERT_TRUE(m["depth"].is_object());
  EXPECT_EQ(m["depth"]["images"], 2);
  EXPECT_NEAR(m["depth"]["all"]["abs_rel"].get<double>(), (kEstDepth_m - kGtDepth_m) / kGtDepth_m,
              kDepthTolerance);
  EXPECT_DOUBLE_EQ(m["depth"]["all"]["delta1"].get<double>(), 1.0);
}

TEST_F(EvalRunTest, ReportIsSelfContainedHtmlWithPlots) {
  EvaluateAndRead();
  const std::string html = ReadFileBytes((report_ / "report.html").string());
  EXPECT_NE(html.find("<!DOCTYPE html>"), std::string::npos);
  EXPECT_NE(html.find("<svg"), std::string::npos);
  // The four kinds of plot and the table values.
  for (const char* title :
       {"Trajectory (top-down)", "ATE over time", "ATE histogram", "Map error (top-down)"})
    EXPECT_NE(html.find(title), std::string::npos) << title;
  EXPECT_NE(html.find("ATE [m]"), std::string::npos);
  // Nothing is fetched: no src/href to another host and no scripts.
  const std::regex external(R"((src|href)\s*=\s*["']?\s*(https?:)?//)", std::regex::icase);
  EXPECT_FALSE(std::regex_search(html, external));
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
}

TEST_F(EvalRunTest, FallsBackToTheSampledMeshAndToVoxels) {
  // Without gt_cloud.ply AME_nn uses points sampled on scene.ply.
  fs::remove(seq_ / "gt_cloud.ply");
  nlohmann::json m = EvaluateAndRead();
  EXPECT_NE(m["map"]["gt_source"].get<std::string>().find("scene.ply"), std::string::npos);
  EXPECT_LE(m["ame_nn"]["rmse"].get<double>(), kMapShift_m + kSampledGtTolerance);
  EXPECT_EQ(m["view"]["gt_surface"], "scene.ply (mesh)");

  // Without scene.ply the view rays are cast into the GT cloud's voxels.
  PlyData cloud;
  cloud.positions = BoxCloud();
  WritePly((seq_ / "gt_cloud.ply").string(), cloud);
  fs::remove(seq_ / "scene.ply");
  m = EvaluateAndRead();
  EXPECT_NE(m["view"]["gt_surface"].get<std::string>().find("voxels"), std::string::npos);
  EXPECT_NEAR(m["ame_view"]["all"]["rmse"].get<double>(), kMapShift_m, kVoxelTolerance);
}

TEST_F(EvalRunTest, WithoutMapAndDepthTheTrajectoryIsStillScored) {
  fs::remove(run_ / "map.ply");
  fs::remove_all(run_ / "depth");
  const nlohmann::json m = EvaluateAndRead();
  EXPECT_LT(m["ate"]["rmse"].get<double>(), kAlignTolerance);
  for (const char* key : {"ame_nn", "ame_nn_no_floor", "ame_view", "rme_view", "view", "depth"})
    EXPECT_TRUE(m[key].is_null()) << key;
  ASSERT_EQ(m["notes"].size(), 1u);
  EXPECT_NE(m["notes"][0].get<std::string>().find("no map.ply"), std::string::npos);
}

TEST_F(EvalRunTest, MissingTrajectoryIsAnInputError) {
  fs::remove(run_ / "trajectory.txt");
  try {
    EvaluateRun(seq_.string(), run_.string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              run_.string() + ": no trajectory.txt (expected the SLAM run's output folder)");
  }
}

TEST_F(EvalRunTest, CalibrationNeedsTheIntrinsicsOnly) {
  const SequenceCalibration c = ReadSequenceCalibration((seq_ / "calibration.yaml").string());
  EXPECT_EQ(c.camera.width, 40);
  EXPECT_DOUBLE_EQ(c.camera.fx, 200.0);
  EXPECT_DOUBLE_EQ(c.depth_scale, 5000.0);
  EXPECT_FALSE(c.max_range_m.has_value());

  const std::string path = (root_ / "bad.yaml").string();
  WriteFileAtomic(path, "width: 40\nheight: 30\nfy: 200\ncx: 19.5\ncy: 14.5\n");
  try {
    ReadSequenceCalibration(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing required key 'fx'"), std::string::npos) << e.what();
  }
  WriteFileAtomic(path, "width: 40\nheight: 30\nfx: 200\nfy: 200\ncx: 19.5\ncy: 14.5\nmax_range: 4.5\n");
  EXPECT_DOUBLE_EQ(ReadSequenceCalibration(path).max_range_m.value(), 4.5);
}

TEST(SampleMeshSurfaceTest, PointsLieOnTheMeshWithTheRequestedDensity) {
  PlyData square;
  square.positions = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}};
  square.faces = {{0, 1, 2}, {0, 2, 3}};
  const double spacing = 0.1;
  const std::vector<Eigen::Vector3f> points = SampleMeshSurface(square, spacing, 1);
  EXPECT_EQ(points.size(), 200u);  // 2 m^2 / (0.1 m)^2
  for (const Eigen::Vector3f& p : points) {
    EXPECT_EQ(p.z(), 0.0f);
    EXPECT_TRUE(p.x() >= 0.0f && p.x() <= 2.0f && p.y() >= 0.0f && p.y() <= 1.0f);
  }
  EXPECT_EQ(SampleMeshSurface(square, spacing, 1), points);  // seeded
}

}  // namespace
}  // namespace simslam
