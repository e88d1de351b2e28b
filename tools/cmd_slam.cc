// `simslam slam SEQ_DIR --out RUN_DIR`: the integrated RGB-D SLAM over a
// TUM-layout sequence, writing the run folder `simslam eval run` scores.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "parse_args.h"
#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/core/sequence.h"
#include "simslam/slam/run_slam.h"

namespace simslam::cli {

void RegisterSlamCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "slam",
      "Run the RGB-D SLAM on a TUM-layout sequence, or on every sequence of a pair or set (docs/slam.md)");
  struct Args {
    RunSlamOptions options;
    std::string depth = "gt";
    std::string camera;
    bool no_depth_refine = false;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("sequence", args->options.seq_dir, "sequence folder (simslam's or TUM RGB-D's layout)")
      ->required();
  cmd->add_option("--out,-o", args->options.out_dir, "run folder to write")->required();
  cmd->add_option("--depth", args->depth, "depth source: gt (depth/), sensor (depth_sensor/) or mono");
  cmd->add_option("--depth-model", args->options.depth_provider.model_path,
                  "--depth mono: the ONNX depth network (depth/models/fastdepth_sim.onnx)");
  cmd->add_flag("--no-depth-refine", args->no_depth_refine,
                "--depth mono: skip the guided-filter edge refinement of the network's depth");
  cmd->add_option("--config,-c", args->options.config_path, "SLAM parameters (configs/slam/default.yaml)");
  cmd->add_option("--camera", args->camera,
                  "\"W H fx fy cx cy\" for sequences without calibration.yaml (TUM fr1: "
                  "\"640 480 517.3 516.5 318.6 255.3\")");
  cmd->add_option("--depth-scale", args->options.depth_scale,
                  "depth PNG units per metre without calibration.yaml (default 5000, TUM's)");
  cmd->add_option("--frames", args->options.max_frames, "process only the first N frames");
  cmd->add_flag("--force", args->options.force, "write into a non-empty folder that is not a SLAM run");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress bar or warnings on stderr");
  cmd->add_flag("--verbose,-v", args->options.verbose,
                "one line per frame: tracking state, features, inliers");
  cmd->callback([args] {
    RunSlamOptions& o = args->options;
    const std::optional<DepthSource> depth = ParseDepthSource(args->depth);
    if (!depth) throw InputError("--depth: unknown source '" + args->depth + "' (gt, sensor or mono)");
    o.depth = *depth;
    o.depth_provider.refine = !args->no_depth_refine;
    if (!args->camera.empty()) o.camera = ParseCamera(args->camera);
    if (!(o.depth_scale > 0.0)) throw InputError("--depth-scale: must be > 0");
    if (!o.config_path.empty()) o.slam = ParseSlamOptions(ConfigNode::LoadFile(o.config_path));
    o.progress = !args->quiet;
    // A pair or a set of pairs runs every sequence into the same relative
    // folder under RUN_DIR.
    std::vector<std::string> sequences = FindSequenceFolders(o.seq_dir);
    if (sequences.empty()) sequences = {""};  // RunSlam says what is missing
    const std::string seq_root = o.seq_dir, out_root = o.out_dir;
    for (const std::string& relative : sequences) {
      o.seq_dir = relative.empty() ? seq_root : seq_root + "/" + relative;
      o.out_dir = relative.empty() ? out_root : out_root + "/" + relative;
      const RunSlamResult r = RunSlam(o);
      const SlamSummary& s = r.summary;
      std::printf(
          "%s: %d frames, %d tracked (%.1f %%), %d skipped, %zu keyframes, %d segment(s), "
          "%d relocalisation(s), loops %d accepted of %d verified, %d map points\n",
          o.out_dir.c_str(), s.frames, s.tracked_frames, s.frames ? 100.0 * s.tracked_frames / s.frames : 0.0,
          r.skipped_frames, s.keyframes.size(), s.segments, s.relocalizations, s.loops_accepted,
          s.loops_detected, s.map_points);
      std::printf("tracking: median %.1f ms, p95 %.1f ms per frame\n", r.tracking_median_ms,
                  r.tracking_p95_ms);
    }
  });
}

}  // namespace simslam::cli
