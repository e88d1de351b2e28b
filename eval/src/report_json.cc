// JSON documents of the evaluation results (see report_json.h).
#include "simslam/eval/report_json.h"

#include <numbers>

namespace simslam {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

nlohmann::json DepthErrorsToJson(const DepthErrors& e) {
  return {{"n", e.n},           {"abs_rel", e.abs_rel},   {"sq_rel", e.sq_rel},
          {"rmse", e.rmse},     {"rmse_log", e.rmse_log}, {"delta1", e.delta1},
          {"delta2", e.delta2}, {"delta3", e.delta3}};
}

nlohmann::json ViewValuesToJson(const ViewMetricValues& v) {
  return {{"n", v.n}, {"ame", v.ame}, {"rme", v.rme}, {"rme_literal", v.rme_literal}};
}

}  // namespace

nlohmann::json TrajectoryResultToJson(const TrajectoryEvalResult& result,
                                      const TrajectoryEvalOptions& options) {
  const Sim3d& S = result.alignment.S_gt_est;
  const Eigen::Matrix3d R = S.se3().rotation();
  const Eigen::Vector3d& t = S.se3().translation();
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({R(r, 0), R(r, 1), R(r, 2)});
  nlohmann::json lengths = nlohmann::json::array();
  for (const KittiSegmentError& k : result.kitti) {
    lengths.push_back({{"length_m", k.length_m},
                       {"n", k.n},
                       {"t_err_percent", 100.0 * k.t_err},
                       {"r_err_deg_per_m", kDegPerRad * k.r_err_rad_per_m}});
  }
  return {
      {"schema", kEvalJsonSchema},
      {"kind", "traj"},
      {"gt_poses", result.gt_count},
      {"est_poses", result.est_count},
      {"matched", result.matched},
      {"association",
       {{"by_index", options.associate_by_index},
        {"max_diff_s", options.association.max_diff_s},
        {"offset_s", options.association.offset_s}}},
      {"alignment",
       {{"type", AlignmentTypeName(result.alignment.type)},
        {"scale", S.scale()},
        {"R", rows},
        {"t", {t.x(), t.y(), t.z()}}}},
      {"ate", ErrorStatisticsToJson(result.ate)},
      {"rpe_delta", {{"value", options.rpe_delta}, {"unit", DeltaUnitName(options.rpe_delta_unit)}}},
      {"rpe_trans", ErrorStatisticsToJson(result.rpe_trans)},
      {"rpe_rot_deg", ErrorStatisticsToJson(result.rpe_rot, kDegPerRad)},
      {"e_trans", ErrorStatisticsToJson(result.e_trans)},
      {"e_rot_deg_per_m", ErrorStatisticsToJson(result.e_rot, kDegPerRad)},
      {"e_skipped_steps", result.e_skipped_steps},
      {"kitti",
       {{"step_frames", options.kitti_step_frames},
        {"n", result.kitti_overall.n},
        {"t_err_percent", 100.0 * result.kitti_overall.t_err},
        {"r_err_deg_per_m", kDegPerRad * result.kitti_overall.r_err_rad_per_m},
        {"lengths", lengths}}},
  };
}

nlohmann::json MapResultToJson(const MapEvalResult& result, const MapEvalOptions& options) {
  nlohmann::json floor = {{"removed", result.floor_removed},
                          {"rule", FloorRuleName(result.floor_rule)},
                          {"band_m", options.floor.band_m},
                          {"warnings", result.warnings}};
  if (result.floor_rule != FloorRule::kNone) {
    floor["normal"] = {result.floor.normal.x(), result.floor.normal.y(), result.floor.normal.z()};
    floor["z"] = -result.floor.offset / result.floor.normal.z();  // the plane's height at x = y = 0
    floor["gt_points_removed"] = result.gt_points - result.gt_points_no_floor;
    floor["est_points_removed"] = result.est_points - result.est_points_no_floor;
    floor["gt_points_kept"] = result.gt_points_no_floor;
    floor["est_points_kept"] = result.est_points_no_floor;
  }
  if (!result.note.empty()) floor["note"] = result.note;
  return {{"schema", kEvalJsonSchema},
          {"kind", "map"},
          {"gt_points", result.gt_points},
          {"est_points", result.est_points},
          {"ame_nn", ErrorStatisticsToJson(result.ame_nn)},
          {"ame_nn_no_floor",
           result.floor_removed ? ErrorStatisticsToJson(result.ame_nn_no_floor) : nlohmann::json()},
          {"floor", floor}};
}

nlohmann::json DepthResultToJson(const DepthEvalResult& result, const DepthEvalOptions& options) {
  return {{"schema", kEvalJsonSchema},
          {"kind", "depth"},
          {"images", result.images},
          {"unmatched_gt", result.unmatched_gt.size()},
          {"est_missing", result.est_missing},
          {"max_depth_m", options.max_depth_m},
          {"edge", {{"relative_jump", options.edge_relative_jump}, {"radius_px", options.edge_radius_px}}},
          {"all", DepthErrorsToJson(result.all)},
          {"edges", DepthErrorsToJson(result.edges)}};
}

nlohmann::json ViewResultToJson(const ViewMetricResult& result, const ViewMetricOptions& options) {
  return {{"schema", kEvalJsonSchema},
          {"kind", "view"},
          {"points", result.points},
          {"frames", result.frames},
          {"never_seen", result.never_seen},
          {"no_hit", result.no_hit},
          {"correspondences", result.correspondences},
          {"ray_misses", result.ray_misses},
          {"max_range_m", options.max_range_m},
          {"hidden", result.hidden},
          {"visibility", VisibilityName(options.visibility)},
          {"map_spacing_m", result.map_spacing_m},
          {"map_spacing_measured", result.map_spacing_measured},
          {"rme_form", "estimated_orientation"},
          {"first", ViewValuesToJson(result.first)},
          {"last", ViewValuesToJson(result.last)},
          {"closest", ViewValuesToJson(result.closest)},
          {"all", ViewValuesToJson(result.all)}};
}

nlohmann::json MaoMapsResultToJson(const MaoMapsResult& result, const MaoMapsOptions& options) {
  const auto values = [](const MaoMapsValues& v) {
    return nlohmann::json{{"pairs", v.pairs}, {"abs_mean", v.abs_mean}, {"rel_mean", v.rel_mean}};
  };
  return {{"schema", kEvalJsonSchema},
          {"kind", "view_maomaps"},
          {"resolution_m", options.resolution_m},
          {"visibility_tolerance_m", options.visibility_tolerance_m},
          {"gt_voxels", result.gt_voxels},
          {"est_voxels", result.est_voxels},
          {"not_visible", result.not_visible},
          {"no_correspondence", result.no_correspondence},
          {"first", values(result.first)},
          {"last", values(result.last)},
          {"nearest", values(result.nearest)},
          {"all", values(result.all)}};
}

}  // namespace simslam
