// `simslam slam`: runs the SLAM over a TUM-layout sequence folder and writes
// RUN_DIR (trajectory.txt, keyframes.txt, map.ply, grid.pgm/.yaml,
// timing.json, session_map.bin, run.json last), the layout `simslam eval
// run` scores; or over a MAOMaps-like pair (first/, second/), merging the
// two sessions (docs/slam.md, "Multi-session").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/image.h"
#include "simslam/depth/depth_provider.h"
#include "simslam/slam/multi_session.h"
#include "simslam/slam/slam.h"

namespace simslam {

enum class DepthSource {
  kGroundTruth,  // depth/ (noise-free, through associations.txt)
  kSensor,       // depth_sensor/ (the sensor model's channel, associations_sensor.txt)
  kMono,         // the monocular depth network on the RGB (depth/, needs a model)
};
std::optional<DepthSource> ParseDepthSource(const std::string& name);
const char* DepthSourceName(DepthSource source);

struct RunSlamOptions {
  std::string seq_dir;
  std::string out_dir;
  DepthSource depth = DepthSource::kGroundTruth;
  // How the provider of `depth` runs; mono needs model_path.
  DepthProviderOptions depth_provider;
  // Intrinsics when the sequence has no calibration.yaml (real TUM data);
  // they override the file when both are given.
  std::optional<CameraModel> camera;
  double depth_scale = kTumDepthScale;  // depth PNG units per metre without calibration.yaml (TUM's)
  SlamOptions slam;
  std::string config_path;  // recorded in run.json; empty = built-in defaults
  int max_frames = 0;       // 0 = every frame
  bool force = false;       // write into a non-empty folder that is not a SLAM run
  bool progress = true;     // progress bar on stderr
  bool verbose = false;     // one line per frame on stdout: state, features, inliers, keyframe
  // A finished run folder (RUN_FIRST) whose session_map.bin this session is
  // registered against: RUN_DIR/merged/ gets the merged map and both
  // trajectories in RUN_FIRST's frame, run.json the transform.
  std::string prior_map;
  MergeOptions merge;  // inter-session place recognition and verification
};

struct RunSlamResult {
  SlamSummary summary;
  int skipped_frames = 0;             // unreadable, wrong size or out of order
  std::vector<std::string> warnings;  // one line per skipped frame (also on stderr)
  double tracking_median_ms = 0.0;    // features + tracking per frame
  double tracking_p95_ms = 0.0;
  // with prior_map. The session map itself is only in RUN/session_map.bin
  // (ReadSessionMap): a long run never holds it in memory.
  std::optional<MergeResult> prior_merge;
};

// InputError (one line) when the sequence cannot be used at all; frames that
// cannot be read are skipped with a warning. The outputs of what was
// processed are always written. The run folder is marked incomplete
// (run.incomplete) before anything else goes in and complete (run.json,
// then the mark removed) after everything: an interrupted run never looks
// complete, and a rerun into it is allowed.
RunSlamResult RunSlam(const RunSlamOptions& options);

// `slam` with the depth provider's noise in place of the built-in depth
// sensor's, and its loop drift limits where they are wider, unless the
// user's SLAM config (`config_given`) states its own.
// The slam runner and the closed loop both use it.
SlamOptions WithProviderDepthNoise(SlamOptions slam, const DepthProvider& provider, bool config_given);

// The name of the mark of a run folder being written.
inline constexpr const char* kIncompleteMarkName = "run.incomplete";

struct RunPairResult {
  RunSlamResult first, second;
  MergeResult merge;
};

// A pair folder (options.seq_dir holds first/ and second/): each session
// into RUN_DIR/first and RUN_DIR/second (each in its own frame, as RunSlam),
// then the merge: RUN_DIR/merged/ (map.ply, grid.pgm/.yaml,
// trajectory_first.txt and trajectory_second.txt in the first session's
// frame) when the sessions merged, and RUN_DIR/run.json (the transform, the
// matches, or why they did not merge) last.
RunPairResult RunSlamPair(const RunSlamOptions& options);

}  // namespace simslam
