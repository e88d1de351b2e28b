// `simslam slam`: runs the SLAM over a TUM-layout sequence folder and writes
// RUN_DIR (trajectory.txt, keyframes.txt, map.ply, grid.pgm/.yaml,
// timing.json, run.json last), the layout `simslam eval run` scores.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/depth/depth_provider.h"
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
  double depth_scale = 5000.0;  // depth PNG units per metre without calibration.yaml (TUM's)
  SlamOptions slam;
  std::string config_path;  // recorded in run.json; empty = built-in defaults
  int max_frames = 0;       // 0 = every frame
  bool force = false;       // write into a non-empty folder that is not a SLAM run
  bool progress = true;     // progress bar on stderr
  bool verbose = false;     // one line per frame on stdout: state, features, inliers, keyframe
};

struct RunSlamResult {
  SlamSummary summary;
  int skipped_frames = 0;             // unreadable, wrong size or out of order
  std::vector<std::string> warnings;  // one line per skipped frame (also on stderr)
  double tracking_median_ms = 0.0;    // features + tracking per frame
  double tracking_p95_ms = 0.0;
};

// InputError (one line) when the sequence cannot be used at all; frames that
// cannot be read are skipped with a warning. The outputs of what was
// processed are always written.
RunSlamResult RunSlam(const RunSlamOptions& options);

}  // namespace simslam
