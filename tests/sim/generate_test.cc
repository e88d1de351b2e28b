// End-to-end tests of `simslam generate` on a 30-frame 80x60 sequence: the
// dataset layout parses, depth and clouds land on the mesh, the grid's
// occupied cells are walls, and runs are byte-identical whether whole,
// resumed after a stop, or sharded and merged; calibration.yaml's camera height
// is the configured one.
#include "simslam/sim/generate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>

#include "generate_fixture.h"
#include "simslam/core/camera.h"
#include "simslam/core/grid.h"
#include "simslam/core/hash.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/core/tum.h"
#include "simslam/scenes/mesh_loader.h"
#include "simslam/sim/ground_truth.h"
#include "simslam/trajectories/collision.h"

namespace simslam {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;
using namespace simslam::testing;

// Back-projected depth lies on the mesh within this (TUM depth quantises to
// 0.2 mm; the rest is float rounding of rays and poses).
constexpr double kOnMeshTolerance = 0.002;
constexpr double kOnMeshFraction = 0.99;
// groundtruth.txt writes 9 decimals.
constexpr double kUnitQuaternionTolerance = 1e-6;
constexpr double kGridHeightStep = 0.05;  // m between the heights probed above an occupied cell

std::vector<std::string> Lines(const std::string& path) {
  std::istringstream in(ReadFileBytes(path));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  }
  return lines;
}

std::vector<std::string> Words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

CameraModel CalibrationCamera(const std::string& dir) {
  const YAML::Node calib = YAML::LoadFile(dir + "/calibration.yaml");
  CameraModel camera;
  camera.width = calib["width"].as<int>();
  camera.height = calib["height"].as<int>();
  camera.fx = calib["fx"].as<double>();
  camera.fy = calib["fy"].as<double>();
  camera.cx = calib["cx"].as<double>();
  camera.cy = calib["cy"].as<double>();
  return camera;
}

class GenerateTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    config_path_ = new std::string(WriteConfig(*dir_, TestConfigText()));
    reference_ = new std::string(*dir_ / "reference");
    ConfigOverrides overrides;
    overrides.max_frames = kTestFrames;
    config_ = new GenerateConfig(LoadGenerateConfig(*config_path_, overrides));
    summary_ = new GenerateSummary(Generate(*config_, QuietOptions(*reference_)));
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete config_;
    delete reference_;
    delete config_path_;
    delete dir_;
  }
  static std::string Ref(const std::string& name) { return *reference_ + "/" + name; }

  static TempDir* dir_;
  static std::string* config_path_;
  static std::string* reference_;
  static GenerateConfig* config_;
  static GenerateSummary* summary_;
};
TempDir* GenerateTest::dir_ = nullptr;
std::string* GenerateTest::config_path_ = nullptr;
std::string* GenerateTest::reference_ = nullptr;
GenerateConfig* GenerateTest::config_ = nullptr;
GenerateSummary* GenerateTest::summary_ = nullptr;

TEST_F(GenerateTest, EveryFileOfTheLayoutExistsAndParses) {
  EXPECT_EQ(summary_->status, GenerateSummary::Status::kComplete);
  EXPECT_EQ(summary_->frames_total, kTestFrames);
  EXPECT_EQ(summary_->frames_rendered, kTestFrames);
  for (const char* name : {"rgb.txt", "depth.txt", "depth_sensor.txt", "groundtruth.txt", "associations.txt",
                           "associations_sensor.txt", "calibration.yaml", "scene.ply", "gt_cloud.ply",
                           "gt_grid.pgm", "gt_grid.yaml", "manifest.json"}) {
    EXPECT_TRUE(fs::is_regular_file(Ref(name))) << name;
  }
  const std::vector<std::string> rgb = Lines(Ref("rgb.txt"));
  ASSERT_EQ(rgb.size(), static_cast<size_t>(kTestFrames));
  for (const std::string& line : rgb) {
    const std::vector<std::string> w = Words(line);
    ASSERT_EQ(w.size(), 2u);
    EXPECT_EQ(w[1], "rgb/" + w[0] + ".png");
    const ImageRgb8 image = ReadImageRgb8(Ref(w[1]));
    EXPECT_EQ(image.width, 80);
    EXPECT_EQ(image.height, 60);
    EXPECT_EQ(ReadImageU16(Ref("depth/" + w[0] + ".png")).width, 80);
    EXPECT_EQ(ReadImageU16(Ref("depth_sensor/" + w[0] + ".png")).width, 80);
    EXPECT_EQ(ReadImageF32(Ref("range/" + w[0] + ".exr")).height, 60);
    EXPECT_EQ(ReadImageF32(Ref("normals/" + w[0] + ".exr"), 3).channels, 3);
    EXPECT_EQ(ReadImageU16(Ref("instance/" + w[0] + ".png")).width, 80);
  }
  for (const std::string& line : Lines(Ref("associations.txt"))) {
    const std::vector<std::string> w = Words(line);
    ASSERT_EQ(w.size(), 4u);
    EXPECT_EQ(w[0], w[2]);
    EXPECT_EQ(w[3], "depth/" + w[2] + ".png");
  }
  for (const std::string& line : Lines(Ref("associations_sensor.txt"))) {
    EXPECT_EQ(Words(line)[3], "depth_sensor/" + Words(line)[2] + ".png");
  }
  EXPECT_EQ(Lines(Ref("depth.txt")).size(), static_cast<size_t>(kTestFrames));
  EXPECT_FALSE(ReadPly(Ref("scene.ply")).faces.empty());
  EXPECT_GT(ReadMapServerGrid(Ref("gt_grid.yaml")).width, 0);
}

TEST_F(GenerateTest, TumFilesHaveEightColumnsIncreasingStampsAndUnitQuaternions) {
  const std::vector<std::string> lines = Lines(Ref("groundtruth.txt"));
  ASSERT_EQ(lines.size(), static_cast<size_t>(kTestFrames));
  double previous = -1.0;
  for (const std::string& line : lines) {
    const std::vector<std::string> w = Words(line);
    ASSERT_EQ(w.size(), 8u) << line;
    const double t = std::stod(w[0]);
    EXPECT_GT(t, previous);
    previous = t;
    const Eigen::Vector4d q(std::stod(w[4]), std::stod(w[5]), std::stod(w[6]), std::stod(w[7]));
    EXPECT_NEAR(q.norm(), 1.0, kUnitQuaternionTolerance) << line;
  }
  // The image lists carry the same stamps.
  const std::vector<std::string> rgb = Lines(Ref("rgb.txt"));
  for (size_t i = 0; i < lines.size(); ++i) EXPECT_EQ(Words(lines[i])[0], Words(rgb[i])[0]);
}

TEST_F(GenerateTest, CalibrationMatchesTheCamera) {
  const CameraModel expected = CameraModel::FromHfov(80, 60, 80.0 * std::numbers::pi / 180.0);
  const CameraModel camera = CalibrationCamera(*reference_);
  EXPECT_EQ(camera.width, expected.width);
  EXPECT_EQ(camera.height, expected.height);
  // Shortest round-trip formatting: exact.
  EXPECT_EQ(camera.fx, expected.fx);
  EXPECT_EQ(camera.fy, expected.fy);
  EXPECT_EQ(camera.cx, expected.cx);
  EXPECT_EQ(camera.cy, expected.cy);
  const YAML::Node calib = YAML::LoadFile(Ref("calibration.yaml"));
  EXPECT_EQ(calib["depth_scale"].as<double>(), 5000.0);
  EXPECT_EQ(calib["depth_kind"].as<std::string>(), "depth_z");
  EXPECT_EQ(calib["range_kind"].as<std::string>(), "euclidean");
  EXPECT_EQ(calib["distortion"].as<std::string>(), "none");
  EXPECT_EQ(calib["depth_sensor"]["model"].as<std::string>(), "kinect_v1");
  // eval's view metric reads the sensor's range from here (issue 4).
  EXPECT_EQ(calib["max_range"].as<double>(), config_->sensor.depth.max_depth);
  EXPECT_FALSE(calib["rgb_sensor"]["motion_blur"].as<bool>());
  EXPECT_FALSE(calib["rgb_sensor"]["rolling_shutter"].as<bool>());
  EXPECT_NEAR(calib["camera_height"].as<double>(), config_->trajectory.camera_height, 1e-6);
}

TEST_F(GenerateTest, ManifestHashesEveryFileAndRecordsTheConfig) {
  const nlohmann::json manifest = nlohmann::json::parse(ReadFileBytes(Ref("manifest.json")));
  EXPECT_EQ(manifest["format"], "simslam-dataset");
  EXPECT_EQ(manifest["version"], SIMSLAM_VERSION);
  EXPECT_EQ(manifest["config"]["text"], ReadFileBytes(*config_path_));
  EXPECT_EQ(manifest["counts"]["frames"], kTestFrames);
  const size_t per_frame_files = 6;  // rgb, depth, depth_sensor, range, normals, instance
  EXPECT_EQ(manifest["files"].size(), per_frame_files * kTestFrames + 11);
  for (const auto& [name, record] : manifest["files"].items()) {
    const std::string bytes = ReadFileBytes(Ref(name));
    EXPECT_EQ(record["bytes"], bytes.size()) << name;
    EXPECT_EQ(record["fnv1a64"], HexDigest(Fnv1a64(bytes.data(), bytes.size()))) << name;
  }
}

// The checker answers "how far is this point from the GT mesh", built from
// scene.ply as eval would read it.
class GenerateGeometryTest : public GenerateTest {
 protected:
  static void SetUpTestSuite() {
    GenerateTest::SetUpTestSuite();
    MeshLoadOptions options;
    options.up_axis = "z";
    checker_ = new CollisionChecker(LoadMeshFile(Ref("scene.ply"), options));
  }
  static void TearDownTestSuite() {
    delete checker_;
    GenerateTest::TearDownTestSuite();
  }
  static CollisionChecker* checker_;
};
CollisionChecker* GenerateGeometryTest::checker_ = nullptr;

TEST_F(GenerateGeometryTest, BackProjectedDepthWithCalibrationAndGroundTruthLandsOnTheMesh) {
  const CameraModel camera = CalibrationCamera(*reference_);
  const std::vector<StampedPose> poses = ReadTumTrajectory(Ref("groundtruth.txt"));
  const std::vector<std::string> depth = Lines(Ref("depth.txt"));
  ASSERT_EQ(poses.size(), depth.size());
  size_t valid = 0, on_mesh = 0;
  for (size_t f = 0; f < poses.size(); ++f) {
    const ImageF32 d = DecodeDepth(ReadImageU16(Ref(Words(depth[f])[1])));
    for (int y = 0; y < d.height; ++y) {
      for (int x = 0; x < d.width; ++x) {
        const double z = d.at(x, y);
        if (z <= 0.0) continue;
        ++valid;
        const Eigen::Vector3d p_camera(z * (x - camera.cx) / camera.fx, z * (y - camera.cy) / camera.fy, z);
        on_mesh += checker_->Clearance(poses[f].T_world_camera * p_camera, 1.0) < kOnMeshTolerance;
      }
    }
  }
  ASSERT_GT(valid, poses.size() * 80 * 60 / 2);
  EXPECT_GE(static_cast<double>(on_mesh) / valid, kOnMeshFraction) << on_mesh << " of " << valid;
}

TEST_F(GenerateGeometryTest, GtCloudPointsLieOnTheMeshWithUnitNormals) {
  const PlyData cloud = ReadPly(Ref("gt_cloud.ply"));
  ASSERT_GT(cloud.positions.size(), 1000u);
  ASSERT_EQ(cloud.colors.size(), cloud.positions.size());
  ASSERT_EQ(cloud.normals.size(), cloud.positions.size());
  size_t on_mesh = 0;
  for (size_t i = 0; i < cloud.positions.size(); ++i) {
    on_mesh += checker_->Clearance(cloud.positions[i].cast<double>(), 1.0) < kOnMeshTolerance;
    EXPECT_NEAR(cloud.normals[i].norm(), 1.0f, 1e-5f);
  }
  EXPECT_GE(static_cast<double>(on_mesh) / cloud.positions.size(), kOnMeshFraction);
  // One point per 1 cm voxel.
  std::set<uint64_t> voxels;
  for (const auto& p : cloud.positions)
    voxels.insert(VoxelKey(p.cast<double>(), config_->output.gt_cloud_voxel));
  EXPECT_EQ(voxels.size(), cloud.positions.size());
}

TEST_F(GenerateGeometryTest, OccupiedGridCellsHaveASurfaceInTheHeightBand) {
  const OccupancyGrid grid = ReadMapServerGrid(Ref("gt_grid.yaml"));
  const double floor_z = YAML::LoadFile(Ref("calibration.yaml"))["floor_z"].as<double>();
  const double half_diagonal = grid.resolution * std::sqrt(0.5);
  int occupied = 0, free = 0;
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      if (grid.at(x, y) == OccupancyGrid::kFree) ++free;
      if (grid.at(x, y) != OccupancyGrid::kOccupied) continue;
      ++occupied;
      const Eigen::Vector2d c = grid.CellCenter(x, y);
      double nearest = 1e9;
      for (double h = 0.1; h <= 1.8 + 1e-9; h += kGridHeightStep) {
        nearest = std::min(nearest, checker_->Clearance({c.x(), c.y(), floor_z + h}, 1.0));
      }
      // Something within the cell's column (a band point is inside the cell,
      // probed heights are within half a step of it).
      EXPECT_LE(nearest, half_diagonal + 0.5 * kGridHeightStep) << "cell " << x << ", " << y;
    }
  }
  EXPECT_GT(occupied, 50);
  EXPECT_GT(free, occupied);
}

TEST_F(GenerateTest, SameConfigTwiceGivesIdenticalBytes) {
  const std::string again = *dir_ / "again";
  Generate(*config_, QuietOptions(again));
  EXPECT_THAT(Differences(*reference_, again), IsEmpty());
}

TEST_F(GenerateTest, StoppedRunResumesToIdenticalBytesAfterLostAndTornFiles) {
  const std::string out = *dir_ / "resumed";
  GenerateOptions options = QuietOptions(out);
  options.stop_after_frames = 10;
  EXPECT_EQ(Generate(*config_, options).status, GenerateSummary::Status::kStopped);
  EXPECT_FALSE(fs::exists(out + "/manifest.json"));
  EXPECT_THAT(InputErrorOf([&] { Generate(*config_, QuietOptions(out)); }),
              HasSubstr("holds an interrupted run"));
  // What a kill leaves: a temporary, a frame with a torn file, a lost file.
  const std::vector<std::string> stamps = [] {
    std::vector<std::string> s;
    for (const std::string& line : Lines(Ref("rgb.txt"))) s.push_back(Words(line)[0]);
    return s;
  }();
  WriteFileAtomic(out + "/rgb/." + stamps[12] + ".tmp424242.png", "partial");
  const std::string torn = out + "/depth/" + stamps[2] + ".png";
  WriteFileAtomic(torn, ReadFileBytes(torn).substr(0, 50));
  fs::remove(out + "/rgb/" + stamps[5] + ".png");
  options.stop_after_frames = 0;
  options.resume = true;
  const GenerateSummary summary = Generate(*config_, options);
  EXPECT_EQ(summary.status, GenerateSummary::Status::kComplete);
  EXPECT_LT(summary.frames_rendered, kTestFrames);
  EXPECT_GE(summary.frames_reused, 8);  // at least the untouched stopped frames
  EXPECT_THAT(Differences(*reference_, out), IsEmpty());
}

TEST_F(GenerateTest, FailedWriteStopsWithOneLineAndResumeCompletesIt) {
  const std::string out = *dir_ / "disk_full";
  GenerateOptions options = QuietOptions(out);
  options.stop_after_frames = 5;
  Generate(*config_, options);
  // A file where the depth folder should be makes every depth write fail,
  // like a full disk does.
  fs::remove_all(out + "/depth");
  WriteFileAtomic(out + "/depth", "not a folder");
  options.stop_after_frames = 0;
  options.resume = true;
  const std::string error = InputErrorOf([&] { Generate(*config_, options); });
  EXPECT_THAT(error, HasSubstr("depth"));
  EXPECT_EQ(error.find('\n'), std::string::npos);
  fs::remove(out + "/depth");
  EXPECT_EQ(Generate(*config_, options).status, GenerateSummary::Status::kComplete);
  EXPECT_THAT(Differences(*reference_, out), IsEmpty());
}

TEST_F(GenerateTest, TwoShardsMergedEqualOneRun) {
  const std::string out = *dir_ / "sharded";
  GenerateOptions shard = QuietOptions(out);
  shard.shard_count = 2;
  shard.shard_index = 1;
  const GenerateSummary second = Generate(*config_, shard);
  EXPECT_EQ(second.status, GenerateSummary::Status::kShardDone);
  EXPECT_EQ(second.frames_rendered, kTestFrames / 2);
  GenerateOptions merge = QuietOptions(out);
  merge.merge = true;
  EXPECT_THAT(InputErrorOf([&] { Generate(*config_, merge); }),
              HasSubstr("15 of 30 frames are missing (first: frame 0)"));
  shard.shard_index = 0;
  EXPECT_EQ(Generate(*config_, shard).frames_rendered, kTestFrames / 2);
  const GenerateSummary merged = Generate(*config_, merge);
  EXPECT_EQ(merged.frames_rendered, 0);
  EXPECT_EQ(merged.frames_reused, kTestFrames);
  EXPECT_THAT(Differences(*reference_, out), IsEmpty());
}

TEST_F(GenerateTest, FoldersThatAreNotThisDatasetAreRefused) {
  const std::string foreign = *dir_ / "foreign";
  WriteFileAtomic(foreign + "/notes.txt", "mine");
  EXPECT_EQ(InputErrorOf([&] { Generate(*config_, QuietOptions(foreign)); }),
            foreign + ": exists and is not a simslam dataset (use --force to write into it)");
  EXPECT_THAT(InputErrorOf([&] { Generate(*config_, QuietOptions(*reference_)); }),
              HasSubstr("already holds a complete dataset"));
  ConfigOverrides other_seed;
  other_seed.max_frames = kTestFrames;
  other_seed.seed = 99;
  GenerateOptions resume = QuietOptions(*reference_);
  resume.resume = true;
  EXPECT_THAT(InputErrorOf([&] { Generate(LoadGenerateConfig(*config_path_, other_seed), resume); }),
              HasSubstr("holds frames generated from a different config"));
  // A complete dataset resumed verifies and renders nothing.
  const GenerateSummary verified = Generate(*config_, resume);
  EXPECT_EQ(verified.status, GenerateSummary::Status::kComplete);
  EXPECT_EQ(verified.frames_rendered, 0);
}

TEST_F(GenerateTest, ForceWritesIntoAForeignFolderAndKeepsItsOtherFiles) {
  const std::string out = *dir_ / "forced";
  WriteFileAtomic(out + "/notes.txt", "mine");
  WriteFileAtomic(out + "/rgb/stale.png", "old");
  GenerateOptions options = QuietOptions(out);
  options.force = true;
  Generate(*config_, options);
  EXPECT_EQ(ReadFileBytes(out + "/notes.txt"), "mine");
  fs::remove(out + "/notes.txt");
  EXPECT_THAT(Differences(*reference_, out), IsEmpty());
}

// calibration.yaml's camera_height was the mean of the GT poses' heights, and
// the SLAM takes it for its first pose: ground truth leaked into the system
// under test. It is the configured mount height now, whatever the shake does.
TEST(GenerateCalibrationTest, CameraHeightIsTheConfiguredOneNotTheGroundTruthMean) {
  constexpr double kConfiguredHeight = 1.3;  // m
  // The hand-held shake moves the camera by centimetres: enough that the
  // old mean could not pass for the configured value.
  constexpr double kMinHeightSpread = 0.002;  // m
  TempDir dir;
  const std::string config_path = WriteConfig(dir,
                                              "scene: {type: procedural, num_rooms: 1, total_area: 16, "
                                              "texture_resolution: 32, seed: 4}\n"
                                              "trajectory: {type: tour, rate_hz: 10, max_speed: 0.6, "
                                              "camera_height: 1.3, motion: {model: handheld}}\n"
                                              "camera: {width: 40, height: 30, hfov_deg: 80}\n"
                                              "renderer: {preset: fast}\n"
                                              "output: {range: false}\n");
  ConfigOverrides overrides;
  overrides.max_frames = 40;
  const std::string out = dir / "handheld";
  Generate(LoadGenerateConfig(config_path, overrides), QuietOptions(out));
  const std::vector<StampedPose> gt = ReadTumTrajectory(out + "/groundtruth.txt");
  const YAML::Node calib = YAML::LoadFile(out + "/calibration.yaml");
  const double floor_z = calib["floor_z"].as<double>();
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
  for (const StampedPose& p : gt) {
    lowest = std::min(lowest, p.T_world_camera.translation().z() - floor_z);
    highest = std::max(highest, p.T_world_camera.translation().z() - floor_z);
  }
  ASSERT_GT(highest - lowest, kMinHeightSpread);
  // Shortest round-trip formatting: exact.
  EXPECT_EQ(calib["camera_height"].as<double>(), kConfiguredHeight);
}

}  // namespace
}  // namespace simslam
