// `simslam slam SEQ_DIR --out RUN_DIR`: the integrated RGB-D SLAM over a
// TUM-layout sequence, writing the run folder `simslam eval run` scores.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <string>

#include "commands.h"
#include "parse_args.h"
#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/core/sequence.h"
#include "simslam/slam/run_slam.h"

namespace simslam::cli {

namespace {

void PrintSession(const std::string& out_dir, const RunSlamResult& r) {
  const SlamSummary& s = r.summary;
  std::printf(
      "%s: %d frames, %d tracked (%.1f %%), %d skipped, %zu keyframes, %d segment(s), "
      "%d relocalisation(s) (refused: %d motion, %d depth), loops %d accepted of %d verified (refused: %d "
      "drift, %d depth, %d residual), %d map points\n",
      out_dir.c_str(), s.frames, s.tracked_frames, s.frames ? 100.0 * s.tracked_frames / s.frames : 0.0,
      r.skipped_frames, s.keyframes.size(), s.segments, s.relocalizations, s.relocalizations_refused_motion,
      s.relocalizations_refused_depth, s.loops_accepted, s.loops_detected, s.loops_refused_drift,
      s.loops_refused_depth, s.loops_refused_residual, s.map_points);
  if (!s.lost_reason.empty())
    std::printf("%s: %d of %d frames not tracked: %s\n", out_dir.c_str(), s.frames - s.tracked_frames,
                s.frames, s.lost_reason.c_str());
  std::printf("tracking: median %.1f ms, p95 %.1f ms per frame\n", r.tracking_median_ms, r.tracking_p95_ms);
}

void PrintMerge(const std::string& out_dir, const MergeResult& m) {
  if (!m.merged) {
    std::printf("%s: sessions not merged: %s\n", out_dir.c_str(), m.reason.c_str());
    return;
  }
  const Eigen::Vector3d t = m.T_first_second.translation();
  std::printf(
      "%s: sessions merged by %zu consistent place matches (%d verified of %d candidates); T_first_second "
      "t = (%.3f, %.3f, %.3f) m, rotation %.2f deg; merged map in %s/merged\n",
      out_dir.c_str(), m.consistent.size(), m.verified, m.candidates, t.x(), t.y(), t.z(),
      m.T_first_second.quaternion().angularDistance(Eigen::Quaterniond::Identity()) * 180.0 /
          std::numbers::pi,
      out_dir.c_str());
}

}  // namespace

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
  cmd->add_option("--prior-map", args->options.prior_map,
                  "a finished run folder to register this session against (its session_map.bin); "
                  "writes RUN_DIR/merged/ in its frame");
  cmd->add_flag("--deterministic", args->options.slam.deterministic,
                "byte-identical outputs on any number of threads (the mapping runs inline; slower)");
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
    if (!o.config_path.empty()) {
      const bool deterministic = o.slam.deterministic;
      o.slam = ParseSlamOptions(ConfigNode::LoadFile(o.config_path));
      o.slam.deterministic = o.slam.deterministic || deterministic;
    }
    o.progress = !args->quiet;
    // A pair (first/ and second/) runs both sessions and merges them; a set
    // of pairs runs each pair; other sequences run one by one, each into the
    // same relative folder under RUN_DIR.
    std::vector<std::string> sequences = FindSequenceFolders(o.seq_dir);
    if (sequences.empty()) sequences = {""};  // RunSlam says what is missing
    const std::string seq_root = o.seq_dir, out_root = o.out_dir;
    auto join = [](const std::string& root, const std::string& relative) {
      return relative.empty() ? root : root + "/" + relative;
    };
    std::vector<std::string> pairs;  // relative pair folders
    for (const std::string& relative : sequences) {
      const std::filesystem::path p(relative);
      if (p.filename() == "first" && std::find(sequences.begin(), sequences.end(),
                                               (p.parent_path() / "second").string()) != sequences.end())
        pairs.push_back(p.parent_path().string());
    }
    for (const std::string& pair : pairs) {
      o.seq_dir = join(seq_root, pair);
      o.out_dir = join(out_root, pair);
      const RunPairResult r = RunSlamPair(o);
      PrintSession(o.out_dir + "/first", r.first);
      PrintSession(o.out_dir + "/second", r.second);
      PrintMerge(o.out_dir, r.merge);
    }
    for (const std::string& relative : sequences) {
      const std::filesystem::path p(relative);
      const std::string parent = p.parent_path().string();
      if ((p.filename() == "first" || p.filename() == "second") &&
          std::find(pairs.begin(), pairs.end(), parent) != pairs.end())
        continue;
      o.seq_dir = join(seq_root, relative);
      o.out_dir = join(out_root, relative);
      const RunSlamResult r = RunSlam(o);
      PrintSession(o.out_dir, r);
      if (r.prior_merge) PrintMerge(o.out_dir, *r.prior_merge);
    }
  });
}

}  // namespace simslam::cli
