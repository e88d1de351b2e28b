// The sequence driver of `simslam slam` (see run_slam.h).
#include "simslam/slam/run_slam.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/progress.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

// Without the camera height the floor is this low percentile of the map's
// heights: robust to a few points below the floor, and the floor is the
// lowest large surface a ground robot or hand-held camera sees.
constexpr double kFloorPercentile = 0.02;

// The depth noise the SLAM weighs mono depth with, sigma(z) = a + b (z -
// 0.4)^2 as in SlamOptions (docs/depth.md): the network errs by ~15-20 % of
// depth (held-out AbsRel), not by a depth sensor's millimetres. With the
// sensor's sigma, bundle adjustment trusted the network's depth over the
// image and the demo sequence tracked 41 % of its frames; with these, 98 %.
constexpr double kMonoDepthSigmaM = 0.05;
constexpr double kMonoDepthSigmaGrowth = 0.03;

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(q * static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

nlohmann::json StageJson(const std::vector<double>& ms) {
  nlohmann::json j;
  j["count"] = ms.size();
  if (ms.empty()) return j;
  double total = 0.0;
  for (double v : ms) total += v;
  j["median_ms"] = Percentile(ms, 0.5);
  j["p95_ms"] = Percentile(ms, 0.95);
  j["max_ms"] = *std::max_element(ms.begin(), ms.end());
  j["mean_ms"] = total / static_cast<double>(ms.size());
  j["total_ms"] = total;
  return j;
}

// The output folder: new, empty, or an earlier SLAM run (run.json); anything
// else needs --force so that nobody's files are mixed with ours.
void PrepareOutput(const RunSlamOptions& options) {
  std::error_code ec;
  const fs::path out(options.out_dir);
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) throw InputError(options.out_dir + ": exists and is not a folder");
    if (!fs::is_empty(out, ec) && !fs::exists(out / "run.json", ec) && !options.force) {
      throw InputError(options.out_dir +
                       ": folder is not empty and holds no SLAM run (run.json); "
                       "choose another --out or pass --force");
    }
    // run.json is the commit marker: it goes first so that an interrupted
    // rewrite never looks complete.
    fs::remove(out / "run.json", ec);
  }
  fs::create_directories(out, ec);
  if (ec) throw InputError(options.out_dir + ": cannot create the folder: " + ec.message());
}

void WriteKeyframes(const std::string& path, const std::vector<SlamKeyframe>& keyframes) {
  std::string text = "# simslam keyframes: timestamp tx ty tz qx qy qz qw id segment (T_world_camera)\n";
  char line[256];
  for (const SlamKeyframe& k : keyframes) {
    const Eigen::Vector3d t = k.T_world_camera.translation();
    const Eigen::Quaterniond q = k.T_world_camera.quaternion();
    std::snprintf(line, sizeof(line), "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f %d %d\n", NsToSeconds(k.t_ns),
                  t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w(), k.id, k.segment);
    text += line;
  }
  WriteFileAtomic(path, text);
}

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux reports KiB
}

}  // namespace

std::optional<DepthSource> ParseDepthSource(const std::string& name) {
  if (name == "gt") return DepthSource::kGroundTruth;
  if (name == "sensor") return DepthSource::kSensor;
  if (name == "mono") return DepthSource::kMono;
  return std::nullopt;
}

const char* DepthSourceName(DepthSource source) {
  switch (source) {
    case DepthSource::kGroundTruth:
      return "gt";
    case DepthSource::kSensor:
      return "sensor";
    case DepthSource::kMono:
      return "mono";
  }
  return "?";
}

RunSlamResult RunSlam(const RunSlamOptions& options) {
  const fs::path seq(options.seq_dir);
  std::error_code ec;
  if (!fs::is_directory(seq, ec)) throw InputError(options.seq_dir + ": not a folder");

  SequenceCalibration calibration;
  calibration.depth_scale = options.depth_scale;
  if (fs::is_regular_file(seq / "calibration.yaml", ec)) {
    calibration = ReadSequenceCalibration((seq / "calibration.yaml").string());
  } else if (!options.camera) {
    throw InputError(options.seq_dir +
                     ": no calibration.yaml; give the intrinsics with --camera \"W H fx fy cx cy\"");
  }
  if (options.camera) calibration.camera = *options.camera;
  const CameraModel& camera = calibration.camera;

  const bool sensor = options.depth == DepthSource::kSensor;
  if (sensor && !fs::is_regular_file(seq / "associations_sensor.txt", ec)) {
    throw InputError(options.seq_dir +
                     ": --depth sensor needs associations_sensor.txt (a dataset generated with "
                     "a depth sensor model)");
  }
  std::vector<SequenceFrame> frames =
      ReadSequenceFrames(options.seq_dir, sensor ? "associations_sensor.txt" : "associations.txt",
                         sensor ? "depth_sensor.txt" : "depth.txt");
  if (frames.empty()) throw InputError(options.seq_dir + ": the sequence lists no frames");
  if (options.max_frames > 0 && static_cast<int>(frames.size()) > options.max_frames) {
    frames.resize(options.max_frames);
  }
  // Before the output folder is touched: a bad model leaves nothing behind.
  const std::unique_ptr<DepthProvider> provider =
      CreateDepthProvider(DepthSourceName(options.depth), camera, options.depth_provider);
  PrepareOutput(options);

  RunSlamResult result;
  const double camera_height = calibration.camera_height_m.value_or(0.0);
  // A --config states its own depth noise; the built-in defaults are a
  // depth sensor's, so the network's replace them.
  SlamOptions slam_options = options.slam;
  if (!provider->UsesSequenceDepth() && options.config_path.empty()) {
    slam_options.tracking.depth_sigma_m = kMonoDepthSigmaM;
    slam_options.tracking.depth_sigma_growth = kMonoDepthSigmaGrowth;
  }
  SlamSystem slam(camera, slam_options, camera_height);
  std::vector<double> depth_ms;  // the provider's time per frame (the network's, for mono)
  {
    Progress progress("slam " + seq.filename().string(), static_cast<int>(frames.size()), options.progress);
    int64_t last_t_ns = 0;
    bool any = false;
    auto skip = [&](const std::string& why) {
      ++result.skipped_frames;
      result.warnings.push_back(why);
      if (options.progress) std::fprintf(stderr, "simslam: warning: %s\n", why.c_str());
    };
    for (const SequenceFrame& frame : frames) {
      progress.Advance();
      if (any && frame.t_rgb_ns <= last_t_ns) {
        skip(frame.rgb_path + ": timestamp " + std::to_string(NsToSeconds(frame.t_rgb_ns)) +
             " is not after the previous frame's; frame skipped");
        continue;
      }
      ImageRgb8 rgb;
      ImageF32 depth;
      const bool reads_depth = provider->UsesSequenceDepth();
      try {
        rgb = ReadImageRgb8(frame.rgb_path);
        if (reads_depth) depth = DecodeDepth(ReadImageU16(frame.depth_path), calibration.depth_scale);
      } catch (const InputError& e) {
        skip(std::string(e.what()) + "; frame skipped");
        continue;
      }
      if (rgb.width != camera.width || rgb.height != camera.height ||
          (reads_depth && (depth.width != camera.width || depth.height != camera.height))) {
        skip(frame.rgb_path + ": images are " + std::to_string(rgb.width) + "x" + std::to_string(rgb.height) +
             " (rgb) and " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
             " (depth), the calibration says " + std::to_string(camera.width) + "x" +
             std::to_string(camera.height) + "; frame skipped");
        continue;
      }
      const auto depth_start = std::chrono::steady_clock::now();
      depth = provider->Depth(rgb, std::move(depth));
      depth_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - depth_start).count());
      const TrackResult tracked = slam.Track(frame.t_rgb_ns, rgb, depth);
      if (options.verbose) {
        std::printf("%.6f %-15s features %4d inliers %4d%s\n", NsToSeconds(frame.t_rgb_ns),
                    TrackingStateName(tracked.state), tracked.features, tracked.inliers,
                    tracked.keyframe ? " keyframe" : "");
      }
      last_t_ns = frame.t_rgb_ns;
      any = true;
    }
  }
  result.summary = slam.Finish();
  const SlamSummary& s = result.summary;

  const fs::path out(options.out_dir);
  WriteTumTrajectory((out / "trajectory.txt").string(), s.trajectory,
                     "simslam slam: T_world_camera of every tracked frame (final poses)");
  WriteKeyframes((out / "keyframes.txt").string(), s.keyframes);
  PlyData map = slam.BuildMap();
  double floor_z = 0.0;
  if (!calibration.camera_height_m) {
    std::vector<double> z;
    z.reserve(map.positions.size());
    for (const Eigen::Vector3f& p : map.positions) z.push_back(p.z());
    floor_z = Percentile(std::move(z), kFloorPercentile);
  }
  map.comments.push_back("simslam slam map of " + seq.filename().string() + ", depth " +
                         DepthSourceName(options.depth));
  WritePly((out / "map.ply").string(), map);
  if (!s.keyframes.empty()) WriteMapServerGrid((out / "grid.yaml").string(), slam.BuildGrid(floor_z));

  std::vector<double> per_frame(s.times.features.size());
  for (size_t i = 0; i < per_frame.size(); ++i) per_frame[i] = s.times.features[i] + s.times.tracking[i];
  result.tracking_median_ms = Percentile(per_frame, 0.5);
  result.tracking_p95_ms = Percentile(per_frame, 0.95);
  nlohmann::json timing;
  timing["schema"] = "simslam.slam_timing/1";
  timing["frame"] = StageJson(per_frame);
  timing["depth"] = StageJson(depth_ms);
  timing["features"] = StageJson(s.times.features);
  timing["tracking"] = StageJson(s.times.tracking);
  timing["local_ba"] = StageJson(s.times.local_ba);
  timing["loop_detection"] = StageJson(s.times.loop_detection);
  timing["optimization"] = StageJson(s.times.optimization);
  timing["peak_rss_mb"] = PeakRssMb();
  WriteFileAtomic((out / "timing.json").string(), timing.dump(2) + "\n");

  nlohmann::json run;
  run["schema"] = "simslam.slam/1";
  run["version"] = SIMSLAM_VERSION;
  run["sequence"] = options.seq_dir;
  run["depth"] = DepthSourceName(options.depth);
  if (!provider->UsesSequenceDepth()) {
    run["depth_model"] = options.depth_provider.model_path;
    run["depth_refine"] = options.depth_provider.refine;
  }
  run["config"] = options.config_path.empty() ? nlohmann::json() : nlohmann::json(options.config_path);
  run["options"] = SlamOptionsJson(slam_options);
  run["camera"] = {{"width", camera.width},
                   {"height", camera.height},
                   {"fx", camera.fx},
                   {"fy", camera.fy},
                   {"cx", camera.cx},
                   {"cy", camera.cy},
                   {"distortion", DistortionModelName(camera.distortion)}};
  run["frames"] = frames.size();
  run["frames_processed"] = s.frames;
  run["frames_skipped"] = result.skipped_frames;
  run["frames_tracked"] = s.tracked_frames;
  run["tracked_fraction"] = frames.empty() ? 0.0 : static_cast<double>(s.tracked_frames) / frames.size();
  run["keyframes"] = s.keyframes.size();
  run["segments"] = s.segments;
  run["relocalizations"] = s.relocalizations;
  run["loops_detected"] = s.loops_detected;
  run["loops_accepted"] = s.loops_accepted;
  run["map_points"] = map.positions.size();
  run["floor_z"] = floor_z;
  run["warnings"] = result.warnings;
  WriteFileAtomic((out / "run.json").string(), run.dump(2) + "\n");
  return result;
}

}  // namespace simslam
