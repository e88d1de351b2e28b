// `simslam eval run`: every metric of one SLAM run against its dataset
// (trajectory, AME_nn, view-based AME/RME, depth, tracked fraction), gathered
// into metrics.json and the data report.html draws.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "simslam/core/camera.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"
#include "simslam/eval/depth_metric.h"
#include "simslam/eval/maomaps_metric.h"
#include "simslam/eval/map_metric.h"
#include "simslam/eval/report_html.h"
#include "simslam/eval/trajectory.h"
#include "simslam/eval/view_metric.h"

namespace simslam {

struct RunEvalOptions {
  // Trajectory metrics and the alignment that also moves the map into the GT
  // world (SE3 by default: a SLAM's world frame is its own).
  TrajectoryEvalOptions trajectory;
  MapEvalOptions map;
  // max_range_m is replaced by the calibration's max_range when it has one
  // and max_range_from_calibration is set.
  ViewMetricOptions view;
  bool max_range_from_calibration = true;
  // png_scale is replaced by the calibration's depth_scale.
  DepthEvalOptions depth;
  // Voxel size when the view metric falls back to gt_cloud.ply: 5 cm, the
  // density of the generator's GT cloud.
  double gt_voxel_m = 0.05;
  // Mean spacing of the GT points sampled from scene.ply when there is no
  // gt_cloud.ply: 1 cm keeps the sampling's own NN distance (~5 mm) well
  // under the errors of RGB-D maps; at most kMaxSampledPoints are drawn.
  double gt_sample_spacing_m = 0.01;
  // Points of each cloud drawn in the report's map plot: 20k keeps
  // report.html under ~1 MB and still shows the structure of a room.
  size_t report_points = 20000;
  // With a GT mesh, also the view metric with "seen" decided by the mesh
  // (`view_mesh`): shows how much the map's own occlusion test changes it.
  bool mesh_diagnostic = true;
  // Also the MAOMaps-compatible metric (`view_maomaps`; slow: a ray march
  // per voxel and frame).
  bool maomaps = false;
  MaoMapsOptions maomaps_options;
  // Seeds the mesh sampling and the report's subsampling.
  uint64_t seed = 1;

  bool IsValid(std::string* why) const;
};

// A GT cloud drawn uniformly by area from a mesh's triangles, about one point
// per spacing^2 (at least one, at most kMaxSampledPoints).
inline constexpr size_t kMaxSampledPoints = 4'000'000;
std::vector<Eigen::Vector3f> SampleMeshSurface(const PlyData& mesh, double spacing_m, uint64_t seed);

struct RunEvalResult {
  nlohmann::json metrics;  // the metrics.json document (docs/eval.md, kind "run")
  ReportData report;       // what report.html shows
  // Every estimated pose and map point under the evaluation's alignment:
  // exactly what was scored, written beside the report.
  std::vector<StampedPose> trajectory_aligned;
  std::vector<Eigen::Vector3f> map_aligned;
  // The alignment (estimate world -> GT world); identity when nothing was tracked.
  Sim3d S_gt_est;
};

// InputError (one line, exit 2) for a simslam run folder without its
// completion mark run.json: it holds run.incomplete, or simslam's
// keyframes.txt (a run from before the mark). Other systems' folders pass.
void RequireCompleteRun(const std::string& run_dir);
// metrics.json text: paths that are not UTF-8 are written with U+FFFD
// instead of failing after the work is done.
std::string MetricsJsonText(const nlohmann::json& metrics);

// Reads SEQ_DIR and RUN_DIR (layouts in docs/eval.md) and computes every
// metric whose inputs exist; what is skipped is said in metrics["notes"].
// Writes nothing. InputError without SEQ/groundtruth.txt or RUN/trajectory.txt,
// for an incomplete run (RequireCompleteRun) and on malformed files. A run
// whose trajectory.txt has no pose is scored as 0 % tracked (with run.json's
// lost_reason in the notes).
RunEvalResult EvaluateRun(const std::string& seq_dir, const std::string& run_dir,
                          const RunEvalOptions& options = {});

// REPORT_DIR/trajectory_aligned.txt (TUM), map_aligned.ply (when the run has
// a map), metrics.json and report.html, each written atomically (the folder
// is created by the first write).
void WriteRunReport(const std::string& report_dir, const RunEvalResult& result);

}  // namespace simslam

namespace simslam {

// A MAOMaps-like pair (PAIR/first, PAIR/second, gt_cloud_merged.ply) against
// a run folder holding the same sequence folders (what `simslam slam PAIR`
// writes): each sequence scored by EvaluateRun; the inter-session transform
// of RUN/run.json against the true one (the sessions' own alignments to the
// pair's shared GT world), with the merged trajectories' ATE; RUN/merged/
// map.ply and grid against gt_cloud_merged.ply and gt_grid_merged.yaml under
// the first session's alignment. Without a merge the merged map is the union
// of the sessions' maps each under its own alignment (said in the notes).
struct PairEvalResult {
  std::vector<std::string> sequences;  // relative folders, e.g. "first", "second"
  std::vector<RunEvalResult> runs;     // one per sequence
  nlohmann::json metrics;              // kind "pair": per-sequence summaries + the merged map
};

// InputError when a sequence has no run folder, for an incomplete pair run
// (RequireCompleteRun), or as EvaluateRun.
PairEvalResult EvaluatePair(const std::string& pair_dir, const std::string& run_dir,
                            const RunEvalOptions& options = {});
// REPORT_DIR/<sequence>/ as WriteRunReport, then REPORT_DIR/metrics.json.
void WritePairReport(const std::string& report_dir, const PairEvalResult& result);

}  // namespace simslam
