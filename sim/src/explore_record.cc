// The recorded sequence of an exploration run (see explore_record.h).
#include "explore_record.h"

#include <filesystem>

#include "simslam/core/dataset_format.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/hash.h"
#include "simslam/core/image.h"
#include "simslam/scenes/export.h"
#include "simslam/trajectories/trajectory.h"

namespace simslam::sim_internal {
namespace {

namespace fs = std::filesystem;
// Coarser than generate's 1 cm: a run of 1000 steps sees the whole flat.
constexpr double kCloudVoxel = 0.02;

std::string Join(const std::string& dir, const std::string& name) { return (fs::path(dir) / name).string(); }

}  // namespace

SequenceRecorder::SequenceRecorder(std::string seq_dir, const ExploreConfig& config,
                                   uint64_t depth_sensor_seed)
    : dir_(std::move(seq_dir)), config_(config), cloud_(kCloudVoxel) {
  writer_config_.path = config.path;
  writer_config_.text = config.text;
  writer_config_.camera = config.camera;
  writer_config_.output.range = false;  // eval reads depth/; range/ would double the size
  writer_config_.output.gt_cloud_voxel = kCloudVoxel;
  writer_config_.output.grid_resolution = config.scoring.grid_resolution;
  writer_config_.output.grid_height_min = config.robot.obstacle_min_height;
  writer_config_.output.grid_height_max = config.robot.height;
  writer_config_.output.grid_floor_tolerance = config.scoring.floor_tolerance;
  sensor_.depth = config.depth_sensor;
  sensor_.depth.seed = depth_sensor_seed;
  writer_config_.sensor = sensor_;
  layout_ = FrameLayout::From(writer_config_);
  rays_ = RayTable::Build(config.camera);
  fs::create_directories(dir_);
}

std::pair<std::string, std::string> SequenceRecorder::Add(int64_t t_ns, const Frame& frame,
                                                          const ImageF32& depth_sensor,
                                                          const SE3d& T_world_camera) {
  const std::string stamp = StampName(t_ns);
  if (!poses_.empty() && StampName(poses_.back().t_ns) == stamp) {
    throw InputError(dir_ + ": two steps 1 us apart or less (robot.control_rate_hz too high to record)");
  }
  const auto write = [&](const std::string& relative, const auto& image) {
    const std::string path = Join(dir_, relative);
    files_[relative] = WriteRecorded(path, EncodeImage(path, image));
    return path;
  };
  const std::string rgb = write("rgb/" + stamp + ".png", frame.rgb);
  const std::string depth = write("depth/" + stamp + ".png", EncodeDepth(frame.depth_z));
  if (layout_.depth_sensor) write("depth_sensor/" + stamp + ".png", EncodeDepth(depth_sensor));
  cloud_.Insert(VoxelizeFrame(static_cast<uint32_t>(poses_.size()), frame.range, frame.rgb, rays_,
                              T_world_camera, kCloudVoxel));
  poses_.push_back({t_ns, T_world_camera});
  T_world_camera_.push_back(T_world_camera);
  return {rgb, depth};
}

void SequenceRecorder::Finish(const Scene& scene, const CollisionChecker& checker, double floor_z,
                              uint64_t scene_seed) {
  if (poses_.empty()) return;
  PlyData ply = CloudWithNormals(cloud_.SortedPoints(), T_world_camera_, checker);
  ply.comments = {"simslam " SIMSLAM_VERSION
                  " ground-truth cloud of an exploration run: one point per voxel of " +
                  FormatNumber(kCloudVoxel) + " m"};
  WritePly(Join(dir_, "gt_cloud.ply"), ply);
  GridOptions grid;
  grid.resolution = writer_config_.output.grid_resolution;
  grid.floor_z = floor_z;
  grid.height_min = writer_config_.output.grid_height_min;
  grid.height_max = writer_config_.output.grid_height_max;
  grid.floor_tolerance = writer_config_.output.grid_floor_tolerance;
  WriteMapServerGrid(Join(dir_, "gt_grid.yaml"), BuildOccupancyGrid(ply.positions, scene.Bounds(), grid));
  ExportScene(scene, Join(dir_, "scene.ply"));
  FileRecords known = WriteTextFiles(dir_, poses_, layout_);
  // The nominal mount height (what a robot's description gives), not a
  // mean of the true poses: the SLAM starts from it.
  CalibrationInfo info;
  info.camera_height = config_.robot.camera_height;
  info.floor_z = floor_z;
  known["calibration.yaml"] = WriteCalibration(Join(dir_, "calibration.yaml"), writer_config_, sensor_, info);
  known.insert(files_.begin(), files_.end());
  for (const char* name : {"gt_cloud.ply", "gt_grid.pgm", "gt_grid.yaml", "scene.ply"})
    known[name] = HashFile(Join(dir_, name));

  DatasetManifest manifest;
  manifest.kind = "sequence";
  manifest.version = SIMSLAM_VERSION;
  manifest.source = "simslam explore --record";
  manifest.config_file = fs::path(config_.path).filename().string();
  manifest.config_text = config_.text;
  manifest.config_seed = config_.seed;
  manifest.config_scene_seed = scene_seed;
  for (const auto& [path, record] : known)
    manifest.files.push_back({path, record.bytes, HexDigest(record.fnv1a64)});
  manifest.scene_name = scene.name;
  manifest.scene_seed = scene_seed;
  manifest.scene_hash = HexDigest(scene.Hash());
  manifest.scene_triangles = static_cast<int64_t>(scene.TriangleCount());
  manifest.frames = static_cast<int64_t>(poses_.size());
  manifest.length_m = PathLength(poses_);
  manifest.duration_s = NsToSeconds(poses_.back().t_ns - poses_.front().t_ns);
  manifest.camera_height_m = config_.robot.camera_height;
  manifest.gt_cloud_points = static_cast<int64_t>(ply.positions.size());
  WriteDatasetManifest(dir_, manifest);
}

}  // namespace simslam::sim_internal
