// Known-answer tests of association, alignment and the trajectory metrics.
#include "simslam/eval/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "simslam/core/error.h"

namespace simslam {
namespace {

constexpr double kExact = 1e-12;          // closed-form answers, a few roundings
constexpr double kAlignTolerance = 1e-9;  // SVD-based alignment of exact data
constexpr double kPi = std::numbers::pi;

Eigen::Quaterniond RotZ(double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
}

// A curved 3D path with turning orientation, 30 Hz.
std::vector<StampedPose> MakeGroundTruth(size_t n) {
  std::vector<StampedPose> poses(n);
  for (size_t i = 0; i < n; ++i) {
    const double s = 0.05 * static_cast<double>(i);
    poses[i].t_ns = 1'000'000'000'000 + static_cast<int64_t>(i) * 33'333'333;
    const Eigen::Vector3d p(3.0 * std::cos(s), 2.0 * std::sin(1.3 * s), 0.5 * std::sin(0.7 * s) + 1.0);
    const Eigen::Quaterniond q =
        RotZ(s) * Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * std::sin(s), Eigen::Vector3d::UnitX()));
    poses[i].T_world_camera = SE3d(q, p);
  }
  return poses;
}

// std::mt19937_64's sequence is fixed by the standard (the distributions are
// not), so the tests draw from it directly.
class TestRng {
 public:
  explicit TestRng(uint64_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(engine_() >> 11) * 0x1.0p-53;
  }

 private:
  std::mt19937_64 engine_;
};

SE3d RandomSE3(TestRng* rng) {
  const Eigen::Vector3d omega(rng->Uniform(-3, 3), rng->Uniform(-3, 3), rng->Uniform(-3, 3));
  const Eigen::Vector3d t(rng->Uniform(-5, 5), rng->Uniform(-5, 5), rng->Uniform(-5, 5));
  return SE3d(ExpSO3(omega), t);
}

TEST(AlignmentTest, RandomSE3IsRecoveredAndAteVanishes) {
  TestRng rng(7);
  const std::vector<StampedPose> gt = MakeGroundTruth(200);
  for (int trial = 0; trial < 5; ++trial) {
    const SE3d T_est_gt = RandomSE3(&rng);
    std::vector<StampedPose> est = gt;
    for (StampedPose& p : est) p.T_world_camera = T_est_gt * p.T_world_camera;
    const TrajectoryEvalResult result = EvaluateTrajectory(gt, est, TrajectoryEvalOptions{});
    EXPECT_EQ(result.matched, gt.size());
    EXPECT_LT(result.ate.rmse, kAlignTolerance);
    EXPECT_LT(result.rpe_rot.max, kAlignTolerance);
    const SE3d T_gt_est = T_est_gt.Inverse();
    EXPECT_NEAR(result.alignment.S_gt_est.scale(), 1.0, kExact);
    EXPECT_LT((result.alignment.S_gt_est.se3().rotation() - T_gt_est.rotation()).norm(), kAlignTolerance);
    EXPECT_LT((result.alignment.S_gt_est.se3().translation() - T_gt_est.translation()).norm(),
              kAlignTolerance);
  }
}

TEST(AlignmentTest, Sim3WithScaleTwoAndAHalfIsRecovered) {
  TestRng rng(11);
  const std::vector<StampedPose> gt = MakeGroundTruth(150);
  const Sim3d S_est_gt(2.5, RandomSE3(&rng));
  std::vector<StampedPose> est = gt;
  for (StampedPose& p : est) p.T_world_camera = S_est_gt.Apply(p.T_world_camera);
  TrajectoryEvalOptions options;
  options.alignment = AlignmentType::kSim3;
  const TrajectoryEvalResult result = EvaluateTrajectory(gt, est, options);
  EXPECT_LT(result.ate.rmse, kAlignTolerance);
  EXPECT_LT(result.rpe_trans.max, kAlignTolerance);
  const Sim3d S_gt_est = S_est_gt.Inverse();
  EXPECT_NEAR(result.alignment.S_gt_est.scale(), 1.0 / 2.5, kAlignTolerance);
  EXPECT_LT((result.alignment.S_gt_est.se3().rotation() - S_gt_est.se3().rotation()).norm(), kAlignTolerance);
  EXPECT_LT((result.alignment.S_gt_est.se3().translation() - S_gt_est.se3().translation()).norm(),
            kAlignTolerance);

  // SE3 cannot absorb the scale: the error stays.
  options.alignment = AlignmentType::kSE3;
  EXPECT_GT(EvaluateTrajectory(gt, est, options).ate.rmse, 0.1);
}

TEST(AlignmentTest, OriginMovesTheFirstPoseOntoTheGroundTruth) {
  TestRng rng(3);
  const std::vector<StampedPose> gt = MakeGroundTruth(50);
  const SE3d T_est_gt = RandomSE3(&rng);
  std::vector<StampedPose> est = gt;
  for (StampedPose& p : est) p.T_world_camera = T_est_gt * p.T_world_camera;
  TrajectoryEvalOptions options;
  options.alignment = AlignmentType::kOrigin;
  EXPECT_LT(EvaluateTrajectory(gt, est, options).ate.max, kAlignTolerance);
}

TEST(AlignmentTest, ReflectedBoxGivesTheBestProperRotation) {
  // Box corners mirrored in z: the unconstrained optimum is the reflection
  // diag(1, 1, -1); the best rotation is the identity, leaving 2 * 0.5 = 1 m
  // of error at every corner.
  std::vector<SE3d> gt;
  std::vector<SE3d> est;
  for (const double x : {-3.0, 3.0}) {
    for (const double y : {-2.0, 2.0}) {
      for (const double z : {-0.5, 0.5}) {
        gt.emplace_back(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, y, z));
        est.emplace_back(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, y, -z));
      }
    }
  }
  const Alignment alignment = AlignTrajectories(gt, est, AlignmentType::kSE3);
  const Eigen::Matrix3d R = alignment.S_gt_est.se3().rotation();
  EXPECT_NEAR(R.determinant(), 1.0, kAlignTolerance);
  EXPECT_LT((R - Eigen::Matrix3d::Identity()).norm(), kAlignTolerance);
  std::vector<SE3d> aligned;
  for (const SE3d& T : est) aligned.push_back(alignment.S_gt_est.Apply(T));
  const ErrorStatistics ate = ComputeErrorStatistics(AteErrors(gt, aligned));
  EXPECT_NEAR(ate.rmse, 1.0, kAlignTolerance);
  EXPECT_NEAR(ate.min, 1.0, kAlignTolerance);
}

TEST(AlignmentTest, StaticAndCollinearTrajectoriesAreRefused) {
  std::vector<SE3d> still(10, SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 3)));
  std::vector<SE3d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(RotZ(0.1 * i), Eigen::Vector3d(0.5 * i, 0.25 * i, 0.0));
  for (const AlignmentType type : {AlignmentType::kSE3, AlignmentType::kSim3}) {
    EXPECT_THROW(AlignTrajectories(still, still, type), InputError);
    EXPECT_THROW(AlignTrajectories(line, line, type), InputError);
    try {
      AlignTrajectories(line, line, type);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
    }
  }
  // The first-pose alignment needs no spread.
  EXPECT_NO_THROW(AlignTrajectories(line, line, AlignmentType::kOrigin));
  EXPECT_NO_THROW(AlignTrajectories(still, still, AlignmentType::kOrigin));
}

TEST(AteTest, ConstantOffsetWithoutAlignmentIsTheOffset) {
  const std::vector<StampedPose> gt = MakeGroundTruth(100);
  std::vector<StampedPose> est = gt;
  for (StampedPose& p : est) p.T_world_camera.translation() += Eigen::Vector3d(0.3, 0.4, 0.0);
  TrajectoryEvalOptions options;
  options.alignment = AlignmentType::kNone;
  const TrajectoryEvalResult result = EvaluateTrajectory(gt, est, options);
  EXPECT_NEAR(result.ate.rmse, 0.5, kExact);
  EXPECT_NEAR(result.ate.mean, 0.5, kExact);
  EXPECT_NEAR(result.ate.median, 0.5, kExact);
  EXPECT_NEAR(result.ate.min, 0.5, kExact);
  EXPECT_NEAR(result.ate.max, 0.5, kExact);
  EXPECT_NEAR(result.ate.std, 0.0, kExact);
  EXPECT_EQ(result.ate.n, 100u);
  // A pure translation leaves every relative motion unchanged.
  EXPECT_LT(result.rpe_trans.max, kExact);
  EXPECT_LT(result.e_trans.max, kExact);
}

// Straight line along x at 1 m per frame, identity orientation.
std::vector<SE3d> StraightLine(size_t n, double step) {
  std::vector<SE3d> poses;
  for (size_t i = 0; i < n; ++i)
    poses.emplace_back(Eigen::Quaterniond::Identity(), Eigen::Vector3d(step * i, 0, 0));
  return poses;
}

TEST(RpeTest, KnownPerStepTranslationError) {
  const std::vector<SE3d> gt = StraightLine(20, 1.0);
  const std::vector<SE3d> est = StraightLine(20, 1.1);
  std::vector<int64_t> t_ns(20);
  for (size_t i = 0; i < t_ns.size(); ++i) t_ns[i] = static_cast<int64_t>(i) * 100'000'000;
  std::vector<double> trans;
  std::vector<double> rot;
  RpeErrors(gt, est, RpePairs(gt, t_ns, 1, DeltaUnit::kFrames), &trans, &rot);
  ErrorStatistics stats = ComputeErrorStatistics(trans);
  EXPECT_EQ(stats.n, 19u);
  EXPECT_NEAR(stats.rmse, 0.1, kExact);
  EXPECT_NEAR(stats.std, 0.0, kExact);
  EXPECT_NEAR(ComputeErrorStatistics(rot).max, 0.0, kExact);
  // Three frames apart: 0.3 m; 0.25 s at 10 Hz is the first pair >= 0.25 s,
  // three frames; 2.5 m of true path is reached after three 1 m steps.
  for (const auto& [delta, unit] : {std::pair{3.0, DeltaUnit::kFrames}, std::pair{0.25, DeltaUnit::kSeconds},
                                    std::pair{2.5, DeltaUnit::kMetres}}) {
    const auto pairs = RpePairs(gt, t_ns, delta, unit);
    ASSERT_EQ(pairs.size(), 17u) << DeltaUnitName(unit);
    EXPECT_EQ(pairs.front(), (std::pair<size_t, size_t>{0, 3})) << DeltaUnitName(unit);
    RpeErrors(gt, est, pairs, &trans, &rot);
    EXPECT_NEAR(ComputeErrorStatistics(trans).rmse, 0.3, kExact) << DeltaUnitName(unit);
  }
  // Exactly 3 m of path is reached after three steps, too (>= delta).
  EXPECT_EQ(RpePairs(gt, t_ns, 3.0, DeltaUnit::kMetres).front(), (std::pair<size_t, size_t>{0, 3}));
}

TEST(RpeTest, KnownPerStepRotationErrorNearZeroAndNearPi) {
  // Standing camera; the estimate turns by `angle` per frame where the truth
  // does not. acos(trace) would lose the small angles entirely.
  for (const double angle : {1e-9, 0.02, kPi - 1e-7}) {
    std::vector<SE3d> gt(5);
    std::vector<SE3d> est;
    for (int i = 0; i < 5; ++i) est.emplace_back(RotZ(angle * i), Eigen::Vector3d::Zero());
    std::vector<double> trans;
    std::vector<double> rot;
    RpeErrors(gt, est, RpePairs(gt, {}, 1, DeltaUnit::kFrames), &trans, &rot);
    const ErrorStatistics stats = ComputeErrorStatistics(rot);
    EXPECT_NEAR(stats.min, angle, kExact * angle + 1e-15) << angle;
    EXPECT_NEAR(stats.max, angle, kExact * angle + 1e-15) << angle;
  }
}

TEST(RpeTest, NegatedQuaternionsAreTheSameRotation) {
  const std::vector<StampedPose> gt = MakeGroundTruth(60);
  std::vector<StampedPose> est = gt;
  for (StampedPose& p : est) {
    const Eigen::Quaterniond q = p.T_world_camera.quaternion();
    p.T_world_camera =
        SE3d(Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z()), p.T_world_camera.translation());
  }
  TrajectoryEvalOptions options;
  options.alignment = AlignmentType::kNone;
  const TrajectoryEvalResult result = EvaluateTrajectory(gt, est, options);
  EXPECT_LT(result.ate.max, kExact);
  EXPECT_LT(result.rpe_rot.max, kAlignTolerance);
  EXPECT_LT(result.kitti_overall.r_err_rad_per_m, kAlignTolerance);
}

TEST(StepErrorTest, HandComputedThreePoses) {
  // Truth: (0,0,0) -> (1,0,0) -> (1,1,0), turning 90 deg about z at pose 1.
  // Estimate: (0,0,0) -> (1,0.1,0) -> (2,1.1,0), never turning.
  // Step 1: M_q0 = I: a = (1,0,0), b = (1,0.1,0): |a-b| = 0.1, angle atan(0.1).
  // Step 2: a = Rz(90)(0,1,0) = (-1,0,0), b = I(1,1,0): |a-b| = sqrt(5),
  // angle 135 deg. (The inverse-rotation form would give 1 and 45 deg.)
  const std::vector<SE3d> gt = {SE3d(), SE3d(RotZ(kPi / 2), Eigen::Vector3d(1, 0, 0)),
                                SE3d(RotZ(kPi / 2), Eigen::Vector3d(1, 1, 0))};
  const std::vector<SE3d> est = {SE3d(), SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 0.1, 0)),
                                 SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(2, 1.1, 0))};
  std::vector<double> e_trans;
  std::vector<double> e_rot;
  EXPECT_EQ(StepErrors(gt, est, 1e-6, &e_trans, &e_rot), 0u);
  ASSERT_EQ(e_trans.size(), 2u);
  EXPECT_NEAR(e_trans[0], 0.1, kExact);
  EXPECT_NEAR(e_trans[1], std::sqrt(5.0), kExact);
  EXPECT_NEAR(e_rot[0], std::atan(0.1), kExact);
  EXPECT_NEAR(e_rot[1], 0.75 * kPi, kExact);
  EXPECT_NEAR(ComputeErrorStatistics(e_trans).mean, (0.1 + std::sqrt(5.0)) / 2, kExact);
  EXPECT_NEAR(ComputeErrorStatistics(e_rot).mean, (std::atan(0.1) + 0.75 * kPi) / 2, kExact);
}

TEST(StepErrorTest, StandingStepsAreSkippedAndCounted) {
  const std::vector<SE3d> gt = {SE3d(), SE3d(), StraightLine(3, 1.0)[2]};
  std::vector<double> e_trans;
  std::vector<double> e_rot;
  EXPECT_EQ(StepErrors(gt, gt, 1e-6, &e_trans, &e_rot), 1u);
  EXPECT_EQ(e_trans.size(), 1u);
}

TEST(KittiTest, OnePercentScaleErrorOnAStraightLine) {
  // 0.5 m steps: the first frame strictly beyond L metres is L + 0.5 m away,
  // and a 1% longer estimate is off by 1% of that.
  const std::vector<SE3d> gt = StraightLine(100, 0.5);
  const std::vector<SE3d> est = StraightLine(100, 0.505);
  KittiSegmentError overall;
  const std::vector<KittiSegmentError> errors = KittiErrors(gt, est, {1, 2, 4, 8}, 10, &overall);
  ASSERT_EQ(errors.size(), 4u);
  for (const KittiSegmentError& e : errors) {
    EXPECT_NEAR(e.t_err, 0.01 * (e.length_m + 0.5) / e.length_m, kExact) << e.length_m;
    EXPECT_NEAR(e.r_err_rad_per_m, 0.0, kExact);
  }
  EXPECT_EQ(errors[0].n, 10u);  // starts 0, 10, ... 90: the last at 45 m still reaches 46.5 m
  EXPECT_EQ(errors[3].n, 9u);   // 8.5 m from the start at 45 m is past the 49.5 m end
  EXPECT_EQ(overall.n, 10u + 10u + 10u + 9u);
}

std::vector<StampedPose> WithStamps(const std::vector<double>& seconds) {
  std::vector<StampedPose> poses;
  for (const double s : seconds) poses.push_back({static_cast<int64_t>(std::llround(s * 1e9)), SE3d()});
  return poses;
}

TEST(AssociationTest, GreedyByDifferenceOneToOne) {
  // est 1.006 is 6 ms from gt 1.000 and 4 ms from gt 1.010: the closer wins,
  // and gt 1.000 stays unmatched because est 1.006 is taken.
  AssociationOptions options;
  options.min_matched = 1;
  const Association a = AssociateByTime(WithStamps({1.000, 1.010}), WithStamps({1.006}), options);
  ASSERT_EQ(a.pairs.size(), 1u);
  EXPECT_EQ(a.pairs[0], (std::pair<size_t, size_t>{1, 0}));
}

TEST(AssociationTest, ShiftedJitteredAndDuplicatedStamps) {
  std::vector<double> gt_s;
  for (int i = 0; i < 100; ++i) gt_s.push_back(10.0 + i / 30.0);
  TestRng rng(5);
  std::vector<double> shifted;
  std::vector<double> jittered;
  std::vector<double> duplicated;
  for (const double t : gt_s) {
    shifted.push_back(t + 10.0);
    jittered.push_back(t + rng.Uniform(-0.005, 0.005));
    duplicated.push_back(t + 0.001);
    duplicated.push_back(t + 0.001);
  }
  AssociationOptions options;
  // A 10 s clock offset (longer than the run) matches nothing until the offset undoes it.
  EXPECT_THROW(AssociateByTime(WithStamps(gt_s), WithStamps(shifted), options), InputError);
  options.offset_s = -10.0;
  Association a = AssociateByTime(WithStamps(gt_s), WithStamps(shifted), options);
  ASSERT_EQ(a.pairs.size(), 100u);
  for (size_t i = 0; i < a.pairs.size(); ++i) EXPECT_EQ(a.pairs[i], (std::pair<size_t, size_t>{i, i}));
  options.offset_s = 0.0;
  a = AssociateByTime(WithStamps(gt_s), WithStamps(jittered), options);
  ASSERT_EQ(a.pairs.size(), 100u);
  for (size_t i = 0; i < a.pairs.size(); ++i) EXPECT_EQ(a.pairs[i], (std::pair<size_t, size_t>{i, i}));
  // Each stamp twice: one copy matches, the other finds its gt taken.
  a = AssociateByTime(WithStamps(gt_s), WithStamps(duplicated), options);
  ASSERT_EQ(a.pairs.size(), 100u);
  for (size_t i = 0; i < a.pairs.size(); ++i) {
    EXPECT_EQ(a.pairs[i].first, i);
    EXPECT_EQ(a.pairs[i].second / 2, i);
  }
}

TEST(AssociationTest, TooFewMatchesAreRefusedWithTheCount) {
  AssociationOptions options;
  try {
    AssociateByTime(WithStamps({1.0, 2.0, 3.0}), WithStamps({1.0, 2.0, 9.0}), options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("only 2 poses matched (need 3)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(AssociateByIndex(10, 11, options), InputError);
  EXPECT_EQ(AssociateByIndex(10, 10, options).pairs.size(), 10u);
}

TEST(TrajectoryEvalTest, BadOptionsAreInputErrors) {
  const std::vector<StampedPose> gt = MakeGroundTruth(20);
  TrajectoryEvalOptions options;
  options.rpe_delta = 1.5;  // not a whole number of frames
  EXPECT_THROW(EvaluateTrajectory(gt, gt, options), InputError);
  options = TrajectoryEvalOptions{};
  options.association.max_diff_s = -1;
  EXPECT_THROW(EvaluateTrajectory(gt, gt, options), InputError);
}

}  // namespace
}  // namespace simslam

namespace simslam {
namespace {

// Regression: E_trans / E_rot once divided millimetre steps and in-place
// turns by their length (E_rot 2.1e4 deg/m on a 30 Hz run). A robot that
// turns in place for 10 frames, then drives 10 steps of 0.1 m along x while
// the estimate's steps are rotated by a known 0.05 rad, must score exactly
// the 10 real steps, with errors known in closed form.
TEST(StepErrorTest, PureRotationStepsAreSkippedAndCounted) {
  std::vector<StampedPose> gt;
  std::vector<StampedPose> est;
  constexpr double kStep = 0.1;
  constexpr double kBend = 0.05;
  for (int i = 0; i < 21; ++i) {
    StampedPose g;
    g.t_ns = int64_t{1'000'000'000} * (i + 1);
    const double yaw = i <= 10 ? 0.1 * i : 1.0;  // turning in place, then straight
    const double x = i <= 10 ? 0.0 : kStep * (i - 10);
    g.T_world_camera = SE3d(RotZ(yaw), Eigen::Vector3d(x, 0.0, 0.0));
    StampedPose e = g;
    // The estimate's straight part is bent by kBend in the x-y plane.
    e.T_world_camera.translation() = Eigen::Vector3d(x * std::cos(kBend), x * std::sin(kBend), 0.0);
    gt.push_back(g);
    est.push_back(e);
  }
  TrajectoryEvalOptions options;
  options.alignment = AlignmentType::kNone;
  const TrajectoryEvalResult result = EvaluateTrajectory(gt, est, options);
  EXPECT_EQ(result.e_skipped_steps, 10u);
  ASSERT_EQ(result.e_rot.n, 10u);
  // Both steps are rotated by the same orientation, so the angle between
  // them is kBend and the chord between them 2 sin(kBend / 2) * kStep.
  EXPECT_NEAR(result.e_rot.mean, kBend / kStep, 1e-9);
  EXPECT_NEAR(result.e_trans.mean, 2.0 * std::sin(kBend / 2.0), 1e-9);
}

}  // namespace
}  // namespace simslam

namespace simslam {
namespace {

// evaluate_rpe.py with --fixed_delta --delta 1 --delta_unit f, written here
// as the script does it, on 4x4 matrices: pairs (i, i + 1) except the one
// ending at the last frame, error = ominus(ominus(est_j, est_i), ominus(gt_j, gt_i))
// with ominus(a, b) = a^-1 b.
double TumScriptRpeRmse(const std::vector<StampedPose>& gt, const std::vector<StampedPose>& est,
                        size_t* pairs) {
  const auto ominus = [](const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
    return Eigen::Matrix4d(a.inverse() * b);
  };
  double sum = 0.0;
  *pairs = 0;
  for (size_t i = 0; i + 1 < gt.size() - 1; ++i) {
    const size_t j = i + 1;
    const Eigen::Matrix4d error =
        ominus(ominus(est[j].T_world_camera.Matrix(), est[i].T_world_camera.Matrix()),
               ominus(gt[j].T_world_camera.Matrix(), gt[i].T_world_camera.Matrix()));
    sum += error.block<3, 1>(0, 3).squaredNorm();
    ++*pairs;
  }
  return std::sqrt(sum / static_cast<double>(*pairs));
}

TEST(RpeTest, TumCompatReproducesTheScriptAndDiffersFromTheDefinition) {
  const std::vector<StampedPose> gt = MakeGroundTruth(60);
  std::vector<StampedPose> est = gt;
  TestRng rng(5);
  for (StampedPose& p : est) {
    const Eigen::Vector3d omega(rng.Uniform(-0.02, 0.02), rng.Uniform(-0.02, 0.02), rng.Uniform(-0.02, 0.02));
    p.T_world_camera =
        p.T_world_camera * SE3d(ExpSO3(omega), Eigen::Vector3d(rng.Uniform(-0.01, 0.01), 0, 0));
  }
  TrajectoryEvalOptions options;
  options.alignment = AlignmentType::kNone;
  options.tum_compat = true;
  const TrajectoryEvalResult tum = EvaluateTrajectory(gt, est, options);
  size_t pairs = 0;
  const double expected = TumScriptRpeRmse(gt, est, &pairs);
  EXPECT_EQ(tum.rpe_trans.n, pairs);
  EXPECT_EQ(pairs, gt.size() - 2);
  EXPECT_NEAR(tum.rpe_trans.rmse, expected, kAlignTolerance);
  options.tum_compat = false;
  const TrajectoryEvalResult ours = EvaluateTrajectory(gt, est, options);
  EXPECT_EQ(ours.rpe_trans.n, gt.size() - 1);
  EXPECT_GT(std::abs(ours.rpe_trans.rmse - tum.rpe_trans.rmse), 1e-4);
}

}  // namespace
}  // namespace simslam
