// `simslam eval traj|map|depth|view|run`: score a trajectory, a map or depth
// maps against ground truth, or a whole SLAM run against its dataset; a
// table on stdout, the JSON of docs/eval.md (schema simslam.eval/2) and, for
// `run`, report.html.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/sequence.h"
#include "simslam/eval/cloud_io.h"
#include "simslam/eval/report_json.h"
#include "simslam/eval/run_eval.h"
#include "simslam/eval/trajectory_io.h"

namespace simslam::cli {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

void PrintHeader() {
  std::printf("%-16s %12s %12s %12s %12s %12s %12s %8s\n", "metric", "rmse", "mean", "median", "std", "min",
              "max", "n");
}

void PrintRow(const char* name, const ErrorStatistics& s, double scale = 1.0) {
  if (s.n == 0) {
    std::printf("%-16s %12s %12s %12s %12s %12s %12s %8zu\n", name, "-", "-", "-", "-", "-", "-", s.n);
    return;
  }
  std::printf("%-16s %12.6f %12.6f %12.6f %12.6f %12.6f %12.6f %8zu\n", name, s.rmse * scale, s.mean * scale,
              s.median * scale, s.std * scale, s.min * scale, s.max * scale, s.n);
}

void WriteJson(const std::string& path, const nlohmann::json& json) {
  if (path.empty()) return;
  WriteFileAtomic(path, json.dump(2) + "\n");
  std::printf("wrote %s\n", path.c_str());
}

struct TrajArgs {
  std::string gt, est, format = "auto", gt_times, est_times, align = "se3", delta_unit = "f", json;
  TrajectoryEvalOptions options;
};

void RunTraj(TrajArgs& args) {
  const std::optional<TrajectoryFormat> format = ParseTrajectoryFormat(args.format);
  if (!format) throw InputError("--format: unknown format '" + args.format + "' (tum, kitti, euroc or auto)");
  const std::optional<AlignmentType> align = ParseAlignmentType(args.align);
  if (!align) throw InputError("--align: unknown alignment '" + args.align + "' (none, origin, se3 or sim3)");
  const std::optional<DeltaUnit> unit = ParseDeltaUnit(args.delta_unit);
  if (!unit) throw InputError("--delta-unit: unknown unit '" + args.delta_unit + "' (f, s or m)");
  args.options.alignment = *align;
  args.options.rpe_delta_unit = *unit;

  const TrajectoryFile gt = ReadTrajectory(args.gt, {*format, args.gt_times});
  const TrajectoryFile est = ReadTrajectory(args.est, {*format, args.est_times});
  for (const TrajectoryFile* file : {&gt, &est}) {
    for (const std::string& w : file->warnings) std::fprintf(stderr, "simslam: warning: %s\n", w.c_str());
  }
  args.options.associate_by_index = !gt.has_timestamps || !est.has_timestamps;
  if (args.options.associate_by_index && *unit == DeltaUnit::kSeconds) {
    throw InputError("--delta-unit s needs timestamps; give KITTI times with --gt-times/--est-times");
  }
  const TrajectoryEvalResult r = EvaluateTrajectory(gt.poses, est.poses, args.options);

  const double scale = r.alignment.S_gt_est.scale();
  std::printf("gt %s (%zu poses, %s), est %s (%zu poses, %s)\n", args.gt.c_str(), r.gt_count,
              TrajectoryFormatName(gt.format), args.est.c_str(), r.est_count,
              TrajectoryFormatName(est.format));
  std::printf("matched %zu pairs %s, alignment %s (scale %.6f)\n", r.matched,
              args.options.associate_by_index ? "by index" : "by time", AlignmentTypeName(r.alignment.type),
              scale);
  PrintHeader();
  PrintRow("ATE [m]", r.ate);
  PrintRow("RPE trans [m]", r.rpe_trans);
  PrintRow("RPE rot [deg]", r.rpe_rot, kDegPerRad);
  PrintRow("E_trans [m/m]", r.e_trans);
  PrintRow("E_rot [deg/m]", r.e_rot, kDegPerRad);
  std::printf("RPE delta %g %s; E_trans/E_rot per metre of path, %zu steps shorter than %g m skipped\n",
              args.options.rpe_delta, DeltaUnitName(*unit), r.e_skipped_steps, args.options.min_step_m);
  if (r.kitti_overall.n > 0) {
    std::printf("KITTI t_err %.4f %%  r_err %.6f deg/m  over %zu segments\n", 100.0 * r.kitti_overall.t_err,
                kDegPerRad * r.kitti_overall.r_err_rad_per_m, r.kitti_overall.n);
  } else {
    std::printf("KITTI: no segment fits in the trajectory\n");
  }
  WriteJson(args.json, TrajectoryResultToJson(r, args.options));
}

struct MapArgs {
  std::string gt, est, json;
  bool no_floor = false;
  double floor_z = std::numeric_limits<double>::quiet_NaN();
  MapEvalOptions options;
};

// The floor cut and its warnings, shared by `eval map` and `eval run`.
void PrintFloor(const MapEvalResult& r) {
  for (const std::string& w : r.warnings) std::fprintf(stderr, "simslam: warning: %s\n", w.c_str());
  if (r.floor_removed) {
    std::printf("floor: %s at z %.3f m; removed %zu of %zu gt, %zu of %zu est points\n",
                FloorRuleName(r.floor_rule), -r.floor.offset / r.floor.normal.z(),
                r.gt_points - r.gt_points_no_floor, r.gt_points, r.est_points - r.est_points_no_floor,
                r.est_points);
  } else if (!r.note.empty()) {
    std::printf("no floor-free result: %s\n", r.note.c_str());
  }
}

void RunMap(MapArgs& args) {
  args.options.without_floor = !args.no_floor;
  if (std::isfinite(args.floor_z)) args.options.floor_z = args.floor_z;
  const std::vector<Eigen::Vector3f> gt = ReadPointCloud(args.gt);
  const std::vector<Eigen::Vector3f> est = ReadPointCloud(args.est);
  const MapEvalResult r = EvaluateMap(gt, est, args.options);
  std::printf("gt %s (%zu points), est %s (%zu points)\n", args.gt.c_str(), r.gt_points, args.est.c_str(),
              r.est_points);
  PrintHeader();
  PrintRow("AME_nn [m]", r.ame_nn);
  if (r.floor_removed) PrintRow("no floor [m]", r.ame_nn_no_floor);
  PrintFloor(r);
  WriteJson(args.json, MapResultToJson(r, args.options));
}

struct DepthArgs {
  std::string gt, est, json;
  DepthEvalOptions options;
};

void PrintDepthRow(const char* name, const DepthErrors& e) {
  std::printf("%-8s %10.6f %10.6f %10.6f %10.6f %8.4f %8.4f %8.4f %10zu\n", name, e.abs_rel, e.sq_rel, e.rmse,
              e.rmse_log, e.delta1, e.delta2, e.delta3, e.n);
}

void RunDepth(DepthArgs& args) {
  const DepthEvalResult r = EvaluateDepthDirectories(args.gt, args.est, args.options);
  for (const std::string& missing : r.unmatched_gt) {
    std::fprintf(stderr, "simslam: warning: %s: no estimate of that name\n", missing.c_str());
  }
  std::printf("%zu images, %zu GT pixels without an estimate\n", r.images, r.est_missing);
  std::printf("%-8s %10s %10s %10s %10s %8s %8s %8s %10s\n", "pixels", "AbsRel", "SqRel", "RMSE", "RMSE_log",
              "d<1.25", "d<1.25^2", "d<1.25^3", "n");
  PrintDepthRow("all", r.all);
  PrintDepthRow("edges", r.edges);
  WriteJson(args.json, DepthResultToJson(r, args.options));
}

struct ViewArgs {
  std::string map, est, gt, gt_surface, camera, seq, align = "none", visibility = "map", json;
  double gt_voxel_m = 0.05;
  AssociationOptions association;
  ViewMetricOptions options;
};

CameraModel ParseCamera(const std::string& text) {
  std::istringstream in(text);
  CameraModel camera;
  if (!(in >> camera.width >> camera.height >> camera.fx >> camera.fy >> camera.cx >> camera.cy)) {
    throw InputError("--camera: expected \"W H fx fy cx cy\", got '" + text + "'");
  }
  std::string why;
  if (!camera.IsValid(&why)) throw InputError("--camera: " + why);
  return camera;
}

Visibility ParseVisibilityOption(const std::string& name) {
  const std::optional<Visibility> visibility = ParseVisibility(name);
  if (!visibility) throw InputError("--visibility: unknown mode '" + name + "' (map, mesh, fov or maomaps)");
  return *visibility;
}

void PrintMaoMaps(const MaoMapsResult& r) {
  std::printf(
      "MAOMaps-compatible (OctoMap voxels): %zu est voxels, %zu never visible, %zu without a GT voxel\n",
      r.est_voxels, r.not_visible, r.no_correspondence);
  std::printf("%-8s %14s %14s %10s\n", "pick", "abs mean [m]", "rel mean [m]", "pairs");
  for (const auto& [name, v] : {std::pair<const char*, const MaoMapsValues*>{"first", &r.first},
                                {"last", &r.last},
                                {"nearest", &r.nearest},
                                {"all", &r.all}})
    std::printf("%-8s %14.6f %14.6f %10zu\n", name, v->abs_mean, v->rel_mean, v->pairs);
}

void PrintViewRow(const char* name, const ViewMetricValues& v) {
  std::printf("%-8s %12.6f %12.6f %12.6f %10zu\n", name, v.ame, v.rme, v.rme_literal, v.n);
}

void RunView(ViewArgs& args) {
  const std::optional<AlignmentType> align = ParseAlignmentType(args.align);
  if (!align) throw InputError("--align: unknown alignment '" + args.align + "' (none, origin, se3 or sim3)");
  const bool maomaps = args.visibility == "maomaps";
  if (!maomaps) args.options.visibility = ParseVisibilityOption(args.visibility);
  // The intrinsics decide what is in view: a guessed camera scores a 320x240
  // run as if it were 640x480 (0.134 m instead of 0.029 m), so none is guessed.
  CameraModel camera;
  if (!args.camera.empty()) {
    camera = ParseCamera(args.camera);
  } else if (!args.seq.empty()) {
    camera = ReadSequenceCalibration((std::filesystem::path(args.seq) / "calibration.yaml").string()).camera;
  } else {
    throw InputError(
        "eval view: no camera: give --seq SEQ_DIR (its calibration.yaml) or --camera \"W H fx fy cx cy\"");
  }
  const TrajectoryFile gt = ReadTrajectory(args.gt);
  const TrajectoryFile est = ReadTrajectory(args.est);
  const Association association = gt.has_timestamps && est.has_timestamps
                                      ? AssociateByTime(gt.poses, est.poses, args.association)
                                      : AssociateByIndex(gt.poses.size(), est.poses.size(), args.association);
  std::vector<SE3d> T_true;
  std::vector<SE3d> T_est;
  for (const auto& [g, e] : association.pairs) {
    T_true.push_back(gt.poses[g].T_world_camera);
    T_est.push_back(est.poses[e].T_world_camera);
  }
  // The map lives in the estimate's world: one alignment moves both.
  const Alignment alignment = AlignTrajectories(T_true, T_est, *align);
  for (SE3d& T : T_est) T = alignment.S_gt_est.Apply(T);
  std::vector<Eigen::Vector3f> map = ReadPointCloud(args.map);
  for (Eigen::Vector3f& p : map) p = (alignment.S_gt_est * p.cast<double>()).cast<float>();
  if (maomaps) {
    // Their procedure voxelises a GT cloud: a mesh is sampled first, as
    // `eval run` samples one (its spacing and seed).
    const RunEvalOptions sampling;
    const bool ply = std::filesystem::path(args.gt_surface).extension() == ".ply";
    const PlyData surface = ply ? ReadPly(args.gt_surface) : PlyData{};
    const std::vector<Eigen::Vector3f> gt_cloud =
        surface.faces.empty() ? ReadPointCloud(args.gt_surface)
                              : SampleMeshSurface(surface, sampling.gt_sample_spacing_m, sampling.seed);
    const MaoMapsResult r = EvaluateMaoMapsMetric(gt_cloud, map, T_est, T_true, camera);
    PrintMaoMaps(r);
    WriteJson(args.json, MaoMapsResultToJson(r, MaoMapsOptions{}));
    return;
  }
  const auto raycaster = LoadGroundTruthRaycaster(args.gt_surface, args.gt_voxel_m);
  const ViewMetricResult r = EvaluateViewMetric(map, T_est, T_true, camera, *raycaster, args.options);
  std::printf(
      "%zu points over %zu matched frames (alignment %s): %zu never seen, %zu without a GT hit, "
      "%zu correspondences, %zu (point, frame) pairs hidden\n",
      r.points, r.frames, AlignmentTypeName(alignment.type), r.never_seen, r.no_hit, r.correspondences,
      r.hidden);
  std::printf("visibility %s, map spacing %.4f m (%s)\n", VisibilityName(args.options.visibility),
              r.map_spacing_m, r.map_spacing_measured ? "measured" : "given");
  std::printf("%-8s %12s %12s %12s %10s\n", "pick", "AME [m]", "RME [m]", "RME lit [m]", "n");
  PrintViewRow("first", r.first);
  PrintViewRow("last", r.last);
  PrintViewRow("closest", r.closest);
  PrintViewRow("all", r.all);
  WriteJson(args.json, ViewResultToJson(r, args.options));
}

struct RunArgs {
  std::string seq, run, out, align = "se3", visibility = "map";
  bool max_range_given = false;
  RunEvalOptions options;
};

// One summary line of metrics.json: `key` (a statistics object's rmse, or a
// number) when present, "-" when the run or dataset lacked its inputs.
void PrintRunValue(const char* name, const nlohmann::json& value, const char* unit) {
  const nlohmann::json& v = value.is_object() && value.contains("rmse") ? value["rmse"] : value;
  if (v.is_number()) {
    std::printf("%-24s %12.6f %s\n", name, v.get<double>(), unit);
  } else {
    std::printf("%-24s %12s\n", name, "-");
  }
}

// The notes and headline values of one scored run, and where its report went.
void PrintRunSummary(const std::string& run, const std::string& out, const RunEvalResult& r,
                     const std::string& align) {
  for (const auto& note : r.metrics["notes"])
    std::fprintf(stderr, "simslam: note: %s\n", note.get<std::string>().c_str());
  const nlohmann::json& m = r.metrics;
  std::printf("%s: %zu of %zu frames tracked (%.3f), alignment %s\n", run.c_str(), m["matched"].get<size_t>(),
              m["gt_poses"].get<size_t>(), m["tracked_fraction"].get<double>(), align.c_str());
  PrintRunValue("ATE rmse", m["ate"], "m");
  PrintRunValue("RPE trans rmse", m["rpe_trans"], "m");
  PrintRunValue("RPE rot rmse", m["rpe_rot_deg"], "deg");
  PrintRunValue("AME_nn", m["ame_nn"], "m");
  PrintRunValue("AME_nn no floor", m["ame_nn_no_floor"], "m");
  const nlohmann::json none;
  PrintRunValue("AME view (all)", m["ame_view"].is_null() ? none : m["ame_view"]["all"]["rmse"], "m");
  PrintRunValue("RME view (all)", m["rme_view"].is_null() ? none : m["rme_view"]["all"]["rmse"], "m");
  PrintRunValue("depth AbsRel", m["depth"].is_null() ? none : m["depth"]["all"]["abs_rel"], "");
  std::printf("wrote %s/metrics.json, report.html, trajectory_aligned.txt and map_aligned.ply\n",
              out.c_str());
}

void RunRun(RunArgs& args) {
  const std::optional<AlignmentType> align = ParseAlignmentType(args.align);
  if (!align) throw InputError("--align: unknown alignment '" + args.align + "' (none, origin, se3 or sim3)");
  args.options.trajectory.alignment = *align;
  args.options.view.visibility = ParseVisibilityOption(args.visibility);
  args.options.max_range_from_calibration = !args.max_range_given;
  // Everything is computed before the report folder is touched: a failed
  // evaluation leaves no half-written report behind.
  if (IsPairFolder(args.seq) && !IsSequenceFolder(args.seq)) {
    const PairEvalResult pair = EvaluatePair(args.seq, args.run, args.options);
    WritePairReport(args.out, pair);
    for (size_t i = 0; i < pair.runs.size(); ++i)
      PrintRunSummary(pair.sequences[i], (std::filesystem::path(args.out) / pair.sequences[i]).string(),
                      pair.runs[i], args.align);
    for (const auto& note : pair.metrics["notes"])
      std::fprintf(stderr, "simslam: note: %s\n", note.get<std::string>().c_str());
    const nlohmann::json& merged = pair.metrics["merged_map"];
    PrintRunValue("merged map AME_nn", merged.is_null() ? merged : merged["ame_nn"], "m");
    std::printf("wrote %s/metrics.json\n", args.out.c_str());
    return;
  }
  const RunEvalResult r = EvaluateRun(args.seq, args.run, args.options);
  WriteRunReport(args.out, r);
  PrintRunSummary(args.run, args.out, r, args.align);
}

}  // namespace

void RegisterEvalCommand(CLI::App& app) {
  auto* eval =
      app.add_subcommand("eval", "Score trajectories, maps and depth against ground truth (docs/eval.md)");
  eval->require_subcommand(1);

  auto traj = std::make_shared<TrajArgs>();
  auto* t =
      eval->add_subcommand("traj", "ATE, RPE, E_trans/E_rot and KITTI errors of an estimated trajectory");
  t->add_option("--gt", traj->gt, "ground-truth trajectory (TUM, KITTI or EuRoC)")->required();
  t->add_option("--est", traj->est, "estimated trajectory")->required();
  t->add_option("--format", traj->format, "tum|kitti|euroc|auto (auto: detected from the content)")
      ->capture_default_str();
  t->add_option("--gt-times", traj->gt_times, "KITTI: times file of the ground truth (else match by index)");
  t->add_option("--est-times", traj->est_times, "KITTI: times file of the estimate");
  t->add_option("--align", traj->align, "none|origin|se3|sim3")->capture_default_str();
  t->add_option("--max-diff", traj->options.association.max_diff_s, "largest stamp difference of a pair, s")
      ->capture_default_str();
  t->add_option("--offset", traj->options.association.offset_s, "added to estimate stamps, s")
      ->capture_default_str();
  t->add_option("--min-matched", traj->options.association.min_matched, "fewest pairs accepted")
      ->capture_default_str();
  t->add_option("--delta", traj->options.rpe_delta, "RPE step")->capture_default_str();
  t->add_option("--delta-unit", traj->delta_unit, "RPE step unit: f (frames), s (seconds), m (metres)")
      ->capture_default_str();
  t->add_option("--kitti-lengths", traj->options.kitti_lengths_m, "KITTI segment lengths, m")->delimiter(',');
  t->add_option("--kitti-step", traj->options.kitti_step_frames, "KITTI: a segment starts every N frames")
      ->capture_default_str();
  t->add_flag("--tum-compat", traj->options.tum_compat,
              "RPE as TUM's evaluate_rpe.py computes it (nearest step, last pair dropped, inverse motions)");
  t->add_option("--min-step", traj->options.min_step_m,
                "E_trans/E_rot: true steps shorter than this are skipped and counted, m")
      ->capture_default_str();
  t->add_option("--json", traj->json, "write the results as JSON");
  t->callback([traj] { RunTraj(*traj); });

  auto map = std::make_shared<MapArgs>();
  auto* m = eval->add_subcommand("map",
                                 "AME_nn of an estimated cloud against the GT cloud, with and without floor");
  m->add_option("--gt", map->gt, "ground-truth cloud (.ply, .pcd, .xyz)")->required();
  m->add_option("--est", map->est, "estimated cloud (.ply, .pcd, .xyz)")->required();
  m->add_flag("--no-floor", map->no_floor, "skip the floor-removed variant (ame_nn_no_floor is null)");
  m->add_option("--floor-band", map->options.floor.band_m,
                "points this close to the floor plane are floor, m")
      ->capture_default_str();
  m->add_option(
      "--floor-z", map->floor_z,
      "the GT floor level (a dataset's floor_z); default: the lowest horizontal RANSAC plane of the GT");
  m->add_option("--floor-support", map->options.floor.min_support,
                "share of the GT points a plane must hold to be the floor (RANSAC)")
      ->capture_default_str();
  m->add_option("--json", map->json, "write the results as JSON");
  m->callback([map] { RunMap(*map); });

  auto depth = std::make_shared<DepthArgs>();
  auto* d =
      eval->add_subcommand("depth", "AbsRel, SqRel, RMSE, RMSE_log, delta and edge errors of depth maps");
  d->add_option("--gt", depth->gt, "GT depth directory or file (16-bit PNG x scale, or EXR metres)")
      ->required();
  d->add_option("--est", depth->est, "estimated depth directory or file, matched to GT by file name")
      ->required();
  d->add_option("--max-depth", depth->options.max_depth_m, "GT pixels beyond this are ignored, m")
      ->capture_default_str();
  d->add_option("--png-scale", depth->options.png_scale, "PNG units per metre")->capture_default_str();
  d->add_option("--json", depth->json, "write the results as JSON");
  d->callback([depth] { RunDepth(*depth); });

  auto view = std::make_shared<ViewArgs>();
  auto* v = eval->add_subcommand(
      "view", "View-based AME/RME: estimated points against the GT seen through the same pixel");
  v->add_option("--map", view->map, "estimated map cloud (.ply, .pcd, .xyz)")->required();
  v->add_option("--est", view->est, "estimated trajectory (the map's frame)")->required();
  v->add_option("--gt", view->gt, "ground-truth trajectory")->required();
  v->add_option("--gt-surface", view->gt_surface,
                "GT mesh (PLY with faces, e.g. SEQ/scene.ply) or GT cloud (voxelised)")
      ->required();
  v->add_option("--seq", view->seq, "dataset folder whose calibration.yaml gives the camera");
  v->add_option("--camera", view->camera, "intrinsics \"W H fx fy cx cy\" (overrides --seq)");
  v->add_option(
       "--visibility", view->visibility,
       "map (default), mesh (GT mesh from the estimated pose), fov, or maomaps (MAOMaps' own procedure)")
      ->capture_default_str();
  v->add_option("--align", view->align, "none|origin|se3|sim3, applied to estimate and map")
      ->capture_default_str();
  v->add_option("--max-diff", view->association.max_diff_s, "largest stamp difference of a pair, s")
      ->capture_default_str();
  v->add_option("--max-range", view->options.max_range_m, "sensor range, m")->capture_default_str();
  v->add_option("--map-voxel", view->options.map_voxel_m,
                "estimated map spacing s for the visibility test, m (default 0: measured from the map)")
      ->capture_default_str();
  v->add_option("--gt-voxel", view->gt_voxel_m, "voxel size when the GT is a cloud, m")
      ->capture_default_str();
  v->add_option("--json", view->json, "write the results as JSON");
  v->callback([view] { RunView(*view); });

  auto run = std::make_shared<RunArgs>();
  auto* r = eval->add_subcommand(
      "run", "Every metric of a SLAM run folder against its dataset: metrics.json and report.html");
  r->add_option("SEQ_DIR", run->seq, "dataset folder (groundtruth.txt, calibration.yaml, scene.ply, ...)")
      ->required();
  r->add_option("RUN_DIR", run->run, "SLAM output folder (trajectory.txt, map.ply, depth/, run.json)")
      ->required();
  r->add_option("--out,-o", run->out, "report folder (created after the metrics succeed)")->required();
  r->add_option("--align", run->align, "none|origin|se3|sim3, applied to trajectory and map")
      ->capture_default_str();
  r->add_option("--max-diff", run->options.trajectory.association.max_diff_s,
                "largest stamp difference of a pair, s")
      ->capture_default_str();
  auto* max_range =
      r->add_option("--max-range", run->options.view.max_range_m,
                    "sensor range for the view metric, m (default: calibration max_range, else 10)");
  r->add_option("--map-voxel", run->options.view.map_voxel_m,
                "estimated map spacing s for the visibility test, m (default 0: measured from the map)")
      ->capture_default_str();
  r->add_option("--visibility", run->visibility,
                "map (default), mesh (GT mesh from the estimated pose) or fov")
      ->capture_default_str();
  r->add_flag("--maomaps", run->options.maomaps,
              "also the MAOMaps-compatible metric (OctoMap voxels; slow on long runs)");
  r->add_flag("!--no-mesh-diagnostic", run->options.mesh_diagnostic,
              "skip the view metric with GT-mesh visibility reported beside the default");
  r->add_option("--gt-voxel", run->options.gt_voxel_m, "voxel size when the GT is gt_cloud.ply, m")
      ->capture_default_str();
  r->add_option("--report-points", run->options.report_points, "points of each cloud drawn in report.html")
      ->capture_default_str();
  r->callback([run, max_range] {
    run->max_range_given = max_range->count() > 0;
    RunRun(*run);
  });
}

}  // namespace simslam::cli
