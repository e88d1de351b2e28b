// Association, alignment and the trajectory metrics (see trajectory.h).
#include "simslam/eval/trajectory.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

#include "simslam/core/error.h"

namespace simslam {
namespace {

// Mean squared distance to the centroid below which positions count as all
// equal (a (1 um)^2 spread): no rotation can be fitted to a point.
constexpr double kMinSpreadSq = 1e-12;
// Second over first singular value of the cross-covariance below which the
// positions count as collinear: exact lines give ~1e-16, while 1 mm of
// sideways motion over 10 m still gives ~1e-7 and aligns.
constexpr double kCollinearRatio = 1e-9;

int64_t SecondsToNsRounded(double seconds) { return static_cast<int64_t>(std::llround(seconds * 1e9)); }

std::vector<size_t> ArgsortByTime(const std::vector<StampedPose>& poses) {
  std::vector<size_t> order(poses.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return poses[a].t_ns < poses[b].t_ns; });
  return order;
}

void RequireMatched(size_t matched, const AssociationOptions& options, const std::string& detail) {
  if (matched < options.min_matched) {
    throw InputError("only " + std::to_string(matched) + " poses matched (need " +
                     std::to_string(options.min_matched) + "): " + detail);
  }
}

}  // namespace

bool AssociationOptions::IsValid(std::string* why) const {
  if (!(max_diff_s > 0.0) || !std::isfinite(max_diff_s)) {
    *why = "max_diff must be a positive number of seconds";
    return false;
  }
  if (!std::isfinite(offset_s)) {
    *why = "offset must be finite";
    return false;
  }
  if (min_matched < 1) {
    *why = "min_matched must be >= 1";
    return false;
  }
  return true;
}

Association AssociateByTime(const std::vector<StampedPose>& gt, const std::vector<StampedPose>& est,
                            const AssociationOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("association: " + why);
  const std::vector<size_t> gt_order = ArgsortByTime(gt);
  const std::vector<size_t> est_order = ArgsortByTime(est);
  std::vector<int64_t> est_shifted(est.size());
  const int64_t offset_ns = SecondsToNsRounded(options.offset_s);
  for (size_t k = 0; k < est.size(); ++k) est_shifted[k] = est[est_order[k]].t_ns + offset_ns;
  const int64_t max_diff_ns = SecondsToNsRounded(options.max_diff_s);

  // Candidates as (difference, gt rank, est rank): sorting the tuples breaks
  // ties by gt then est time, as associate.py's sort of (diff, a, b) does.
  std::vector<std::tuple<int64_t, size_t, size_t>> candidates;
  for (size_t g = 0; g < gt.size(); ++g) {
    const int64_t t = gt[gt_order[g]].t_ns;
    auto it = std::upper_bound(est_shifted.begin(), est_shifted.end(), t - max_diff_ns);
    for (; it != est_shifted.end() && *it < t + max_diff_ns; ++it) {
      candidates.emplace_back(std::abs(t - *it), g, static_cast<size_t>(it - est_shifted.begin()));
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<char> gt_used(gt.size(), 0);
  std::vector<char> est_used(est.size(), 0);
  std::vector<std::pair<size_t, size_t>> ranks;
  for (const auto& [diff, g, e] : candidates) {
    if (gt_used[g] || est_used[e]) continue;
    gt_used[g] = est_used[e] = 1;
    ranks.emplace_back(g, e);
  }
  std::sort(ranks.begin(), ranks.end());
  Association association;
  association.pairs.reserve(ranks.size());
  for (const auto& [g, e] : ranks) association.pairs.emplace_back(gt_order[g], est_order[e]);
  RequireMatched(association.pairs.size(), options,
                 "no stamps within " + std::to_string(options.max_diff_s) +
                     " s; check the time units and --offset, or raise --max-diff");
  return association;
}

Association AssociateByIndex(size_t gt_count, size_t est_count, const AssociationOptions& options) {
  if (gt_count != est_count) {
    throw InputError("trajectories without timestamps need equal lengths (gt " + std::to_string(gt_count) +
                     ", est " + std::to_string(est_count) + " poses); give a times file");
  }
  RequireMatched(gt_count, options, "trajectories too short");
  Association association;
  association.pairs.reserve(gt_count);
  for (size_t i = 0; i < gt_count; ++i) association.pairs.emplace_back(i, i);
  return association;
}

const char* AlignmentTypeName(AlignmentType type) {
  switch (type) {
    case AlignmentType::kNone:
      return "none";
    case AlignmentType::kOrigin:
      return "origin";
    case AlignmentType::kSE3:
      return "se3";
    case AlignmentType::kSim3:
      return "sim3";
  }
  return "?";
}

std::optional<AlignmentType> ParseAlignmentType(const std::string& name) {
  for (const AlignmentType t :
       {AlignmentType::kNone, AlignmentType::kOrigin, AlignmentType::kSE3, AlignmentType::kSim3}) {
    if (name == AlignmentTypeName(t)) return t;
  }
  return std::nullopt;
}

Alignment AlignTrajectories(const std::vector<SE3d>& T_gtworld_camera,
                            const std::vector<SE3d>& T_estworld_camera, AlignmentType type) {
  SIMSLAM_CHECK(T_gtworld_camera.size() == T_estworld_camera.size());
  Alignment alignment;
  alignment.type = type;
  if (type == AlignmentType::kNone) return alignment;
  if (T_gtworld_camera.empty()) throw InputError("alignment: no matched poses");
  if (type == AlignmentType::kOrigin) {
    alignment.S_gt_est = Sim3d(1.0, T_gtworld_camera.front() * T_estworld_camera.front().Inverse());
    return alignment;
  }

  // Umeyama (1991): the least-squares similarity y ~ s R x + t with
  // x = estimate positions, y = ground-truth positions.
  const size_t n = T_gtworld_camera.size();
  Eigen::Vector3d mu_x = Eigen::Vector3d::Zero();
  Eigen::Vector3d mu_y = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    mu_x += T_estworld_camera[i].translation();
    mu_y += T_gtworld_camera[i].translation();
  }
  mu_x /= static_cast<double>(n);
  mu_y /= static_cast<double>(n);
  double var_x = 0.0;
  double var_y = 0.0;
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = T_estworld_camera[i].translation() - mu_x;
    const Eigen::Vector3d y = T_gtworld_camera[i].translation() - mu_y;
    var_x += x.squaredNorm();
    var_y += y.squaredNorm();
    sigma += y * x.transpose();
  }
  var_x /= static_cast<double>(n);
  var_y /= static_cast<double>(n);
  sigma /= static_cast<double>(n);
  const char* name = AlignmentTypeName(type);
  if (var_x < kMinSpreadSq || var_y < kMinSpreadSq) {
    throw InputError(std::string("alignment ") + name + ": all " +
                     (var_x < kMinSpreadSq ? "estimated" : "ground-truth") +
                     " positions are equal (static camera); use --align origin or --align none");
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  if (d(1) <= kCollinearRatio * d(0)) {
    throw InputError(
        std::string("alignment ") + name +
        ": positions are collinear, the rotation about the line is undetermined; use --align origin");
  }
  // The reflection case: the best orthogonal matrix may have det -1; flipping
  // the smallest singular direction gives the best proper rotation.
  Eigen::Vector3d s(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2) = -1.0;
  const Eigen::Matrix3d R = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  const double scale = type == AlignmentType::kSim3 ? d.dot(s) / var_x : 1.0;
  const Eigen::Vector3d t = mu_y - scale * R * mu_x;
  alignment.S_gt_est = Sim3d(scale, SE3d(R, t));
  return alignment;
}

std::optional<DeltaUnit> ParseDeltaUnit(const std::string& name) {
  if (name == "f") return DeltaUnit::kFrames;
  if (name == "s") return DeltaUnit::kSeconds;
  if (name == "m") return DeltaUnit::kMetres;
  return std::nullopt;
}

const char* DeltaUnitName(DeltaUnit unit) {
  switch (unit) {
    case DeltaUnit::kFrames:
      return "f";
    case DeltaUnit::kSeconds:
      return "s";
    case DeltaUnit::kMetres:
      return "m";
  }
  return "?";
}

std::vector<std::pair<size_t, size_t>> RpePairs(const std::vector<SE3d>& T_world_camera_gt,
                                                const std::vector<int64_t>& t_ns, double delta,
                                                DeltaUnit unit) {
  const size_t n = T_world_camera_gt.size();
  std::vector<std::pair<size_t, size_t>> pairs;
  if (unit == DeltaUnit::kFrames) {
    const size_t step = static_cast<size_t>(std::llround(delta));
    for (size_t i = 0; i + step < n; ++i) pairs.emplace_back(i, i + step);
    return pairs;
  }
  if (unit == DeltaUnit::kSeconds) {
    SIMSLAM_CHECK(t_ns.size() == n);
    const int64_t delta_ns = SecondsToNsRounded(delta);
    for (size_t i = 0; i < n; ++i) {
      const auto it =
          std::lower_bound(t_ns.begin() + static_cast<std::ptrdiff_t>(i), t_ns.end(), t_ns[i] + delta_ns);
      if (it == t_ns.end()) break;
      pairs.emplace_back(i, static_cast<size_t>(it - t_ns.begin()));
    }
    return pairs;
  }
  std::vector<double> path(n, 0.0);
  for (size_t i = 1; i < n; ++i) {
    path[i] =
        path[i - 1] + (T_world_camera_gt[i].translation() - T_world_camera_gt[i - 1].translation()).norm();
  }
  for (size_t i = 0; i < n; ++i) {
    const auto it = std::lower_bound(path.begin() + static_cast<std::ptrdiff_t>(i), path.end(), delta,
                                     [&](double p, double d) { return p - path[i] < d; });
    if (it == path.end()) break;
    pairs.emplace_back(i, static_cast<size_t>(it - path.begin()));
  }
  return pairs;
}

bool TrajectoryEvalOptions::IsValid(std::string* why) const {
  if (!association.IsValid(why)) return false;
  if (!(rpe_delta > 0.0) || !std::isfinite(rpe_delta)) {
    *why = "the RPE delta must be > 0";
    return false;
  }
  if (rpe_delta_unit == DeltaUnit::kFrames && rpe_delta != std::round(rpe_delta)) {
    *why = "an RPE delta in frames must be a whole number";
    return false;
  }
  for (const double length : kitti_lengths_m) {
    if (!(length > 0.0) || !std::isfinite(length)) {
      *why = "KITTI segment lengths must be > 0";
      return false;
    }
  }
  if (kitti_step_frames < 1) {
    *why = "the KITTI step must be >= 1 frame";
    return false;
  }
  if (!(min_step_m >= 0.0)) {
    *why = "min_step_m must be >= 0";
    return false;
  }
  return true;
}

std::vector<double> AteErrors(const std::vector<SE3d>& T_world_camera_gt,
                              const std::vector<SE3d>& T_world_camera_est) {
  SIMSLAM_CHECK(T_world_camera_gt.size() == T_world_camera_est.size());
  std::vector<double> errors(T_world_camera_gt.size());
  for (size_t i = 0; i < errors.size(); ++i) {
    errors[i] = (T_world_camera_gt[i].translation() - T_world_camera_est[i].translation()).norm();
  }
  return errors;
}

void RpeErrors(const std::vector<SE3d>& T_world_camera_gt, const std::vector<SE3d>& T_world_camera_est,
               const std::vector<std::pair<size_t, size_t>>& pairs, std::vector<double>* trans,
               std::vector<double>* rot) {
  trans->resize(pairs.size());
  rot->resize(pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    const auto [i, j] = pairs[k];
    const SE3d T_i_j_gt = T_world_camera_gt[i].Inverse() * T_world_camera_gt[j];
    const SE3d T_i_j_est = T_world_camera_est[i].Inverse() * T_world_camera_est[j];
    // ||Δp - Δp̂|| equals the translation norm of TUM's E = Δ̂^-1 Δ: rotating a
    // difference does not change its length.
    (*trans)[k] = (T_i_j_gt.translation() - T_i_j_est.translation()).norm();
    (*rot)[k] = RotationAngle(T_i_j_est.rotation().transpose() * T_i_j_gt.rotation());
  }
}

namespace {

// evaluate_rpe.py's fixed-delta pairs: j is the index whose stamp (frames:
// index; metres: GT path length) is nearest i's plus the step, and a pair
// whose j is the last frame is dropped, as the script drops it.
std::vector<std::pair<size_t, size_t>> TumRpePairs(const std::vector<SE3d>& T_world_camera_gt,
                                                   const std::vector<int64_t>& t_ns, double delta,
                                                   DeltaUnit unit) {
  const size_t n = T_world_camera_gt.size();
  std::vector<double> key(n);
  for (size_t i = 0; i < n; ++i) {
    if (unit == DeltaUnit::kFrames) key[i] = static_cast<double>(i);
    if (unit == DeltaUnit::kSeconds) key[i] = NsToSeconds(t_ns[i] - t_ns.front());
    if (unit == DeltaUnit::kMetres)
      key[i] = i == 0
                   ? 0.0
                   : key[i - 1] +
                         (T_world_camera_gt[i].translation() - T_world_camera_gt[i - 1].translation()).norm();
  }
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t i = 0; i < n; ++i) {
    const double target = key[i] + delta;
    // The script's find_closest_index: the nearer of the neighbours of the
    // insertion point, the earlier on a tie.
    size_t j = static_cast<size_t>(std::lower_bound(key.begin(), key.end(), target) - key.begin());
    if (j == n) {
      j = n - 1;
    } else if (j > 0 && target - key[j - 1] <= key[j] - target) {
      --j;
    }
    if (j != n - 1) pairs.emplace_back(i, j);
  }
  return pairs;
}

}  // namespace

size_t StepErrors(const std::vector<SE3d>& T_world_camera_gt, const std::vector<SE3d>& T_world_camera_est,
                  double min_step_m, std::vector<double>* e_trans, std::vector<double>* e_rot) {
  SIMSLAM_CHECK(T_world_camera_gt.size() == T_world_camera_est.size());
  e_trans->clear();
  e_rot->clear();
  size_t skipped = 0;
  for (size_t t = 1; t < T_world_camera_gt.size(); ++t) {
    const Eigen::Vector3d step_gt =
        T_world_camera_gt[t].translation() - T_world_camera_gt[t - 1].translation();
    const double length = step_gt.norm();
    if (length < min_step_m || length == 0.0) {
      ++skipped;
      continue;
    }
    const Eigen::Vector3d a = T_world_camera_gt[t - 1].rotation() * step_gt;
    const Eigen::Vector3d b = T_world_camera_est[t - 1].rotation() *
                              (T_world_camera_est[t].translation() - T_world_camera_est[t - 1].translation());
    e_trans->push_back((a - b).norm() / length);
    e_rot->push_back(std::atan2(a.cross(b).norm(), a.dot(b)) / length);
  }
  return skipped;
}

std::vector<KittiSegmentError> KittiErrors(const std::vector<SE3d>& T_world_camera_gt,
                                           const std::vector<SE3d>& T_world_camera_est,
                                           const std::vector<double>& lengths_m, size_t step_frames,
                                           KittiSegmentError* overall) {
  SIMSLAM_CHECK(T_world_camera_gt.size() == T_world_camera_est.size());
  SIMSLAM_CHECK(step_frames >= 1);
  const size_t n = T_world_camera_gt.size();
  std::vector<double> path(n, 0.0);
  for (size_t i = 1; i < n; ++i) {
    path[i] =
        path[i - 1] + (T_world_camera_gt[i].translation() - T_world_camera_gt[i - 1].translation()).norm();
  }
  std::vector<KittiSegmentError> per_length;
  *overall = KittiSegmentError{};
  for (const double length : lengths_m) {
    KittiSegmentError segment;
    segment.length_m = length;
    for (size_t first = 0; first < n; first += step_frames) {
      // The devkit's lastFrameFromSegmentLength: strictly longer than length.
      const auto it = std::upper_bound(path.begin() + static_cast<std::ptrdiff_t>(first), path.end(),
                                       path[first] + length);
      if (it == path.end()) continue;
      const size_t last = static_cast<size_t>(it - path.begin());
      const SE3d delta_gt = T_world_camera_gt[first].Inverse() * T_world_camera_gt[last];
      const SE3d delta_est = T_world_camera_est[first].Inverse() * T_world_camera_est[last];
      const SE3d error = delta_est.Inverse() * delta_gt;
      segment.t_err += error.translation().norm() / length;
      segment.r_err_rad_per_m += RotationAngle(error.rotation()) / length;
      ++segment.n;
    }
    if (segment.n == 0) continue;
    overall->t_err += segment.t_err;
    overall->r_err_rad_per_m += segment.r_err_rad_per_m;
    overall->n += segment.n;
    segment.t_err /= static_cast<double>(segment.n);
    segment.r_err_rad_per_m /= static_cast<double>(segment.n);
    per_length.push_back(segment);
  }
  if (overall->n > 0) {
    overall->t_err /= static_cast<double>(overall->n);
    overall->r_err_rad_per_m /= static_cast<double>(overall->n);
  }
  return per_length;
}

TrajectoryEvalResult EvaluateTrajectory(const std::vector<StampedPose>& gt,
                                        const std::vector<StampedPose>& est,
                                        const TrajectoryEvalOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("trajectory evaluation: " + why);
  const Association association = options.associate_by_index
                                      ? AssociateByIndex(gt.size(), est.size(), options.association)
                                      : AssociateByTime(gt, est, options.association);
  TrajectoryEvalResult result;
  result.gt_count = gt.size();
  result.est_count = est.size();
  result.matched = association.pairs.size();

  std::vector<SE3d> T_gt(result.matched);
  std::vector<SE3d> T_est(result.matched);
  std::vector<int64_t> t_ns(result.matched);
  for (size_t k = 0; k < result.matched; ++k) {
    const auto [g, e] = association.pairs[k];
    T_gt[k] = gt[g].T_world_camera;
    T_est[k] = est[e].T_world_camera;
    t_ns[k] = gt[g].t_ns;
  }
  result.alignment = AlignTrajectories(T_gt, T_est, options.alignment);
  // Every metric sees the aligned estimate: for SE3 the relative ones do not
  // change, for Sim3 the scale correction must reach them too.
  for (SE3d& T : T_est) T = result.alignment.S_gt_est.Apply(T);

  result.ate = ComputeErrorStatistics(AteErrors(T_gt, T_est));
  std::vector<double> trans;
  std::vector<double> rot;
  if (options.tum_compat) {
    for (const auto& [i, j] : TumRpePairs(T_gt, t_ns, options.rpe_delta, options.rpe_delta_unit)) {
      const SE3d error = (T_est[j].Inverse() * T_est[i]).Inverse() * (T_gt[j].Inverse() * T_gt[i]);
      trans.push_back(error.translation().norm());
      rot.push_back(RotationAngle(error.rotation()));
    }
  } else {
    RpeErrors(T_gt, T_est, RpePairs(T_gt, t_ns, options.rpe_delta, options.rpe_delta_unit), &trans, &rot);
  }
  result.rpe_trans = ComputeErrorStatistics(std::move(trans));
  result.rpe_rot = ComputeErrorStatistics(std::move(rot));
  std::vector<double> e_trans;
  std::vector<double> e_rot;
  result.e_skipped_steps = StepErrors(T_gt, T_est, options.min_step_m, &e_trans, &e_rot);
  result.e_trans = ComputeErrorStatistics(std::move(e_trans));
  result.e_rot = ComputeErrorStatistics(std::move(e_rot));
  result.kitti =
      KittiErrors(T_gt, T_est, options.kitti_lengths_m, options.kitti_step_frames, &result.kitti_overall);
  return result;
}

}  // namespace simslam
