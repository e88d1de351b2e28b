// Trajectory metrics against ground truth: TUM-style association, Umeyama
// alignment (SE3, Sim3, first pose), ATE, RPE, E_trans / E_rot and the
// KITTI-devkit segment errors, as defined in METRICS.md 1-4.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "simslam/core/pose.h"
#include "simslam/core/tum.h"
#include "simslam/eval/statistics.h"

namespace simslam {

struct AssociationOptions {
  // Largest |t_gt - (t_est + offset)| of a pair, seconds, strict (TUM
  // associate.py's default 0.02: below one frame at 30 Hz).
  double max_diff_s = 0.02;
  // Added to every estimate stamp before matching (clock offset), seconds.
  double offset_s = 0.0;
  // Fewer pairs are refused: three non-collinear points are the least that
  // fix a rigid alignment.
  size_t min_matched = 3;

  bool IsValid(std::string* why) const;
};

// One-to-one pairs (gt index, est index), in increasing gt time.
struct Association {
  std::vector<std::pair<size_t, size_t>> pairs;
};

// associate.py's rule: every pair closer than max_diff is a candidate; the
// candidates are taken greedily by increasing difference (ties by gt then est
// time), skipping stamps already used. InputError below min_matched pairs.
Association AssociateByTime(const std::vector<StampedPose>& gt, const std::vector<StampedPose>& est,
                            const AssociationOptions& options);
// Pose i with pose i (KITTI files without stamps); InputError unless the
// lengths are equal and at least min_matched.
Association AssociateByIndex(size_t gt_count, size_t est_count, const AssociationOptions& options);

enum class AlignmentType {
  kNone,    // compare as given
  kOrigin,  // the estimate's first pose moved onto the ground truth's first pose
  kSE3,     // Umeyama/Horn on positions, rotation and translation
  kSim3,    // Umeyama with scale (monocular)
};
const char* AlignmentTypeName(AlignmentType type);
// "none" | "origin" | "se3" | "sim3".
std::optional<AlignmentType> ParseAlignmentType(const std::string& name);

struct Alignment {
  AlignmentType type = AlignmentType::kNone;
  Sim3d S_gt_est;  // maps estimate-world points to ground-truth-world points
};

// Alignment of matched poses (gt[i] with est[i]). For kSE3/kSim3 throws
// InputError when the positions are all equal or collinear: the rotation
// about the line is then undetermined.
Alignment AlignTrajectories(const std::vector<SE3d>& T_gtworld_camera,
                            const std::vector<SE3d>& T_estworld_camera, AlignmentType type);

enum class DeltaUnit { kFrames, kSeconds, kMetres };
// "f" | "s" | "m".
std::optional<DeltaUnit> ParseDeltaUnit(const std::string& name);
const char* DeltaUnitName(DeltaUnit unit);

// The pairs (i, j), i < j, that RPE compares, over matched poses: frames:
// j = i + delta; seconds: the first j with t_j - t_i >= delta; metres: the
// first j whose ground-truth path length from i is >= delta.
std::vector<std::pair<size_t, size_t>> RpePairs(const std::vector<SE3d>& T_world_camera_gt,
                                                const std::vector<int64_t>& t_ns, double delta,
                                                DeltaUnit unit);

struct TrajectoryEvalOptions {
  AssociationOptions association;
  // SE3 by default: the estimate's world frame is arbitrary (METRICS.md 1).
  AlignmentType alignment = AlignmentType::kSE3;
  // RPE step: one frame, the finest drift measure.
  double rpe_delta = 1.0;
  DeltaUnit rpe_delta_unit = DeltaUnit::kFrames;
  // KITTI-devkit segment lengths in metres: 1..8 m suits rooms (the devkit's
  // 100..800 m suits roads).
  std::vector<double> kitti_lengths_m = {1, 2, 3, 4, 5, 6, 7, 8};
  // A segment starts every this many matched frames (the devkit's step).
  size_t kitti_step_frames = 10;
  // E_trans / E_rot divide by the true step length; steps shorter than this
  // are skipped and counted: the ratio is undefined for a robot turning in
  // place and meaningless for millimetre steps at 30 Hz (METRICS.md 4).
  double min_step_m = 0.01;
  // RPE as TUM's evaluate_rpe.py computes it (docs/eval.md): the pair's end
  // is the frame *nearest* the step (not the first reaching it), pairs ending
  // at the last frame are dropped, and the error is that of the inverse
  // relative motions, (Ê_j⁻¹Ê_i)⁻¹(G_j⁻¹G_i). Off: METRICS.md 2 as written.
  bool tum_compat = false;
  // Associate pose i with pose i instead of by time (stamp-less KITTI files).
  bool associate_by_index = false;

  bool IsValid(std::string* why) const;
};

struct KittiSegmentError {
  double length_m = 0.0;
  size_t n = 0;                  // segments of this length
  double t_err = 0.0;            // mean translation error / length (fraction; x100 for %)
  double r_err_rad_per_m = 0.0;  // mean rotation error angle / length
};

struct TrajectoryEvalResult {
  size_t gt_count = 0;
  size_t est_count = 0;
  size_t matched = 0;
  Alignment alignment;
  ErrorStatistics ate;                   // ||p_t - S p̂_t||, metres
  ErrorStatistics rpe_trans;             // ||Δp_t - Δp̂_t||, metres
  ErrorStatistics rpe_rot;               // angle of the relative rotation error, radians
  ErrorStatistics e_trans;               // per-step terms of E_trans (its value is .mean), metres per metre
  ErrorStatistics e_rot;                 // per-step terms of E_rot (its value is .mean), radians per metre
  size_t e_skipped_steps = 0;            // steps shorter than min_step_m (not in e_trans / e_rot)
  std::vector<KittiSegmentError> kitti;  // one per length with at least one segment
  KittiSegmentError kitti_overall;       // over all segments of all lengths (length_m = 0)
};

// The metrics of METRICS.md 1-4 on matched, aligned poses. The building
// blocks below are public so tests and other tools can use them alone.
TrajectoryEvalResult EvaluateTrajectory(const std::vector<StampedPose>& gt,
                                        const std::vector<StampedPose>& est,
                                        const TrajectoryEvalOptions& options);

// Per-pose ATE terms; gt and aligned est matched index by index.
std::vector<double> AteErrors(const std::vector<SE3d>& T_world_camera_gt,
                              const std::vector<SE3d>& T_world_camera_est);
// Per-pair RPE terms: translational (metres) and rotational (radians).
void RpeErrors(const std::vector<SE3d>& T_world_camera_gt, const std::vector<SE3d>& T_world_camera_est,
               const std::vector<std::pair<size_t, size_t>>& pairs, std::vector<double>* trans,
               std::vector<double>* rot);
// Per-step E_trans and E_rot terms, literally METRICS.md 3 and 4: the world
// step p_t - p_{t-1} turned by M_{q_{t-1}} (not its inverse), divided by the
// true step length. Returns the number of steps skipped as too short.
size_t StepErrors(const std::vector<SE3d>& T_world_camera_gt, const std::vector<SE3d>& T_world_camera_est,
                  double min_step_m, std::vector<double>* e_trans, std::vector<double>* e_rot);
// KITTI devkit calcSequenceErrors: for each start (every step frames) and
// length, the first frame whose path length from the start exceeds length.
std::vector<KittiSegmentError> KittiErrors(const std::vector<SE3d>& T_world_camera_gt,
                                           const std::vector<SE3d>& T_world_camera_est,
                                           const std::vector<double>& lengths_m, size_t step_frames,
                                           KittiSegmentError* overall);

}  // namespace simslam
