// The generate pipeline (see generate.h): folder checks, per-set scene and
// trajectories, the parallel render -> sensor -> encode/write pipeline,
// shards, and the finalization every mode shares (GT cloud, grid, text
// files, manifest), so a merged or resumed run ends in the same bytes.
#include "simslam/sim/generate.h"

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "dataset_io.h"
#include "pair.h"
#include "set_plan.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/hash.h"
#include "simslam/core/image.h"
#include "simslam/core/progress.h"
#include "simslam/core/rng.h"
#include "simslam/scenes/export.h"
#include "simslam/sim/ground_truth.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;
using namespace sim_internal;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

// Rng streams of a set's seed, one per consumer, so adding one changes no other.
constexpr uint64_t kRenderStream = 1;
constexpr uint64_t kSurfaceStream = 2;
constexpr uint64_t kSequenceStream = 100;   // + sequence index within the set
constexpr uint64_t kDepthSensorStream = 1;  // of a sequence's seed
constexpr uint64_t kRgbSensorStream = 2;
// Frames in flight in the pipeline per worker thread: enough to keep the
// encoders busy while the next frame renders, few enough to bound memory.
constexpr int kTokensPerThread = 2;

std::string Join(const std::string& dir, const std::string& name) { return (fs::path(dir) / name).string(); }

std::string SetName(int k) {
  char name[32];
  std::snprintf(name, sizeof name, "set_%03d", k);
  return name;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

struct Timers {
  std::atomic<int64_t> render_ns{0}, sensor_ns{0}, write_ns{0};
  static void Add(std::atomic<int64_t>* total, Clock::time_point since) {
    total->fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - since).count());
  }
};

// Everything that decides the bytes of the output; shards, resume and merge
// refuse a folder made from anything else.
std::string ConfigHash(const GenerateConfig& config) {
  std::string key = config.text;
  key += "\nseed=" + std::to_string(config.seed) + " scene_seed=" + std::to_string(config.scene_seed) +
         " trajectory_seed=" + std::to_string(config.trajectory.seed) +
         " frames=" + std::to_string(config.max_frames) + " version=" SIMSLAM_VERSION;
  return HexDigest(Fnv1a64(key.data(), key.size()));
}

// Range (Euclidean metres) from a TUM depth PNG: the GT cloud's input when
// range/ is not written, computed the same way from memory and from disk.
ImageF32 RangeFromDepth(const ImageU16& depth, const RayTable& rays) {
  ImageF32 range = DecodeDepth(depth);
  for (size_t i = 0; i < range.data.size(); ++i) range.data[i] /= rays.z_over_range[i];
  return range;
}

// The scene, its checker and floor height of the set being generated.
using SceneData = SetPlan;

struct Sequence {
  std::string dir;
  std::string label;  // for progress lines and messages
  uint64_t seed = 0;
  SensorOptions sensor;
  std::vector<StampedPose> poses;
  std::vector<SE3d> T_world_camera;
  std::vector<std::string> stamps;
  std::vector<std::optional<FileRecords>> frame_files;  // set once the frame is known complete
  std::vector<uint8_t> in_cloud;                        // frames already voxelized into `cloud`
  VoxelCloud cloud;
  size_t gt_points = 0;
  double nominal_camera_height = 0.0;  // m above the floor, for calibration.yaml

  explicit Sequence(double voxel) : cloud(voxel) {}
};

struct Run {
  const GenerateConfig& config;
  const GenerateOptions& options;
  FrameLayout layout;
  RayTable rays;
  Timers timers;
  GenerateSummary summary;
  int committed = 0;  // frames committed by this process (the stop hook counts them)
  bool stopped = false;
  bool shard_only = false;
};

// The camera's height above the floor as configured (what a real robot's
// description gives) for calibration.yaml. The SLAM places its first pose
// with it, so it must not come from the GT poses: their mean knows the
// shake, the wobble and every floor the path crosses. Tours and the robot
// put the camera at camera_height; a scripted free or hand-held path starts
// at its first waypoint's height above the floor under it; a TUM path has
// no height of its own, so camera_height stands for it.
double NominalCameraHeight(const TrajectoryOptions& trajectory, const CollisionChecker& checker,
                           double floor_z) {
  if (trajectory.type == TrajectoryType::kWaypoints && trajectory.motion != MotionModel::kRobot) {
    const Eigen::Vector3d& start = trajectory.waypoints.front();
    return start.z() - checker.FloorHeight(start).value_or(floor_z);
  }
  return trajectory.camera_height;
}

void PrepareSequence(Run& run, Sequence& seq, std::vector<StampedPose> poses, const Scene& scene) {
  seq.poses = std::move(poses);
  if (seq.poses.empty()) throw InputError(run.config.path + ": trajectory: no poses");
  for (const StampedPose& p : seq.poses) {
    seq.T_world_camera.push_back(p.T_world_camera);
    seq.stamps.push_back(StampName(p.t_ns));
  }
  for (size_t i = 1; i < seq.stamps.size(); ++i) {
    if (!(seq.poses[i].t_ns > seq.poses[i - 1].t_ns) || seq.stamps[i] == seq.stamps[i - 1]) {
      throw InputError(run.config.path + ": trajectory: timestamps must increase by at least 1 us (frames " +
                       std::to_string(i - 1) + " and " + std::to_string(i) + ")");
    }
  }
  seq.frame_files.resize(seq.poses.size());
  seq.in_cloud.assign(seq.poses.size(), 0);
  seq.sensor = run.config.sensor;
  seq.sensor.depth.seed = Rng(seq.seed).Fork(kDepthSensorStream).NextU64();
  seq.sensor.rgb.seed = Rng(seq.seed).Fork(kRgbSensorStream).NextU64();

  // The sequence's identity: a referenced mesh or TUM file that changed
  // between shards or before a resume would otherwise mix two datasets.
  Json identity;
  identity["scene_hash"] = HexDigest(scene.Hash());
  uint64_t poses_hash = kFnvOffset;
  for (const StampedPose& p : seq.poses) {
    const Eigen::Matrix4d m = p.T_world_camera.Matrix();
    poses_hash = Fnv1a64(&p.t_ns, sizeof p.t_ns, poses_hash);
    poses_hash = Fnv1a64(m.data(), sizeof(double) * 16, poses_hash);
  }
  identity["poses_hash"] = HexDigest(poses_hash);
  identity["frames"] = seq.poses.size();
  const std::string text = identity.dump(1) + "\n";
  const std::string path = Join(Join(seq.dir, kWorkDir), "sequence.json");
  std::error_code ec;
  if (fs::exists(path, ec) && ReadFileBytes(path) != text) {
    throw InputError(seq.dir +
                     ": was generated from a different scene or trajectory (a file the config names "
                     "changed?); use --force to start over");
  }
  WriteFileAtomic(path, text);
}

// Frame indices this process must render: its shard's frames whose marker
// does not verify. Verified frames keep their records.
std::vector<int> PendingFrames(Run& run, Sequence& seq) {
  std::vector<int> pending;
  for (size_t i = 0; i < seq.poses.size(); ++i) {
    const int index = static_cast<int>(i);
    const bool mine = run.options.merge || index % run.options.shard_count == run.options.shard_index;
    if (!mine) continue;
    FileRecords records;
    if (VerifyFrameMarker(seq.dir, index, run.layout.Files(seq.stamps[i]), &records)) {
      seq.frame_files[i] = std::move(records);
      ++run.summary.frames_reused;
    } else {
      pending.push_back(index);
    }
  }
  return pending;
}

struct FrameJob {
  int index = 0;
  Frame frame;
  FrameVoxels voxels;
  FileRecords files;
};

// Encodes in memory, writes, and records the bytes written.
template <typename Image, typename... Options>
void WriteFrameImage(const Sequence& seq, const std::string& relative, const Image& image, FileRecords* files,
                     Options... options) {
  const std::string path = Join(seq.dir, relative);
  (*files)[relative] = WriteRecorded(path, EncodeImage(path, image, options...));
}

void WriteFrame(Run& run, Sequence& seq, FrameJob& job) {
  const std::string& stamp = seq.stamps[static_cast<size_t>(job.index)];
  const Frame& frame = job.frame;
  const ImageU16 depth = EncodeDepth(frame.depth_z);
  WriteFrameImage(seq, "rgb/" + stamp + ".png", frame.rgb, &job.files);
  WriteFrameImage(seq, "depth/" + stamp + ".png", depth, &job.files);
  // Range mantissas are noise to deflate: it saved ~8% at ~15x the encode time.
  if (run.layout.range) {
    WriteFrameImage(seq, "range/" + stamp + ".exr", frame.range, &job.files, ExrCompression::kNone);
  }
  if (run.layout.normals) WriteFrameImage(seq, "normals/" + stamp + ".exr", frame.normal, &job.files);
  if (run.layout.instance) WriteFrameImage(seq, "instance/" + stamp + ".png", frame.instance, &job.files);
  const ImageF32 range = run.layout.range ? frame.range : RangeFromDepth(depth, run.rays);
  job.voxels =
      VoxelizeFrame(static_cast<uint32_t>(job.index), range, frame.rgb, run.rays,
                    seq.T_world_camera[static_cast<size_t>(job.index)], run.config.output.gt_cloud_voxel);
}

// The depth sensor model, and the RGB model when it has no state across
// frames (a fresh auto-exposure per frame with smoothing 1 is stateless).
void ApplyStatelessSensors(Run& run, Sequence& seq, FrameJob& job) {
  const auto index = static_cast<size_t>(job.index);
  if (seq.sensor.depth_enabled()) {
    const ImageF32 noisy = ApplyDepthSensorModel(seq.sensor.depth, job.frame, run.rays,
                                                 seq.T_world_camera[index], static_cast<uint64_t>(job.index));
    WriteFrameImage(seq, "depth_sensor/" + seq.stamps[index] + ".png", EncodeDepth(noisy), &job.files);
  }
  if (seq.sensor.rgb_enabled() && !seq.sensor.stateful()) {
    AutoExposure exposure(seq.sensor.rgb.auto_exposure);
    ApplyRgbSensorModel(seq.sensor.rgb, run.config.camera, static_cast<uint64_t>(job.index),
                        seq.sensor.rgb.auto_exposure.enabled ? &exposure : nullptr, &job.frame);
  }
}

// Frames cycle from the writers back to the renderer: rendering into a used
// Frame skips allocating and page-faulting its ~12 MB of images at 640x480,
// which cost about as much system time as the PNG encoding.
class FramePool {
 public:
  Frame Take() {
    std::lock_guard lock(mutex_);
    if (free_.empty()) return Frame();
    Frame frame = std::move(free_.back());
    free_.pop_back();
    return frame;
  }
  void Give(Frame frame) {
    std::lock_guard lock(mutex_);
    free_.push_back(std::move(frame));
  }

 private:
  std::mutex mutex_;
  std::vector<Frame> free_;
};

// Frame `index` with motion blur over the exposure and/or rolling shutter
// over the readout, both centred on the timestamp, with poses along the
// trajectory.
Frame RenderMovingShutter(Run& run, Renderer& renderer, const Sequence& seq, int index) {
  const ShutterOptions& shutter = seq.sensor.shutter;
  const CameraModel& camera = run.config.camera;
  const SE3d& T_world_camera = seq.T_world_camera[static_cast<size_t>(index)];
  const int64_t t_ns = seq.poses[static_cast<size_t>(index)].t_ns;
  const auto pose_at = [&](double offset_s) {
    return TrajectoryPoseAt(seq.poses, t_ns + static_cast<int64_t>(std::llround(offset_s * 1e9)));
  };
  const RenderFunction render = [&](const SE3d& T) { return renderer.Render(camera, T); };
  // The image exposed around offset_s from the timestamp.
  const auto exposed = [&](double offset_s) {
    if (!shutter.blur()) return render(pose_at(offset_s));
    return RenderMotionBlur(
        render, [&](double u) { return pose_at(offset_s + (u - 0.5) * shutter.exposure_time); },
        shutter.motion_blur);
  };
  if (!shutter.rolling()) return exposed(0.0);
  Frame frame = RenderRollingShutter([&](double u) { return exposed((u - 0.5) * shutter.readout_time); },
                                     shutter.rolling_shutter);
  // Ground truth is global-shutter at the timestamp (see ShutterOptions).
  Frame centre = render(T_world_camera);
  frame.depth_z = std::move(centre.depth_z);
  frame.range = std::move(centre.range);
  frame.normal = std::move(centre.normal);
  frame.instance = std::move(centre.instance);
  frame.semantic = std::move(centre.semantic);
  frame.back_face_fraction = centre.back_face_fraction;
  frame.rays_traced += centre.rays_traced;
  return frame;
}

// Frame `index` through the configured shutter into *out: one render at the
// frame's pose (reusing *out's images), or the moving shutter.
void RenderThroughShutter(Run& run, Renderer& renderer, const Sequence& seq, int index, Frame* out) {
  const ShutterOptions& shutter = seq.sensor.shutter;
  if (shutter.blur() || shutter.rolling()) {
    *out = RenderMovingShutter(run, renderer, seq, index);
    return;
  }
  renderer.Render(run.config.camera, seq.T_world_camera[static_cast<size_t>(index)], out);
}

void RenderFrames(Run& run, Renderer& renderer, Sequence& seq, const std::vector<int>& pending) {
  if (pending.empty()) return;
  Progress progress(seq.label, static_cast<int>(pending.size()), run.options.progress);
  std::optional<AutoExposure> exposure;
  if (seq.sensor.stateful()) exposure.emplace(seq.sensor.rgb.auto_exposure);
  FramePool frames;
  size_t next = 0;
  const int tokens = kTokensPerThread * std::max(1, tbb::this_task_arena::max_concurrency());
  // The jobs are owned here, not by the tokens: when a stage throws (a full
  // disk), TBB cancels the pipeline without destroying the tokens in
  // flight, so a shared_ptr token leaked its job.
  std::vector<std::unique_ptr<FrameJob>> jobs(pending.size());
  size_t finished = 0;
  tbb::parallel_pipeline(
      static_cast<size_t>(tokens),
      tbb::make_filter<void,
                       FrameJob*>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control& fc) -> FrameJob* {
        const bool stop = run.options.stop_after_frames > 0 && run.committed >= run.options.stop_after_frames;
        if (stop) run.stopped = true;
        if (stop || next >= pending.size()) {
          fc.stop();
          return nullptr;
        }
        jobs[next] = std::make_unique<FrameJob>();
        jobs[next]->index = pending[next];
        return jobs[next++].get();
      }) & tbb::make_filter<FrameJob*, FrameJob*>(tbb::filter_mode::serial_in_order, [&](FrameJob* job) {
        const Clock::time_point start = Clock::now();
        job->frame = frames.Take();
        RenderThroughShutter(run, renderer, seq, job->index, &job->frame);
        Timers::Add(&run.timers.render_ns, start);
        if (exposure) {
          const Clock::time_point sensor_start = Clock::now();
          ApplyRgbSensorModel(seq.sensor.rgb, run.config.camera, static_cast<uint64_t>(job->index),
                              &*exposure, &job->frame);
          Timers::Add(&run.timers.sensor_ns, sensor_start);
        }
        return job;
      }) & tbb::make_filter<FrameJob*, FrameJob*>(tbb::filter_mode::parallel, [&](FrameJob* job) {
        const Clock::time_point start = Clock::now();
        ApplyStatelessSensors(run, seq, *job);
        Timers::Add(&run.timers.sensor_ns, start);
        const Clock::time_point write_start = Clock::now();
        WriteFrame(run, seq, *job);
        WriteFrameMarker(seq.dir, job->index, job->files);
        Timers::Add(&run.timers.write_ns, write_start);
        // Back to the renderer before the serial stage.
        frames.Give(std::move(job->frame));
        return job;
      }) & tbb::make_filter<FrameJob*, void>(tbb::filter_mode::serial_in_order, [&](FrameJob* job) {
        const auto index = static_cast<size_t>(job->index);
        seq.cloud.Insert(job->voxels);
        seq.in_cloud[index] = 1;
        seq.frame_files[index] = std::move(job->files);
        ++run.committed;
        ++run.summary.frames_rendered;
        progress.Advance();
        // serial_in_order: jobs arrive here in the order the first stage made them.
        jobs[finished++].reset();
      }));
}

// Voxelizes, from the files on disk, every frame this process did not render.
void CompleteCloud(Run& run, Sequence& seq) {
  std::vector<int> missing;
  for (size_t i = 0; i < seq.poses.size(); ++i) {
    if (!seq.in_cloud[i]) missing.push_back(static_cast<int>(i));
  }
  size_t next = 0;
  const int tokens = kTokensPerThread * std::max(1, tbb::this_task_arena::max_concurrency());
  // Owned here, the tokens are slots (see RenderFrames).
  std::vector<std::unique_ptr<FrameVoxels>> voxels(missing.size());
  tbb::parallel_pipeline(
      static_cast<size_t>(tokens),
      tbb::make_filter<void, size_t>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control& fc) -> size_t {
        if (next >= missing.size()) {
          fc.stop();
          return 0;
        }
        return next++;
      }) & tbb::make_filter<size_t, size_t>(tbb::filter_mode::parallel, [&](size_t slot) {
        const int index = missing[slot];
        const std::string& stamp = seq.stamps[static_cast<size_t>(index)];
        const ImageRgb8 rgb = ReadImageRgb8(Join(seq.dir, "rgb/" + stamp + ".png"));
        const ImageF32 range =
            run.layout.range
                ? ReadImageF32(Join(seq.dir, "range/" + stamp + ".exr"))
                : RangeFromDepth(ReadImageU16(Join(seq.dir, "depth/" + stamp + ".png")), run.rays);
        if (rgb.width != run.rays.width || rgb.height != run.rays.height || range.width != run.rays.width ||
            range.height != run.rays.height) {
          throw InputError(seq.dir + ": frame " + stamp + ": image size differs from the camera");
        }
        voxels[slot] = std::make_unique<FrameVoxels>(
            VoxelizeFrame(static_cast<uint32_t>(index), range, rgb, run.rays,
                          seq.T_world_camera[static_cast<size_t>(index)], run.config.output.gt_cloud_voxel));
        return slot;
      }) & tbb::make_filter<size_t, void>(tbb::filter_mode::serial_in_order, [&](size_t slot) {
        seq.cloud.Insert(*voxels[slot]);
        voxels[slot].reset();
      }));
  std::fill(seq.in_cloud.begin(), seq.in_cloud.end(), 1);
}

GridOptions GridFor(const GenerateConfig& config, double floor_z) {
  GridOptions grid;
  grid.resolution = config.output.grid_resolution;
  grid.floor_z = floor_z;
  grid.height_min = config.output.grid_height_min;
  grid.height_max = config.output.grid_height_max;
  grid.floor_tolerance = config.output.grid_floor_tolerance;
  return grid;
}

struct CloudFiles {
  size_t points = 0;
  int occupied = 0, free = 0;
  std::vector<Eigen::Vector3f> positions;
};

// gt_cloud (with normals) and gt_grid from a voxel cloud.
CloudFiles WriteCloudAndGrid(const GenerateConfig& config, const SceneData& scene, const VoxelCloud& cloud,
                             const std::vector<SE3d>& T_world_camera, const std::string& ply_path,
                             const std::string& grid_yaml_path) {
  PlyData ply = CloudWithNormals(cloud.SortedPoints(), T_world_camera, *scene.checker);
  ply.comments = {"simslam " SIMSLAM_VERSION
                  " ground-truth cloud: observed surface, one point per voxel of " +
                  FormatNumber(config.output.gt_cloud_voxel) + " m"};
  WritePly(ply_path, ply);
  const OccupancyGrid grid =
      BuildOccupancyGrid(ply.positions, scene.scene.Bounds(), GridFor(config, scene.floor_z));
  WriteMapServerGrid(grid_yaml_path, grid);
  CloudFiles out;
  out.points = ply.positions.size();
  for (int8_t c : grid.cells) {
    out.occupied += c == OccupancyGrid::kOccupied;
    out.free += c == OccupancyGrid::kFree;
  }
  out.positions = std::move(ply.positions);
  return out;
}

void FinalizeSequence(Run& run, const SceneData& scene, Sequence& seq, uint64_t set_seed,
                      uint64_t scene_seed) {
  const GenerateConfig& config = run.config;
  CompleteCloud(run, seq);
  const CloudFiles cloud = WriteCloudAndGrid(config, scene, seq.cloud, seq.T_world_camera,
                                             Join(seq.dir, "gt_cloud.ply"), Join(seq.dir, "gt_grid.yaml"));
  seq.gt_points = cloud.points;
  size_t surface_points = 0;
  if (config.output.surface_samples_per_m2 > 0.0) {
    PlyData surface = SampleSurface(scene.scene, config.output.surface_samples_per_m2,
                                    Rng(set_seed).Fork(kSurfaceStream).NextU64());
    surface.comments = {"simslam " SIMSLAM_VERSION " ground-truth surface samples: " +
                        FormatNumber(config.output.surface_samples_per_m2) + " per m^2 over the whole mesh"};
    WritePly(Join(seq.dir, "gt_surface.ply"), surface);
    surface_points = surface.positions.size();
  }
  ExportScene(scene.scene, Join(seq.dir, "scene.ply"));
  FileRecords known = WriteTextFiles(seq.dir, seq.poses, run.layout);
  CalibrationInfo info;
  info.floor_z = scene.floor_z;
  info.camera_height = seq.nominal_camera_height;
  known["calibration.yaml"] = WriteCalibration(Join(seq.dir, "calibration.yaml"), config, seq.sensor, info);
  for (const auto& records : seq.frame_files) {
    SIMSLAM_CHECK(records.has_value());
    known.insert(records->begin(), records->end());
  }
  RemoveStaleTemporaries(seq.dir);

  std::vector<std::string> names = {"scene.ply", "gt_cloud.ply", "gt_grid.pgm", "gt_grid.yaml"};
  if (surface_points > 0) names.push_back("gt_surface.ply");
  DatasetManifest manifest = GeneratedManifest("sequence", config, seq.dir, std::move(known), names);
  manifest.seed = seq.seed;
  manifest.scene_name = scene.scene.name;
  manifest.scene_seed = scene_seed;
  manifest.scene_hash = HexDigest(scene.scene.Hash());
  manifest.scene_triangles = static_cast<int64_t>(scene.scene.TriangleCount());
  manifest.frames = static_cast<int64_t>(seq.poses.size());
  manifest.length_m = PathLength(seq.poses);
  manifest.duration_s = NsToSeconds(seq.poses.back().t_ns - seq.poses.front().t_ns);
  manifest.camera_height_m = info.camera_height;
  manifest.gt_cloud_points = static_cast<int64_t>(cloud.points);
  manifest.gt_surface_points = static_cast<int64_t>(surface_points);
  manifest.grid_occupied_cells = static_cast<int64_t>(cloud.occupied);
  manifest.grid_free_cells = static_cast<int64_t>(cloud.free);
  WriteDatasetManifest(seq.dir, manifest);
  run.summary.gt_points += cloud.points;
}

void FinalizePair(Run& run, const SceneData& scene, const std::string& dir,
                  std::vector<std::unique_ptr<Sequence>>& seqs, const PairChoice& choice) {
  const GenerateConfig& config = run.config;
  // The second sequence's frames follow the first's, so every point keeps
  // the camera that saw it (its normal's ray).
  VoxelCloud merged(config.output.gt_cloud_voxel);
  const auto offset = static_cast<uint32_t>(seqs[0]->poses.size());
  merged.Merge(seqs[0]->cloud);
  merged.Merge(seqs[1]->cloud, offset);
  std::vector<SE3d> poses = seqs[0]->T_world_camera;
  poses.insert(poses.end(), seqs[1]->T_world_camera.begin(), seqs[1]->T_world_camera.end());
  const CloudFiles cloud = WriteCloudAndGrid(config, scene, merged, poses, Join(dir, "gt_cloud_merged.ply"),
                                             Join(dir, "gt_grid_merged.yaml"));
  std::vector<std::vector<uint64_t>> cells;
  for (const auto& seq : seqs) {
    std::vector<Eigen::Vector3f> positions;
    for (const VoxelPoint& p : seq->cloud.SortedPoints()) positions.push_back(p.p_world);
    cells.push_back(ObservedCells(positions, config.pair.iou_resolution));
  }
  PairSummary pair;
  pair.dir = dir;
  pair.iou = CellIoU(cells[0], cells[1]);
  pair.iou_estimate = choice.iou_estimate;
  pair.in_range = pair.iou >= config.pair.iou_min && pair.iou <= config.pair.iou_max;
  pair.attempt = choice.attempt;
  if (!pair.in_range) {
    std::fprintf(stderr,
                 "simslam: warning: %s: rendered IoU %.3f is outside [%.3f, %.3f] (estimate was %.3f)\n",
                 dir.c_str(), pair.iou, config.pair.iou_min, config.pair.iou_max, pair.iou_estimate);
  }
  Json json;
  json["iou"] = pair.iou;
  json["iou_estimate"] = pair.iou_estimate;
  json["iou_min"] = config.pair.iou_min;
  json["iou_max"] = config.pair.iou_max;
  json["iou_in_range"] = pair.in_range;
  json["iou_resolution_m"] = config.pair.iou_resolution;
  json["attempt"] = pair.attempt;
  for (size_t k = 0; k < seqs.size(); ++k) {
    json[kSequenceNames[k]] = {{"frames", seqs[k]->poses.size()},
                               {"length_m", PathLength(seqs[k]->poses)},
                               {"gt_cloud_points", seqs[k]->gt_points},
                               {"observed_cells", cells[k].size()}};
  }
  json["merged"] = {{"gt_cloud_points", cloud.points},
                    {"grid_occupied_cells", cloud.occupied},
                    {"grid_free_cells", cloud.free}};
  WriteFileAtomic(Join(dir, "pair.json"), json.dump(1) + "\n");
  WriteDatasetManifest(
      dir, GeneratedManifest("pair", config, dir, {},
                             {"first/manifest.json", "second/manifest.json", "gt_cloud_merged.ply",
                              "gt_grid_merged.pgm", "gt_grid_merged.yaml", "pair.json"}));
  run.summary.pairs.push_back(pair);
}

// One scene and its sequence(s): a single dataset, or a pair.
void RunSet(Run& run, const std::string& dir, uint64_t set_seed, uint64_t scene_seed,
            uint64_t trajectory_seed) {
  const GenerateConfig& config = run.config;
  SceneData scene = PlanSet(config, set_seed, scene_seed, trajectory_seed);
  for (const std::string& note : scene.cut_notes) {
    std::fprintf(stderr, "simslam: note: %s: %s\n", dir.c_str(), note.c_str());
  }
  const TrajectoryOptions& trajectory = scene.trajectory;
  std::vector<std::vector<StampedPose>> poses = std::move(scene.poses);
  const PairChoice& choice = scene.choice;

  std::vector<std::unique_ptr<Sequence>> seqs;
  for (size_t k = 0; k < poses.size(); ++k) {
    auto seq = std::make_unique<Sequence>(config.output.gt_cloud_voxel);
    seq->dir = config.pair.enabled ? Join(dir, kSequenceNames[k]) : dir;
    seq->label = seq->dir;
    seq->seed = Rng(set_seed).Fork(kSequenceStream + k).NextU64();
    const TrajectoryOptions& seq_trajectory = k == 1 && config.pair.second ? *config.pair.second : trajectory;
    seq->nominal_camera_height = NominalCameraHeight(seq_trajectory, *scene.checker, scene.floor_z);
    PrepareSequence(run, *seq, std::move(poses[k]), scene.scene);
    seqs.push_back(std::move(seq));
  }
  std::vector<std::vector<int>> pending;
  for (auto& seq : seqs) pending.push_back(PendingFrames(run, *seq));
  for (size_t k = 0; k < seqs.size(); ++k)
    run.summary.frames_total += static_cast<int>(seqs[k]->poses.size());
  run.summary.sequences += static_cast<int>(seqs.size());
  if (run.options.merge) {
    for (size_t k = 0; k < seqs.size(); ++k) {
      if (!pending[k].empty()) {
        throw InputError(seqs[k]->dir + ": " + std::to_string(pending[k].size()) + " of " +
                         std::to_string(seqs[k]->poses.size()) + " frames are missing (first: frame " +
                         std::to_string(pending[k][0]) +
                         "); run the missing shards, or --resume to render them");
      }
    }
  }
  const bool any = std::any_of(pending.begin(), pending.end(), [](const auto& p) { return !p.empty(); });
  if (any) {
    RenderOptions render = config.render;
    render.seed = Rng(set_seed).Fork(kRenderStream).NextU64();
    const std::unique_ptr<Renderer> renderer = CreateRenderer(config.backend, scene.scene, render);
    const Clock::time_point start_pipeline = Clock::now();
    for (size_t k = 0; k < seqs.size() && !run.stopped; ++k)
      RenderFrames(run, *renderer, *seqs[k], pending[k]);
    run.summary.pipeline_s += Seconds(Clock::now() - start_pipeline);
  }
  if (run.stopped || run.shard_only) return;

  const Clock::time_point start_finalize = Clock::now();
  for (auto& seq : seqs) FinalizeSequence(run, scene, *seq, set_seed, scene_seed);
  if (config.pair.enabled) FinalizePair(run, scene, dir, seqs, choice);
  run.summary.finalize_s += Seconds(Clock::now() - start_finalize);
}

// A complete dataset whose every manifest-listed file still verifies.
bool VerifyManifest(const std::string& dir) {
  const std::string path = Join(dir, "manifest.json");
  std::error_code ec;
  if (!fs::exists(path, ec)) return false;
  const nlohmann::json manifest = nlohmann::json::parse(ReadFileBytes(path), nullptr, false);
  if (!manifest.is_object() || !manifest.contains("files") || !manifest["files"].is_object()) return false;
  for (const auto& [relative, record] : manifest["files"].items()) {
    const std::string file = Join(dir, relative);
    const auto bytes = fs::file_size(file, ec);
    if (ec || bytes != record.value("bytes", uint64_t{0})) return false;
    if (HexDigest(HashFile(file).fnv1a64) != record.value("fnv1a64", std::string())) return false;
    if (relative.ends_with("/manifest.json") && !VerifyManifest(fs::path(file).parent_path().string()))
      return false;
  }
  return true;
}

// True when a sequence under `dir` committed a frame (its marker exists):
// only then does a folder hold work a different config must not mix with.
bool HasFrameMarkers(const std::string& dir) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    const fs::path& p = it->path();
    if (p.parent_path().filename() == "frames" && p.parent_path().parent_path().filename() == kWorkDir &&
        it->is_regular_file(ec)) {
      return true;
    }
  }
  return false;
}

// Refuses folders per the rules in generate.h; returns true when a complete
// dataset verified and there is nothing to do.
bool PrepareFolder(const GenerateConfig& config, const GenerateOptions& options) {
  const std::string& dir = options.out_dir;
  const std::string state_path = Join(Join(dir, kWorkDir), "state.json");
  const FolderState state = ClassifyFolder(dir);
  const bool sharded = options.shard_count > 1;
  Json expected;
  expected["format"] = "simslam-generate-state";
  expected["version"] = SIMSLAM_VERSION;
  expected["config_hash"] = ConfigHash(config);
  const std::string expected_text = expected.dump(1) + "\n";
  if (state == FolderState::kForeign && !options.force) {
    throw InputError(dir + ": exists and is not a simslam dataset (use --force to write into it)");
  }
  if (state == FolderState::kFresh && options.merge) {
    throw InputError(dir + ": nothing to merge (no shard has written there)");
  }
  if (options.force) {
    CleanFolder(dir);
  } else if (state == FolderState::kInProgress && ReadFileBytes(state_path) != expected_text &&
             !HasFrameMarkers(dir)) {
    // A run that stopped before its first frame (a bad config, a trajectory
    // that could not be planned) left only its state: nothing to keep.
    CleanFolder(dir);
  } else if (state == FolderState::kComplete || state == FolderState::kInProgress) {
    if (ReadFileBytes(state_path) != expected_text) {
      throw InputError(dir +
                       ": holds frames generated from a different config, seed, frame count or version "
                       "(rerun that config with --resume to finish it, use --force to delete its frames and "
                       "start over, or choose another --out)");
    }
    if (state == FolderState::kComplete && !options.resume && !options.merge) {
      throw InputError(dir +
                       ": already holds a complete dataset (use --resume to verify and complete it, or "
                       "--force to regenerate)");
    }
    if (state == FolderState::kInProgress && !options.resume && !options.merge && !sharded) {
      throw InputError(dir +
                       ": holds an interrupted run (use --resume to continue it, or --force to start over)");
    }
    if (state == FolderState::kComplete && options.resume && VerifyManifest(dir)) return true;
  }
  // The commit marker goes first: a run that continues must redo finalization.
  std::error_code ec;
  fs::remove(Join(dir, "manifest.json"), ec);
  WriteFileAtomic(state_path, expected_text);
  return false;
}

}  // namespace

bool GenerateOptions::IsValid(std::string* why) const {
  const auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (out_dir.empty()) return fail("--out: required");
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    return fail("--shard: need 0 <= i < N");
  if (merge && shard_count > 1) return fail("--merge: runs once after all shards, without --shard");
  if (force && shard_count > 1)
    return fail("--force: would delete the other shards' frames; clear the folder first");
  if (force && (merge || resume))
    return fail("--force: starts over, so it cannot be combined with --merge or --resume");
  if (stop_after_frames < 0) return fail("stop_after_frames: must be >= 0");
  return true;
}

void ParseShard(const std::string& text, int* index, int* count) {
  const size_t slash = text.find('/');
  const auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos) {
      throw InputError("--shard: '" + text + "' is not i/N (e.g. 0/4)");
    }
    return std::stoi(s);
  };
  if (slash == std::string::npos) throw InputError("--shard: '" + text + "' is not i/N (e.g. 0/4)");
  *index = number(text.substr(0, slash));
  *count = number(text.substr(slash + 1));
  if (*count < 1 || *index >= *count) throw InputError("--shard: need 0 <= i < N, got '" + text + "'");
}

GenerateSummary Generate(const GenerateConfig& config, const GenerateOptions& options) {
  const Clock::time_point start = Clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (!config.IsValid(&why)) throw InputError(config.path + ": " + why);
  if (config.sensor.stateful() && (options.shard_count > 1 || options.resume || options.merge)) {
    throw InputError(
        config.path +
        ": sensor.rgb.auto_exposure: smoothing < 1 makes every frame depend on the ones before, so "
        "it cannot be sharded or resumed (use smoothing: 1)");
  }
  Run run{config, options};
  run.layout = FrameLayout::From(config);
  run.rays = RayTable::Build(config.camera);
  run.shard_only = options.shard_count > 1;
  std::error_code ec;
  const bool existed = fs::exists(options.out_dir, ec);
  const bool was_fresh = ClassifyFolder(options.out_dir) == FolderState::kFresh;
  if (PrepareFolder(config, options)) {
    run.summary.status = GenerateSummary::Status::kComplete;
    run.summary.wall_s = Seconds(Clock::now() - start);
    return run.summary;
  }

  const int sets = std::max(1, config.sets);
  try {
    for (int k = 0; k < sets && !run.stopped; ++k) {
      const std::string dir = config.sets > 0 ? Join(options.out_dir, SetName(k)) : options.out_dir;
      const auto offset = static_cast<uint64_t>(k);
      RunSet(run, dir, config.seed + offset, config.scene_seed + offset, config.trajectory.seed + offset);
    }
  } catch (...) {
    // A single run that failed before its first frame leaves the folder as
    // it found it, so the fixed config runs without --force. Shards share
    // the folder with other processes and leave it to them.
    if (was_fresh && options.shard_count == 1 && !options.merge && !HasFrameMarkers(options.out_dir)) {
      if (existed) {
        CleanFolder(options.out_dir);
      } else {
        fs::remove_all(options.out_dir, ec);
      }
    }
    throw;
  }
  if (run.stopped) {
    run.summary.status = GenerateSummary::Status::kStopped;
  } else if (run.shard_only) {
    Json shard;
    shard["shard"] = options.shard_index;
    shard["count"] = options.shard_count;
    shard["frames_rendered"] = run.summary.frames_rendered;
    WriteFileAtomic(
        Join(Join(Join(options.out_dir, kWorkDir), "shards"),
             std::to_string(options.shard_index) + "_of_" + std::to_string(options.shard_count) + ".json"),
        shard.dump(1) + "\n");
    run.summary.status = GenerateSummary::Status::kShardDone;
  } else {
    fs::remove_all(Join(Join(options.out_dir, kWorkDir), "shards"), ec);  // a merged run equals a single one
    if (config.sets > 0) {
      std::vector<std::string> names;
      for (int k = 0; k < config.sets; ++k) names.push_back(SetName(k) + "/manifest.json");
      DatasetManifest manifest = GeneratedManifest("sets", config, options.out_dir, {}, names);
      manifest.sets = config.sets;
      WriteDatasetManifest(options.out_dir, manifest);
    }
    run.summary.status = GenerateSummary::Status::kComplete;
  }
  run.summary.render_s = 1e-9 * static_cast<double>(run.timers.render_ns.load());
  run.summary.sensor_s = 1e-9 * static_cast<double>(run.timers.sensor_ns.load());
  run.summary.write_s = 1e-9 * static_cast<double>(run.timers.write_ns.load());
  run.summary.wall_s = Seconds(Clock::now() - start);
  return run.summary;
}

}  // namespace simslam
