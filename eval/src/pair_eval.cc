// Pair scoring: every sequence of a MAOMaps-like pair against its run, the
// SLAM's inter-session transform against the true one, and the merged map
// and grid against gt_cloud_merged.ply and gt_grid_merged (see run_eval.h).
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/grid.h"
#include "simslam/eval/cloud_io.h"
#include "simslam/eval/report_json.h"
#include "simslam/eval/run_eval.h"
#include "simslam/eval/statistics.h"
#include "simslam/eval/trajectory_io.h"

namespace simslam {
namespace fs = std::filesystem;

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
// An accepted merge this far off is a wrong merge (issue 15's rule).
constexpr double kWrongMergeM = 0.5;

bool IsFile(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

std::optional<SE3d> PoseFromJson(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 7) return std::nullopt;
  double v[7];
  for (size_t i = 0; i < 7; ++i) {
    if (!j[i].is_number()) return std::nullopt;
    v[i] = j[i].get<double>();
  }
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (!(q.norm() > 0.5)) return std::nullopt;
  return SE3d(q, Eigen::Vector3d(v[0], v[1], v[2]));
}

// ATE of a merged trajectory (in the first session's frame) under the first
// session's alignment: how well the merge put it into the shared world.
nlohmann::json MergedAte(const fs::path& gt_path, const fs::path& est_path, const Sim3d& S_gt_first,
                         const RunEvalOptions& options) {
  if (!IsFile(est_path) || !IsFile(gt_path)) return nullptr;
  const TrajectoryFile gt = ReadTrajectory(gt_path.string());
  const TrajectoryFile est = ReadTrajectory(est_path.string());
  const Association a = AssociateByTime(gt.poses, est.poses, options.trajectory.association);
  std::vector<SE3d> truth, estimate;
  for (const auto& [g, e] : a.pairs) {
    truth.push_back(gt.poses[g].T_world_camera);
    estimate.push_back(S_gt_first.Apply(est.poses[e].T_world_camera));
  }
  return ErrorStatisticsToJson(ComputeErrorStatistics(AteErrors(truth, estimate)));
}

// The merged grid against the GT grid, cell by cell: each known GT cell's
// centre moved into the estimate's frame (yaw and x, y of the first
// session's alignment; both worlds are z-up). IoU of occupied and of free
// cells, and the GT's known cells the estimate knows.
nlohmann::json GridScore(const OccupancyGrid& gt, const OccupancyGrid& est, const Sim3d& S_gt_first) {
  const Eigen::Matrix3d R = S_gt_first.se3().rotation();
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const Eigen::Rotation2Dd R_est_gt(-yaw);
  const Eigen::Vector2d t = S_gt_first.se3().translation().head<2>();
  size_t occ_and = 0, occ_or = 0, free_and = 0, free_or = 0, known = 0, known_both = 0;
  for (int y = 0; y < gt.height; ++y) {
    for (int x = 0; x < gt.width; ++x) {
      const int8_t g = gt.at(x, y);
      const Eigen::Vector2d p_gt = gt.origin.head<2>() + Eigen::Vector2d(x + 0.5, y + 0.5) * gt.resolution;
      int ex, ey;
      int8_t e = OccupancyGrid::kUnknown;
      if (est.WorldToCell(R_est_gt * ((p_gt - t) / S_gt_first.scale()), &ex, &ey)) e = est.at(ex, ey);
      const bool go = g == OccupancyGrid::kOccupied, eo = e == OccupancyGrid::kOccupied;
      const bool gf = g == OccupancyGrid::kFree, ef = e == OccupancyGrid::kFree;
      occ_and += go && eo;
      occ_or += go || eo;
      free_and += gf && ef;
      free_or += gf || ef;
      known += g != OccupancyGrid::kUnknown;
      known_both += g != OccupancyGrid::kUnknown && e != OccupancyGrid::kUnknown;
    }
  }
  auto ratio = [](size_t a, size_t b) {
    return b ? nlohmann::json(static_cast<double>(a) / b) : nlohmann::json();
  };
  return {{"gt", "gt_grid_merged.yaml"},
          {"occupied_iou", ratio(occ_and, occ_or)},
          {"free_iou", ratio(free_and, free_or)},
          {"coverage", ratio(known_both, known)}};
}

}  // namespace

PairEvalResult EvaluatePair(const std::string& pair_dir, const std::string& run_dir,
                            const RunEvalOptions& options) {
  PairEvalResult result;
  RequireCompleteRun(run_dir);
  result.sequences = FindSequenceFolders(pair_dir);
  nlohmann::json sequences = nlohmann::json::object();
  std::vector<std::string> notes;
  std::vector<Eigen::Vector3f> union_map;
  for (const std::string& relative : result.sequences) {
    const fs::path run = fs::path(run_dir) / relative;
    std::error_code ec;
    if (!fs::is_directory(run, ec)) {
      throw InputError(run.string() + ": no run for the pair's sequence '" + relative +
                       "' (run `simslam slam " + pair_dir + " --out " + run_dir + "` first)");
    }
    RunEvalResult r = EvaluateRun((fs::path(pair_dir) / relative).string(), run.string(), options);
    const nlohmann::json& m = r.metrics;
    sequences[relative] = {
        {"ate", m["ate"]},
        {"tracked_fraction", m["tracked_fraction"]},
        {"ame_nn", m["ame_nn"]},
        {"ame_nn_no_floor", m["ame_nn_no_floor"]},
        {"ame_view_all", m["ame_view"].is_null() ? nlohmann::json() : m["ame_view"]["all"]}};
    union_map.insert(union_map.end(), r.map_aligned.begin(), r.map_aligned.end());
    result.runs.push_back(std::move(r));
  }

  // The SLAM's merge (RUN/run.json of `simslam slam PAIR`), when it made one.
  const fs::path run_root(run_dir), pair_root(pair_dir);
  nlohmann::json inter = nullptr;
  bool merged = false;
  const RunEvalResult* first = nullptr;
  const RunEvalResult* second = nullptr;
  for (size_t i = 0; i < result.sequences.size(); ++i) {
    if (result.sequences[i] == "first") first = &result.runs[i];
    if (result.sequences[i] == "second") second = &result.runs[i];
  }
  nlohmann::json run_json = nullptr;
  if (IsFile(run_root / "run.json"))
    run_json = nlohmann::json::parse(ReadFileBytes((run_root / "run.json").string()), nullptr, false);
  if (run_json.is_object() && run_json.value("schema", "") == "simslam.slam_pair/1" &&
      run_json.contains("inter_session") && run_json["inter_session"].is_object()) {
    const nlohmann::json& is = run_json["inter_session"];
    merged = is.value("merged", false);
    inter = {{"merged", merged}, {"reason", is.contains("reason") ? is["reason"] : nlohmann::json()}};
    const std::optional<SE3d> T_est = merged ? PoseFromJson(is["T_first_second"]) : std::nullopt;
    if (merged && !T_est) {
      throw InputError(run_dir +
                       "/run.json: inter_session.T_first_second: expected [tx, ty, tz, qx, qy, qz, qw]");
    } else if (T_est && first && second && first->metrics["matched"].get<size_t>() > 0 &&
               second->metrics["matched"].get<size_t>() > 0) {
      // The truth: both sessions' GT share the scene's world, so the
      // sessions' own alignments into it give their true relative pose.
      const SE3d T_true = first->S_gt_est.se3().Inverse() * second->S_gt_est.se3();
      const SE3d E = T_true.Inverse() * *T_est;
      const double t_err = E.translation().norm();
      inter["translation_error_m"] = t_err;
      inter["rotation_error_deg"] =
          E.quaternion().angularDistance(Eigen::Quaterniond::Identity()) * kDegPerRad;
      inter["wrong_merge"] = t_err > kWrongMergeM;
      inter["T_first_second_true"] = {T_true.translation().x(), T_true.translation().y(),
                                      T_true.translation().z(), T_true.quaternion().x(),
                                      T_true.quaternion().y(),  T_true.quaternion().z(),
                                      T_true.quaternion().w()};
      inter["truth"] = "the sessions' SE3 alignments to the pair's GT (one world): S_gt_first^-1 S_gt_second";
      inter["ate_first_merged"] =
          MergedAte(pair_root / "first" / "groundtruth.txt", run_root / "merged" / "trajectory_first.txt",
                    first->S_gt_est, options);
      inter["ate_second_merged"] =
          MergedAte(pair_root / "second" / "groundtruth.txt", run_root / "merged" / "trajectory_second.txt",
                    first->S_gt_est, options);
    } else if (T_est) {
      notes.push_back("a session tracked no frame: the inter-session transform cannot be scored");
    }
  } else {
    notes.push_back(run_dir +
                    ": no pair run.json (a run of each sequence alone): no inter-session transform");
  }

  nlohmann::json merged_map = nullptr;
  nlohmann::json merged_grid = nullptr;
  const fs::path gt_merged = pair_root / "gt_cloud_merged.ply";
  const bool have_merged_map = merged && first && IsFile(run_root / "merged" / "map.ply");
  if (!IsFile(gt_merged)) {
    notes.push_back(pair_dir + ": no gt_cloud_merged.ply: no merged-map score");
  } else if (have_merged_map || !union_map.empty()) {
    std::vector<Eigen::Vector3f> map;
    std::string source;
    if (have_merged_map) {
      map = ReadPointCloud((run_root / "merged" / "map.ply").string());
      for (Eigen::Vector3f& p : map) p = (first->S_gt_est * p.cast<double>()).cast<float>();
      source = "merged/map.ply (the SLAM's merge) under the first session's alignment";
    } else {
      map = std::move(union_map);
      source = "union of the sessions' maps, each under its own alignment (the sessions did not merge)";
    }
    const MapEvalResult m = EvaluateMap(ReadPointCloud(gt_merged.string()), map, options.map);
    merged_map = {
        {"gt", "gt_cloud_merged.ply"},
        {"source", source},
        {"ame_nn", ErrorStatisticsToJson(m.ame_nn)},
        {"ame_nn_no_floor", m.floor_removed ? ErrorStatisticsToJson(m.ame_nn_no_floor) : nlohmann::json()},
        {"points", m.est_points}};
  } else {
    notes.push_back(run_dir + ": no session has a map.ply: no merged-map score");
  }
  if (have_merged_map && IsFile(run_root / "merged" / "grid.yaml") &&
      IsFile(pair_root / "gt_grid_merged.yaml")) {
    merged_grid = GridScore(ReadMapServerGrid((pair_root / "gt_grid_merged.yaml").string()),
                            ReadMapServerGrid((run_root / "merged" / "grid.yaml").string()), first->S_gt_est);
  }
  result.metrics = {{"schema", kEvalJsonSchema},
                    {"kind", "pair"},
                    {"pair", pair_dir},
                    {"run", run_dir},
                    {"sequences", sequences},
                    {"merged_map", merged_map},
                    {"merged_grid", merged_grid},
                    {"inter_session_transform", inter},
                    {"notes", notes}};
  return result;
}

void WritePairReport(const std::string& report_dir, const PairEvalResult& result) {
  for (size_t i = 0; i < result.runs.size(); ++i)
    WriteRunReport((fs::path(report_dir) / result.sequences[i]).string(), result.runs[i]);
  WriteFileAtomic((fs::path(report_dir) / "metrics.json").string(), MetricsJsonText(result.metrics));
}

}  // namespace simslam
