// One SLAM run against its dataset: reads SEQ_DIR and RUN_DIR, runs every
// metric whose inputs exist, and assembles metrics.json and the report data
// (see run_eval.h).
#include "simslam/eval/run_eval.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>
#include <sstream>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/ply.h"
#include "simslam/core/rng.h"
#include "simslam/eval/cloud_io.h"
#include "simslam/eval/report_json.h"
#include "simslam/eval/trajectory_io.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
// RNG streams of the two uses of the seed, so either can change alone.
constexpr uint64_t kMeshSampleStream = 1;
constexpr uint64_t kReportStream = 2;

bool IsFile(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

bool IsDirectory(const fs::path& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

std::string Sig(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

std::vector<std::string> StatsRow(const std::string& name, const ErrorStatistics& s, double scale = 1.0) {
  if (s.n == 0) return {name, "-", "-", "-", "-", "0"};
  return {name,
          Sig(s.rmse * scale),
          Sig(s.mean * scale),
          Sig(s.median * scale),
          Sig(s.max * scale),
          std::to_string(s.n)};
}

std::vector<std::string> StatsHeader() { return {"metric", "rmse", "mean", "median", "max", "n"}; }

// k of n indices, uniformly without replacement (partial Fisher-Yates),
// sorted so the plot keeps the file's spatial order.
std::vector<size_t> Subsample(size_t n, size_t k, Rng* rng) {
  std::vector<size_t> index(n);
  std::iota(index.begin(), index.end(), size_t{0});
  if (k >= n) return index;
  for (size_t i = 0; i < k; ++i) {
    const size_t j =
        static_cast<size_t>(rng->UniformInt(static_cast<int64_t>(i), static_cast<int64_t>(n - 1)));
    std::swap(index[i], index[j]);
  }
  index.resize(k);
  std::sort(index.begin(), index.end());
  return index;
}

// A JSON document of report_json.h without its envelope, nested in metrics.json.
nlohmann::json Nested(nlohmann::json document) {
  document.erase("schema");
  document.erase("kind");
  return document;
}

// Lines of a text file that are not blank or '#' comments.
size_t CountDataLines(const fs::path& path) {
  std::istringstream in(ReadFileBytes(path.string()));
  size_t count = 0;
  for (std::string line; std::getline(in, line);) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos && line[first] != '#') ++count;
  }
  return count;
}

std::string DisplayName(const std::string& dir) {
  const fs::path normal = fs::path(dir).lexically_normal();
  const std::string name = (normal.has_filename() ? normal : normal.parent_path()).filename().string();
  return name.empty() ? dir : name;
}

// run.json of a run folder: null when absent, discarded when not JSON.
nlohmann::json ReadRunJson(const std::string& run_dir) {
  const fs::path path = fs::path(run_dir) / "run.json";
  if (!IsFile(path)) return nullptr;
  return nlohmann::json::parse(ReadFileBytes(path.string()), nullptr, /*allow_exceptions=*/false);
}

// A run that tracked no frame is scored, not refused: 0 % tracked, no
// trajectory or map metric, and the SLAM's own reason when it gave one.
RunEvalResult NothingTracked(const std::string& seq_dir, const std::string& run_dir,
                             const nlohmann::json& run_json) {
  const fs::path seq(seq_dir);
  const size_t gt_poses = ReadTrajectory((seq / "groundtruth.txt").string()).poses.size();
  std::string reason;
  if (run_json.is_object() && run_json.contains("lost_reason") && run_json["lost_reason"].is_string())
    reason = run_json["lost_reason"].get<std::string>();
  const std::string note = run_dir + "/trajectory.txt: no tracked frame" +
                           (reason.empty() ? std::string(" (the run gives no reason)") : ": " + reason);
  RunEvalResult result;
  nlohmann::json& m = result.metrics;
  m = {{"schema", kEvalJsonSchema},
       {"kind", "run"},
       {"sequence", seq_dir},
       {"run", run_dir},
       {"gt_poses", gt_poses},
       {"est_poses", 0},
       {"matched", 0},
       {"tracked_fraction", 0.0},
       {"run_reported_tracked_fraction", 0.0},
       {"run_lost_reason", reason.empty() ? nlohmann::json() : nlohmann::json(reason)},
       {"ate", nullptr},
       {"rpe_trans", nullptr},
       {"rpe_rot_deg", nullptr},
       {"map", nullptr},
       {"ame_nn", nullptr},
       {"ame_nn_no_floor", nullptr},
       {"view", nullptr},
       {"ame_view", nullptr},
       {"rme_view", nullptr},
       {"depth", nullptr},
       {"notes", {note}}};
  ReportData& report = result.report;
  report.sequence = seq_dir;
  report.run = run_dir;
  report.subtitle = DisplayName(run_dir) + " vs " + DisplayName(seq_dir) + ": 0 of " +
                    std::to_string(gt_poses) + " frames tracked";
  report.notes = {note};
  ReportTable summary{"Summary", {{"quantity", "value"}}};
  summary.rows.push_back({"frames tracked", "0 / " + std::to_string(gt_poses)});
  summary.rows.push_back({"why", reason.empty() ? "-" : reason});
  report.tables.push_back(summary);
  return result;
}

}  // namespace

void RequireCompleteRun(const std::string& run_dir) {
  const fs::path run(run_dir);
  if (IsFile(run / "run.json")) return;
  bool ours = IsFile(run / "run.incomplete");
  if (!ours && IsFile(run / "keyframes.txt"))
    ours = ReadFileBytes((run / "keyframes.txt").string()).rfind("# simslam keyframes", 0) == 0;
  if (ours)
    throw InputError(run_dir +
                     ": an incomplete SLAM run (no run.json: it was interrupted or ran out of disk); rerun "
                     "`simslam slam` into it");
}

std::string MetricsJsonText(const nlohmann::json& metrics) {
  return metrics.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

bool RunEvalOptions::IsValid(std::string* why) const {
  if (!trajectory.IsValid(why) || !map.IsValid(why) || !view.IsValid(why) || !depth.IsValid(why))
    return false;
  if (!(gt_voxel_m > 0.0) || !std::isfinite(gt_voxel_m)) {
    *why = "GT voxel size must be > 0";
    return false;
  }
  if (!(gt_sample_spacing_m > 0.0) || !std::isfinite(gt_sample_spacing_m)) {
    *why = "GT sample spacing must be > 0";
    return false;
  }
  return true;
}

std::vector<Eigen::Vector3f> SampleMeshSurface(const PlyData& mesh, double spacing_m, uint64_t seed) {
  std::vector<double> cumulative_area;
  cumulative_area.reserve(mesh.faces.size());
  double total = 0.0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || static_cast<size_t>(f[k]) >= mesh.positions.size())
        throw InputError("GT mesh: a face refers to vertex " + std::to_string(f[k]) + " of " +
                         std::to_string(mesh.positions.size()));
    }
    const Eigen::Vector3d a = mesh.positions[f[0]].cast<double>();
    total +=
        0.5 * (mesh.positions[f[1]].cast<double>() - a).cross(mesh.positions[f[2]].cast<double>() - a).norm();
    cumulative_area.push_back(total);
  }
  if (!(total > 0.0)) throw InputError("GT mesh: no face with a positive area to sample");
  const double wanted = std::round(total / (spacing_m * spacing_m));
  const size_t count = static_cast<size_t>(std::clamp(wanted, 1.0, static_cast<double>(kMaxSampledPoints)));
  Rng rng = Rng(seed).Fork(kMeshSampleStream);
  std::vector<Eigen::Vector3f> points;
  points.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    const double u = rng.Uniform(0.0, total);
    const size_t face =
        std::min(static_cast<size_t>(std::upper_bound(cumulative_area.begin(), cumulative_area.end(), u) -
                                     cumulative_area.begin()),
                 mesh.faces.size() - 1);
    const Eigen::Vector3i& f = mesh.faces[face];
    // Uniform barycentric coordinates by the square-root mapping.
    const double r1 = std::sqrt(rng.Uniform());
    const double r2 = rng.Uniform();
    const Eigen::Vector3d p = (1.0 - r1) * mesh.positions[f[0]].cast<double>() +
                              r1 * (1.0 - r2) * mesh.positions[f[1]].cast<double>() +
                              r1 * r2 * mesh.positions[f[2]].cast<double>();
    points.push_back(p.cast<float>());
  }
  return points;
}

RunEvalResult EvaluateRun(const std::string& seq_dir, const std::string& run_dir,
                          const RunEvalOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("eval run: " + why);
  const fs::path seq(seq_dir);
  const fs::path run(run_dir);
  if (!IsDirectory(run)) throw InputError(run_dir + ": not a folder (expected the SLAM run's output folder)");
  RequireCompleteRun(run_dir);
  if (!IsFile(run / "trajectory.txt"))
    throw InputError(run_dir + ": no trajectory.txt (expected the SLAM run's output folder)");
  if (!IsFile(seq / "groundtruth.txt"))
    throw InputError(seq_dir + ": no groundtruth.txt (expected a dataset folder, docs/eval.md)");
  const nlohmann::json run_json = ReadRunJson(run_dir);
  if (CountDataLines(run / "trajectory.txt") == 0) return NothingTracked(seq_dir, run_dir, run_json);

  std::vector<std::string> notes;
  const TrajectoryFile gt = ReadTrajectory((seq / "groundtruth.txt").string());
  const TrajectoryFile est = ReadTrajectory((run / "trajectory.txt").string());
  for (const TrajectoryFile* file : {&gt, &est})
    notes.insert(notes.end(), file->warnings.begin(), file->warnings.end());

  // Trajectory metrics, then the same association and alignment again for
  // the per-frame errors and the poses the map metrics need.
  TrajectoryEvalOptions trajectory_options = options.trajectory;
  trajectory_options.associate_by_index = !gt.has_timestamps || !est.has_timestamps;
  if (trajectory_options.associate_by_index && trajectory_options.rpe_delta_unit == DeltaUnit::kSeconds)
    throw InputError(run_dir + "/trajectory.txt: has no timestamps, so the RPE step cannot be in seconds");
  const TrajectoryEvalResult traj = EvaluateTrajectory(gt.poses, est.poses, trajectory_options);
  const Association association =
      trajectory_options.associate_by_index
          ? AssociateByIndex(gt.poses.size(), est.poses.size(), trajectory_options.association)
          : AssociateByTime(gt.poses, est.poses, trajectory_options.association);
  const Sim3d& S_gt_est = traj.alignment.S_gt_est;
  std::vector<SE3d> T_world_camera_true;
  std::vector<SE3d> T_world_camera_est;  // aligned into the GT world
  std::vector<int64_t> t_ns;
  for (const auto& [g, e] : association.pairs) {
    T_world_camera_true.push_back(gt.poses[g].T_world_camera);
    T_world_camera_est.push_back(S_gt_est.Apply(est.poses[e].T_world_camera));
    t_ns.push_back(gt.poses[g].t_ns);
  }
  const std::vector<double> ate = AteErrors(T_world_camera_true, T_world_camera_est);

  nlohmann::json m = TrajectoryResultToJson(traj, trajectory_options);
  m["kind"] = "run";
  m["sequence"] = seq_dir;
  m["run"] = run_dir;
  const double tracked_fraction = static_cast<double>(traj.matched) / static_cast<double>(gt.poses.size());
  m["tracked_fraction"] = tracked_fraction;
  m["run_reported_tracked_fraction"] = nullptr;
  m["run_lost_reason"] = nullptr;
  if (run_json.is_discarded()) {
    notes.push_back(run_dir + "/run.json: not valid JSON; ignored");
  } else if (run_json.is_object()) {
    if (run_json.contains("tracked_fraction") && run_json["tracked_fraction"].is_number())
      m["run_reported_tracked_fraction"] = run_json["tracked_fraction"];
    if (run_json.contains("lost_reason") && run_json["lost_reason"].is_string())
      m["run_lost_reason"] = run_json["lost_reason"];
  }
  m["keyframes"] = IsFile(run / "keyframes.txt") ? nlohmann::json(CountDataLines(run / "keyframes.txt"))
                                                 : nlohmann::json();

  std::optional<SequenceCalibration> calibration;
  if (IsFile(seq / "calibration.yaml")) {
    calibration = ReadSequenceCalibration((seq / "calibration.yaml").string());
  } else {
    notes.push_back(seq_dir + ": no calibration.yaml: no view-based metrics (they need the intrinsics)");
  }

  // The GT: scene.ply (exact mesh) for the view rays, gt_cloud.ply for
  // AME_nn; each stands in for the other when it is missing.
  std::optional<PlyData> mesh;
  if (IsFile(seq / "scene.ply")) {
    mesh = ReadPly((seq / "scene.ply").string());
    if (mesh->faces.empty()) {
      notes.push_back(seq_dir + "/scene.ply: no faces; the GT cloud stands in for it");
      mesh.reset();
    }
  }
  std::vector<Eigen::Vector3f> gt_cloud;
  std::string gt_cloud_source;
  if (IsFile(seq / "gt_cloud.ply")) {
    gt_cloud = ReadPointCloud((seq / "gt_cloud.ply").string());
    gt_cloud_source = "gt_cloud.ply";
  } else if (mesh) {
    gt_cloud = SampleMeshSurface(*mesh, options.gt_sample_spacing_m, options.seed);
    gt_cloud_source = "scene.ply (sampled, " + Sig(options.gt_sample_spacing_m) + " m spacing)";
  }

  std::vector<Eigen::Vector3f> map;
  if (IsFile(run / "map.ply")) {
    map = ReadPointCloud((run / "map.ply").string());
    // The map lives in the estimate's world: the trajectory's alignment moves it too.
    for (Eigen::Vector3f& p : map) p = (S_gt_est * p.cast<double>()).cast<float>();
  } else {
    notes.push_back(run_dir + ": no map.ply: no map metrics");
  }

  m["map"] = nullptr;
  m["ame_nn"] = nullptr;
  m["ame_nn_no_floor"] = nullptr;
  MapEvalResult map_result;
  if (!map.empty() && !gt_cloud.empty()) {
    // The floor is the dataset's (METRICS.md 5); RANSAC planes above the
    // lowest true camera are never the floor.
    MapEvalOptions map_options = options.map;
    if (calibration && calibration->floor_z_m && !map_options.floor_z)
      map_options.floor_z = calibration->floor_z_m;
    for (const SE3d& T : T_world_camera_true)
      map_options.max_floor_z = std::min(map_options.max_floor_z, T.translation().z());
    map_result = EvaluateMap(gt_cloud, map, map_options);
    notes.insert(notes.end(), map_result.warnings.begin(), map_result.warnings.end());
    nlohmann::json map_json = Nested(MapResultToJson(map_result, map_options));
    m["ame_nn"] = map_json["ame_nn"];
    m["ame_nn_no_floor"] = map_json["ame_nn_no_floor"];
    map_json.erase("ame_nn");
    map_json.erase("ame_nn_no_floor");
    map_json["gt_source"] = gt_cloud_source;
    m["map"] = map_json;
  } else if (!map.empty()) {
    notes.push_back(seq_dir + ": neither gt_cloud.ply nor scene.ply: no AME_nn");
  }

  m["view"] = nullptr;
  m["view_mesh"] = nullptr;
  m["view_maomaps"] = nullptr;
  double view_mesh_ame = std::numeric_limits<double>::quiet_NaN();
  std::optional<MaoMapsResult> maomaps;
  m["ame_view"] = nullptr;
  m["rme_view"] = nullptr;
  m["rme_literal_view"] = nullptr;
  ViewMetricResult view;
  const bool have_gt_surface = mesh.has_value() || !gt_cloud.empty();
  if (!map.empty() && calibration && have_gt_surface) {
    ViewMetricOptions view_options = options.view;
    if (options.max_range_from_calibration && calibration->max_range_m)
      view_options.max_range_m = *calibration->max_range_m;
    const std::unique_ptr<GroundTruthRaycaster> raycaster =
        mesh ? CreateMeshRaycaster(*mesh) : CreateVoxelRaycaster(gt_cloud, options.gt_voxel_m);
    view = EvaluateViewMetric(map, T_world_camera_est, T_world_camera_true, calibration->camera, *raycaster,
                              view_options);
    nlohmann::json view_json = Nested(ViewResultToJson(view, view_options));
    nlohmann::json ame = nlohmann::json::object();
    nlohmann::json rme = nlohmann::json::object();
    nlohmann::json rme_literal = nlohmann::json::object();
    nlohmann::json n = nlohmann::json::object();
    const std::pair<const char*, const ViewMetricValues*> picks[] = {
        {"first", &view.first}, {"last", &view.last}, {"closest", &view.closest}, {"all", &view.all}};
    for (const auto& [pick, values] : picks) {
      ame[pick] = ErrorStatisticsToJson(values->ame_stats);
      rme[pick] = ErrorStatisticsToJson(values->rme_stats);
      rme_literal[pick] = ErrorStatisticsToJson(values->rme_literal_stats);
      n[pick] = values->n;
      view_json.erase(pick);
    }
    view_json["n"] = n;
    view_json["gt_surface"] =
        mesh ? "scene.ply (mesh)" : gt_cloud_source + " (voxels " + Sig(options.gt_voxel_m) + " m)";
    m["view"] = view_json;
    m["ame_view"] = ame;
    m["rme_view"] = rme;
    m["rme_literal_view"] = rme_literal;
    // Beside the default, the same metric with "seen" decided by the GT mesh:
    // how much the map's own occlusion test moves the score.
    if (mesh && options.mesh_diagnostic && view_options.visibility != Visibility::kMesh) {
      ViewMetricOptions mesh_options = view_options;
      mesh_options.visibility = Visibility::kMesh;
      const ViewMetricResult r = EvaluateViewMetric(map, T_world_camera_est, T_world_camera_true,
                                                    calibration->camera, *raycaster, mesh_options);
      m["view_mesh"] = {{"ame_all", ErrorStatisticsToJson(r.all.ame_stats)},
                        {"rme_all", ErrorStatisticsToJson(r.all.rme_stats)},
                        {"n", r.all.n},
                        {"hidden", r.hidden}};
      view_mesh_ame = r.all.ame;
    }
    if (options.maomaps) {
      const MaoMapsResult r = EvaluateMaoMapsMetric(
          gt_cloud.empty() ? SampleMeshSurface(*mesh, options.gt_sample_spacing_m, options.seed) : gt_cloud,
          map, T_world_camera_est, T_world_camera_true, calibration->camera, options.maomaps_options);
      m["view_maomaps"] = MaoMapsResultToJson(r, options.maomaps_options);
      maomaps = r;
    }
  } else if (!map.empty() && calibration) {
    notes.push_back(seq_dir + ": neither scene.ply nor gt_cloud.ply: no view-based metrics");
  }

  m["depth"] = nullptr;
  DepthEvalResult depth;
  bool have_depth = false;
  if (IsDirectory(run / "depth")) {
    if (IsDirectory(seq / "depth")) {
      DepthEvalOptions depth_options = options.depth;
      if (calibration) depth_options.png_scale = calibration->depth_scale;
      depth = EvaluateDepthDirectories((seq / "depth").string(), (run / "depth").string(), depth_options);
      m["depth"] = Nested(DepthResultToJson(depth, depth_options));
      have_depth = true;
      if (!depth.unmatched_gt.empty())
        notes.push_back(std::to_string(depth.unmatched_gt.size()) + " GT depth maps have no estimate");
    } else {
      notes.push_back(seq_dir + ": no depth/ folder to score " + run_dir + "/depth against");
    }
  }
  m["notes"] = notes;

  // The report: tables of what was computed, then the plot data.
  RunEvalResult result;
  ReportData& report = result.report;
  report.sequence = seq_dir;
  report.run = run_dir;
  char subtitle[256];
  std::snprintf(
      subtitle, sizeof subtitle, "%s vs %s: alignment %s (scale %.4f); %zu of %zu frames tracked (%.1f%%)",
      DisplayName(run_dir).c_str(), DisplayName(seq_dir).c_str(), AlignmentTypeName(traj.alignment.type),
      S_gt_est.scale(), traj.matched, gt.poses.size(), 100.0 * tracked_fraction);
  report.subtitle = subtitle;
  report.notes = notes;

  // KITTI-style sub-trajectory errors first: of the drift measures they are
  // the ones that neither explode on short steps nor depend on one bad pose.
  ReportTable trajectory_table{"Trajectory", {StatsHeader()}};
  if (traj.kitti_overall.n > 0) {
    const std::string segments = std::to_string(traj.kitti_overall.n);
    trajectory_table.rows.push_back(
        {"KITTI t_err [%]", Sig(100.0 * traj.kitti_overall.t_err), "-", "-", "-", segments});
    trajectory_table.rows.push_back({"KITTI r_err [deg/m]",
                                     Sig(kDegPerRad * traj.kitti_overall.r_err_rad_per_m), "-", "-", "-",
                                     segments});
  }
  trajectory_table.rows.push_back(StatsRow("ATE [m]", traj.ate));
  trajectory_table.rows.push_back(StatsRow("RPE trans [m]", traj.rpe_trans));
  trajectory_table.rows.push_back(StatsRow("RPE rot [deg]", traj.rpe_rot, kDegPerRad));
  trajectory_table.rows.push_back(StatsRow("E_trans [m per m of path]", traj.e_trans));
  trajectory_table.rows.push_back(StatsRow("E_rot [deg per m of path]", traj.e_rot, kDegPerRad));
  report.tables.push_back(trajectory_table);
  ReportTable meaning{"What each trajectory metric measures", {{"metric", "meaning"}}};
  meaning.rows = {
      {"KITTI t_err, r_err",
       "drift over sub-trajectories of 1..8 m: translation error in % of the length, rotation in deg/m"},
      {"ATE", "position error of every frame after aligning the whole trajectory (global consistency)"},
      {"RPE", "error of the motion between consecutive frames (local drift), in the camera frame"},
      {"E_trans, E_rot", "per-step motion error divided by the true step length; steps under " +
                             Sig(options.trajectory.min_step_m) + " m skipped (" +
                             std::to_string(traj.e_skipped_steps) + " here)"}};
  report.tables.push_back(meaning);

  ReportTable summary{"Summary", {{"quantity", "value"}}};
  summary.rows.push_back(
      {"frames tracked", std::to_string(traj.matched) + " / " + std::to_string(gt.poses.size())});
  summary.rows.push_back({"tracked fraction", Sig(tracked_fraction)});
  if (!map.empty()) summary.rows.push_back({"map points", std::to_string(map.size())});
  if (!m["view"].is_null()) {
    summary.rows.push_back({"points never seen", std::to_string(view.never_seen)});
    summary.rows.push_back({"points without GT hit", std::to_string(view.no_hit)});
    summary.rows.push_back({"correspondences", std::to_string(view.correspondences)});
  }
  report.tables.push_back(summary);

  if (!m["ame_nn"].is_null()) {
    ReportTable map_table{"Map (nearest neighbour, vs " + gt_cloud_source + ")", {StatsHeader()}};
    map_table.rows.push_back(StatsRow("AME_nn [m]", map_result.ame_nn));
    if (map_result.floor_removed)
      map_table.rows.push_back(
          StatsRow("AME_nn no floor [m] (" + std::string(FloorRuleName(map_result.floor_rule)) + ")",
                   map_result.ame_nn_no_floor));
    report.tables.push_back(map_table);
  }
  if (!m["view"].is_null()) {
    ReportTable view_table{"Map (view-based, vs " + m["view"]["gt_surface"].get<std::string>() + ")",
                           {{"pick", "AME [m]", "RME [m]", "RME literal [m]", "n"}}};
    const std::pair<const char*, const ViewMetricValues*> picks[] = {
        {"first", &view.first}, {"last", &view.last}, {"closest", &view.closest}, {"all", &view.all}};
    for (const auto& [name, v] : picks)
      view_table.rows.push_back({name, Sig(v->ame), Sig(v->rme), Sig(v->rme_literal), std::to_string(v->n)});
    if (std::isfinite(view_mesh_ame))
      view_table.rows.push_back({"all, seen by the GT mesh (diagnostic)", Sig(view_mesh_ame), "-", "-",
                                 std::to_string(m["view_mesh"]["n"].get<size_t>())});
    report.tables.push_back(view_table);
  }
  if (maomaps) {
    ReportTable table{"Map (MAOMaps-compatible: OctoMap 5 cm voxels, plain means)",
                      {{"pick", "abs mean [m]", "rel mean [m]", "pairs"}}};
    for (const auto& [name, v] : {std::pair<const char*, const MaoMapsValues*>{"first", &maomaps->first},
                                  {"last", &maomaps->last},
                                  {"nearest", &maomaps->nearest},
                                  {"all", &maomaps->all}})
      table.rows.push_back({name, Sig(v->abs_mean), Sig(v->rel_mean), std::to_string(v->pairs)});
    report.tables.push_back(table);
  }
  if (have_depth) {
    ReportTable depth_table{
        "Depth (" + std::to_string(depth.images) + " images)",
        {{"pixels", "AbsRel", "SqRel", "RMSE", "RMSE_log", "d<1.25", "d<1.25^2", "d<1.25^3", "n"}}};
    for (const auto& [name, e] :
         {std::pair<const char*, const DepthErrors*>{"all", &depth.all}, {"edges", &depth.edges}}) {
      depth_table.rows.push_back({name, Sig(e->abs_rel), Sig(e->sq_rel), Sig(e->rmse), Sig(e->rmse_log),
                                  Sig(e->delta1), Sig(e->delta2), Sig(e->delta3), std::to_string(e->n)});
    }
    report.tables.push_back(depth_table);
  }

  for (size_t i = 0; i < T_world_camera_true.size(); ++i) {
    report.gt_xy.push_back(T_world_camera_true[i].translation().head<2>());
    report.est_xy.push_back(T_world_camera_est[i].translation().head<2>());
    report.ate_t_s.push_back(NsToSeconds(t_ns[i] - t_ns.front()));
  }
  report.ate_m = ate;
  Rng rng = Rng(options.seed).Fork(kReportStream);
  for (const size_t i : Subsample(gt_cloud.size(), options.report_points, &rng))
    report.gt_cloud_xy.push_back(gt_cloud[i].head<2>());
  for (const size_t i : Subsample(map.size(), options.report_points, &rng)) {
    report.map_xy.push_back(map[i].head<2>());
    if (!view.point_ame_all.empty()) report.map_error_m.push_back(view.point_ame_all[i]);
  }
  for (const StampedPose& pose : est.poses)
    result.trajectory_aligned.push_back({pose.t_ns, S_gt_est.Apply(pose.T_world_camera)});
  result.S_gt_est = S_gt_est;
  result.map_aligned = std::move(map);
  result.metrics = std::move(m);
  return result;
}

void WriteRunReport(const std::string& report_dir, const RunEvalResult& result) {
  const fs::path dir(report_dir);
  // What was scored, in the GT world, for CloudCompare, Open3D or evo.
  WriteTumTrajectory((dir / "trajectory_aligned.txt").string(), result.trajectory_aligned,
                     "the estimate under the evaluation's alignment, in the GT world");
  PlyData map;
  map.positions = result.map_aligned;
  if (!map.positions.empty()) WritePly((dir / "map_aligned.ply").string(), map);
  WriteFileAtomic((dir / "metrics.json").string(), MetricsJsonText(result.metrics));
  WriteFileAtomic((dir / "report.html").string(), RenderReportHtml(result.report));
}

}  // namespace simslam
