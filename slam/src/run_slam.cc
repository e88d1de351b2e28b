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

// JSON text of a document whose strings may hold paths that are not UTF-8
// (a Linux path is any bytes): invalid bytes become U+FFFD instead of an
// exception after all the work is done.
std::string JsonText(const nlohmann::json& document) {
  return document.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

// Everything a run writes, so that a rerun leaves nothing of the last one
// that it does not write again.
const char* const kRunOutputs[] = {"trajectory.txt", "keyframes.txt", "map.ply",         "grid.pgm",
                                   "grid.yaml",      "timing.json",   "session_map.bin", "run.json"};

// The output folder: new, empty, an earlier SLAM run (run.json) or an
// interrupted one (run.incomplete); anything else needs --force so that
// nobody's files are mixed with ours. Marks it incomplete, then clears the
// last run's outputs (run.json first), so that from here until the end
// the folder never looks complete.
void PrepareOutput(const std::string& out_dir, bool force, const std::vector<std::string>& subfolders = {}) {
  std::error_code ec;
  const fs::path out(out_dir);
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) throw InputError(out_dir + ": exists and is not a folder");
    const bool ours = fs::exists(out / "run.json", ec) || fs::exists(out / kIncompleteMarkName, ec);
    if (!ours && !force && !fs::is_empty(out, ec)) {
      // The layout of a pair run from before run.json marked pairs: only the
      // sessions' folders.
      bool only_sessions = !subfolders.empty();
      for (const fs::directory_entry& e : fs::directory_iterator(out, ec))
        only_sessions =
            only_sessions && e.is_directory() &&
            std::find(subfolders.begin(), subfolders.end(), e.path().filename().string()) != subfolders.end();
      if (!only_sessions) {
        if (fs::exists(out / "trajectory.txt", ec))
          throw InputError(out_dir +
                           ": holds an incomplete SLAM run (trajectory.txt but no run.json: it was "
                           "interrupted); pass --force to overwrite it, or choose another --out");
        throw InputError(out_dir +
                         ": folder is not empty and holds no SLAM run (run.json); "
                         "choose another --out or pass --force");
      }
    }
  }
  fs::create_directories(out, ec);
  if (ec) throw InputError(out_dir + ": cannot create the folder: " + ec.message());
  WriteFileAtomic((out / kIncompleteMarkName).string(),
                  "simslam slam is writing this folder; without run.json beside this file the run is not "
                  "complete (interrupted): rerun it\n");
  fs::remove(out / "run.json", ec);
  for (const char* name : kRunOutputs) fs::remove(out / name, ec);
  fs::remove_all(out / "merged", ec);
}

// run.json, the completion mark, then the incomplete mark goes.
void MarkComplete(const fs::path& out, const nlohmann::json& run) {
  WriteFileAtomic((out / "run.json").string(), JsonText(run));
  std::error_code ec;
  fs::remove(out / kIncompleteMarkName, ec);
}

nlohmann::json PoseJson(const SE3d& T) {
  const Eigen::Quaterniond& q = T.quaternion();
  return {T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w()};
}

// run.json's account of a merge: the transform and its support, or why not.
nlohmann::json MergeJson(const MergeResult& merge) {
  nlohmann::json j;
  j["merged"] = merge.merged;
  j["reason"] = merge.merged ? nlohmann::json() : nlohmann::json(merge.reason);
  j["T_first_second"] = merge.merged ? PoseJson(merge.T_first_second) : nlohmann::json();
  j["T_first_second_format"] = "tx ty tz qx qy qz qw: maps the second session's frame into the first's";
  j["queries"] = merge.queries;
  j["candidates"] = merge.candidates;
  j["verified"] = merge.verified;
  nlohmann::json matches = nlohmann::json::array();
  for (const InterSessionMatch& m : merge.consistent)
    matches.push_back({{"first_keyframe", m.first_id},
                       {"second_keyframe", m.second_id},
                       {"place_score", m.place_score},
                       {"pnp_inliers", m.pnp_inliers},
                       {"icp_rms_m", m.icp_rms_m},
                       {"icp_overlap", m.icp_overlap}});
  j["matches"] = matches;
  return j;
}

// DIR/merged/: the merged map and grid, both trajectories in the first
// session's frame.
void WriteMerged(const fs::path& dir, const SessionMap& first, const SessionMap& second,
                 const std::vector<StampedPose>& trajectory_first,
                 const std::vector<StampedPose>& trajectory_second, const MergeResult& merge,
                 const DenseMapOptions& map_options) {
  const fs::path merged = dir / "merged";
  WriteTumTrajectory((merged / "trajectory_first.txt").string(),
                     MoveTrajectory(trajectory_first, first, merge.T_first_keyframe_first),
                     "simslam slam: the first session after the merge, T_first_camera");
  WriteTumTrajectory((merged / "trajectory_second.txt").string(),
                     MoveTrajectory(trajectory_second, second, merge.T_first_keyframe_second),
                     "simslam slam: the second session after the merge, T_first_camera");
  MergedMap map = BuildMergedMap(first, second, merge, map_options);
  map.cloud.comments.push_back("simslam slam: the merged map of two sessions, in the first's frame");
  WritePly((merged / "map.ply").string(), map.cloud);
  if (map.grid.width > 0) WriteMapServerGrid((merged / "grid.yaml").string(), map.grid);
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

SlamOptions WithProviderDepthNoise(SlamOptions slam, const DepthProvider& provider, bool config_given) {
  const std::optional<DepthNoise> noise = provider.Noise();
  if (noise && !config_given) {
    slam.tracking.depth_sigma_m = noise->sigma_m;
    slam.tracking.depth_sigma_growth = noise->sigma_growth;
    slam.loop.max_drift_m = std::max(slam.loop.max_drift_m, noise->drift_m);
    slam.loop.max_drift_ratio = std::max(slam.loop.max_drift_ratio, noise->drift_ratio);
    slam.loop.max_drift_deg_per_m = std::max(slam.loop.max_drift_deg_per_m, noise->drift_deg_per_m);
  }
  return slam;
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
  std::optional<SessionMap> prior;
  if (!options.prior_map.empty()) {
    const fs::path prior_dir(options.prior_map);
    if (!fs::is_regular_file(prior_dir / "run.json", ec))
      throw InputError(options.prior_map + ": --prior-map: not a finished SLAM run (no run.json)");
    if (!fs::is_regular_file(prior_dir / "session_map.bin", ec))
      throw InputError(options.prior_map +
                       ": --prior-map: no session_map.bin (a run of an older simslam); rerun `simslam slam` "
                       "into it");
    prior = ReadSessionMap((prior_dir / "session_map.bin").string());
    const CameraModel& c = prior->camera;
    if (c.width != camera.width || c.height != camera.height)
      throw InputError(options.prior_map + ": --prior-map: its camera is " + std::to_string(c.width) + "x" +
                       std::to_string(c.height) + ", this sequence's " + std::to_string(camera.width) + "x" +
                       std::to_string(camera.height));
    std::string why;
    if (!options.merge.IsValid(&why)) throw InputError(why);
  }
  PrepareOutput(options.out_dir, options.force);

  RunSlamResult result;
  const double camera_height = calibration.camera_height_m.value_or(0.0);
  const SlamOptions slam_options =
      WithProviderDepthNoise(options.slam, *provider, /*config_given=*/!options.config_path.empty());
  SlamSystem slam(camera, slam_options, camera_height);
  SessionRecorder recorder(camera, slam_options, options.out_dir);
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
      if (tracked.keyframe) recorder.AddKeyframeFrame(frame.t_rgb_ns, rgb, depth);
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
  WriteFileAtomic((out / "timing.json").string(), JsonText(timing));
  recorder.Write((out / "session_map.bin").string(), s.keyframes, floor_z);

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
  run["loops_refused"] = {{"drift", s.loops_refused_drift},
                          {"depth", s.loops_refused_depth},
                          {"residual", s.loops_refused_residual}};
  run["relocalizations_refused"] = {{"motion", s.relocalizations_refused_motion},
                                    {"depth", s.relocalizations_refused_depth}};
  run["map_points"] = map.positions.size();
  run["floor_z"] = floor_z;
  // Why the frames that were not tracked failed (empty when most were).
  run["lost_reason"] = s.lost_reason.empty() ? nlohmann::json() : nlohmann::json(s.lost_reason);
  run["warnings"] = result.warnings;
  run["session_map"] = "session_map.bin";
  if (prior) {
    const SessionMap session = ReadSessionMap((out / "session_map.bin").string());
    MergeResult merge = MergeSessions(*prior, session, options.merge);
    nlohmann::json j = MergeJson(merge);
    j["prior_map"] = options.prior_map;
    if (merge.merged) {
      const std::vector<StampedPose> prior_trajectory =
          ReadTumTrajectory((fs::path(options.prior_map) / "trajectory.txt").string());
      WriteMerged(out, *prior, session, prior_trajectory, s.trajectory, merge, slam_options.map);
    }
    run["prior_map"] = j;
    result.prior_merge = std::move(merge);
  }
  MarkComplete(out, run);
  return result;
}

RunPairResult RunSlamPair(const RunSlamOptions& options) {
  const fs::path pair(options.seq_dir), out(options.out_dir);
  std::error_code ec;
  for (const char* session : {"first", "second"}) {
    if (!IsSequenceFolder((pair / session).string()))
      throw InputError(options.seq_dir + ": not a pair: no sequence folder " + session + "/");
  }
  if (!options.prior_map.empty())
    throw InputError("--prior-map: give a sequence, not a pair (a pair merges its own two sessions)");
  std::string why;
  if (!options.merge.IsValid(&why)) throw InputError(why);
  PrepareOutput(options.out_dir, options.force, {"first", "second"});
  RunPairResult result;
  RunSlamOptions session = options;
  session.force = true;  // the pair folder is ours now; stale session folders are rewritten
  session.seq_dir = (pair / "first").string();
  session.out_dir = (out / "first").string();
  result.first = RunSlam(session);
  session.seq_dir = (pair / "second").string();
  session.out_dir = (out / "second").string();
  result.second = RunSlam(session);

  const SessionMap first = ReadSessionMap((out / "first" / "session_map.bin").string());
  const SessionMap second = ReadSessionMap((out / "second" / "session_map.bin").string());
  result.merge = MergeSessions(first, second, options.merge);
  if (result.merge.merged) {
    WriteMerged(out, first, second, result.first.summary.trajectory, result.second.summary.trajectory,
                result.merge, options.slam.map);
  }
  nlohmann::json run;
  run["schema"] = "simslam.slam_pair/1";
  run["version"] = SIMSLAM_VERSION;
  run["pair"] = options.seq_dir;
  run["sessions"] = {"first", "second"};
  run["depth"] = DepthSourceName(options.depth);
  run["inter_session"] = MergeJson(result.merge);
  run["merged_outputs"] = result.merge.merged ? nlohmann::json("merged") : nlohmann::json();
  MarkComplete(out, run);
  return result;
}

}  // namespace simslam
