// The SLAM end to end on a generated hand-held loop: ATE with exact and with
// Kinect-model depth, loop closure, recovery after black frames, the map's
// view-based AME and grid, and determinism. Scored by the eval module.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "simslam/core/fs.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"
#include "simslam/eval/run_eval.h"
#include "simslam/eval/trajectory.h"
#include "simslam/slam/run_slam.h"
#include "slam_fixture.h"
#include "test_support.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 240;                  // 8 s at 30 Hz of the tour round the room
constexpr int kWholeTour = 0;                 // every frame: back at the start
constexpr double kMaxAteGtDepthM = 0.01;      // the bound with exact depth
constexpr double kMaxAteSensorDepthM = 0.03;  // and with the Kinect v1 model
constexpr double kMaxAmeViewM = 0.03;         // view-based AME (all) of map.ply, exact depth
constexpr double kMaxAteAfterBlackM = 0.03;   // tracked part of the sequence with a black gap
constexpr int kBlackFrames = 20;
// Occupied SLAM grid cells that land (within one cell) on occupied GT cells.
constexpr double kMinGridOccupiedOverlap = 0.6;

class SlamSequenceTest : public test::TempDirTest {
 protected:
  static const std::string& Sequence() {
    static const std::string seq = test::GeneratedSequence(test::HandheldLoopConfig(), kFrames);
    return seq;
  }

  RunSlamResult Run(const std::string& seq, const std::string& name, RunSlamOptions o = {}) {
    o.seq_dir = seq;
    o.out_dir = Path(name);
    o.progress = false;
    return RunSlam(o);
  }

  static TrajectoryEvalResult Score(const std::string& seq, const std::string& run) {
    return EvaluateTrajectory(ReadTumTrajectory(seq + "/groundtruth.txt"),
                              ReadTumTrajectory(run + "/trajectory.txt"), TrajectoryEvalOptions{});
  }
};

TEST_F(SlamSequenceTest, ExactDepthTracksEveryFrameWithAteUnderOneCentimetre) {
  const RunSlamResult r = Run(Sequence(), "run");
  EXPECT_EQ(r.summary.tracked_frames, kFrames);
  EXPECT_EQ(r.summary.segments, 1);
  const TrajectoryEvalResult e = Score(Sequence(), Path("run"));
  EXPECT_EQ(e.matched, static_cast<size_t>(kFrames));
  EXPECT_LT(e.ate.rmse, kMaxAteGtDepthM);
  const nlohmann::json run = nlohmann::json::parse(ReadFileBytes(Path("run/run.json")));
  EXPECT_DOUBLE_EQ(run["tracked_fraction"].get<double>(), 1.0);
  EXPECT_GT(run["keyframes"].get<int>(), 3);
  const nlohmann::json timing = nlohmann::json::parse(ReadFileBytes(Path("run/timing.json")));
  EXPECT_EQ(timing["frame"]["count"].get<int>(), kFrames);
  EXPECT_GT(timing["local_ba"]["count"].get<int>(), 0);
}

TEST_F(SlamSequenceTest, KinectDepthAteUnderThreeCentimetres) {
  RunSlamOptions o;
  o.depth = DepthSource::kSensor;
  const RunSlamResult r = Run(Sequence(), "run", o);
  EXPECT_EQ(r.summary.tracked_frames, kFrames);
  EXPECT_LT(Score(Sequence(), Path("run")).ate.rmse, kMaxAteSensorDepthM);
}

TEST_F(SlamSequenceTest, LoopIsClosedAndLowersTheDriftWhereItCloses) {
  // The whole tour (370 frames), which ends where it started. Mapping runs
  // inline so that the comparison is the same every run (with the mapping
  // thread both runs vary by a few millimetres). What a loop closure must fix
  // is the drift between the tour's end and its start: measured 13.4 mm with
  // loop closure, 18.1 mm without. The ATE (RMSE over all frames) is no
  // measure of it at this level of drift, where the pose graph spreads the
  // correction: 8.2 mm with, 7.4 mm without; both stay under the bound.
  const std::string seq = test::GeneratedSequence(test::HandheldLoopConfig(), kWholeTour);
  RunSlamOptions with_loops;
  with_loops.slam.local_ba.threaded = false;
  RunSlamOptions odometry = with_loops;
  odometry.slam.loop.enabled = false;
  const RunSlamResult closed = Run(seq, "closed", with_loops);
  const RunSlamResult open = Run(seq, "open", odometry);
  EXPECT_GE(closed.summary.loops_accepted, 1);
  // Every verified loop is accepted or refused for a stated reason.
  EXPECT_EQ(closed.summary.loops_detected,
            closed.summary.loops_accepted + closed.summary.loops_refused_drift +
                closed.summary.loops_refused_depth + closed.summary.loops_refused_residual);
  // Every loop of one tour is where its keyframe's depth says it is.
  EXPECT_EQ(closed.summary.loops_refused_depth, 0);
  ASSERT_EQ(closed.summary.tracked_frames, open.summary.tracked_frames);
  const std::vector<StampedPose> gt = ReadTumTrajectory(seq + "/groundtruth.txt");
  // The translation error of the last pose relative to the first.
  const auto end_drift = [&](const std::string& run) {
    const std::vector<StampedPose> est = ReadTumTrajectory(run + "/trajectory.txt");
    const auto at = [&](int64_t t_ns) {
      const auto it =
          std::find_if(gt.begin(), gt.end(), [&](const StampedPose& p) { return p.t_ns == t_ns; });
      EXPECT_NE(it, gt.end()) << t_ns;
      return it->T_world_camera;
    };
    const SE3d gt_motion = at(est.front().t_ns).Inverse() * at(est.back().t_ns);
    const SE3d est_motion = est.front().T_world_camera.Inverse() * est.back().T_world_camera;
    return (gt_motion.Inverse() * est_motion).translation().norm();
  };
  EXPECT_LT(end_drift(Path("closed")), end_drift(Path("open")))
      << "loop closure should lower the drift where the loop closes";
  EXPECT_LT(Score(seq, Path("closed")).ate.rmse, kMaxAteGtDepthM);
}

TEST_F(SlamSequenceTest, RecoversAfterTwentyBlackFrames) {
  // A copy of the sequence whose RGB frames 100-119 are black.
  const std::string seq = Path("black");
  fs::copy(Sequence(), seq, fs::copy_options::recursive);
  const std::vector<SequenceFrame> frames = ReadSequenceFrames(seq);
  ImageRgb8 black;
  black.width = 320;
  black.height = 240;
  black.channels = 3;
  black.data.assign(320 * 240 * 3, 0);
  for (int i = 100; i < 100 + kBlackFrames; ++i) WriteImage(frames[i].rgb_path, black);

  // Relocalisation and segments only: the motion model's bridge and the
  // dense fallback (the depth is still there) would track the gap
  // (slam_robustness_test covers both).
  RunSlamOptions o;
  o.slam.tracking.max_bridge_s = 0.0;
  o.slam.tracking.dense_fallback = false;
  const RunSlamResult r = Run(seq, "run", o);
  const int tracked = r.summary.tracked_frames;
  EXPECT_LE(tracked, kFrames - kBlackFrames);
  EXPECT_GE(tracked, kFrames - kBlackFrames - 5) << "tracking must recover within a few frames";
  EXPECT_GE(r.summary.relocalizations + r.summary.segments - 1, 1);
  const nlohmann::json run = nlohmann::json::parse(ReadFileBytes(Path("run/run.json")));
  EXPECT_NEAR(run["tracked_fraction"].get<double>(), static_cast<double>(tracked) / kFrames, 1e-12);
  EXPECT_LT(Score(seq, Path("run")).ate.rmse, kMaxAteAfterBlackM);
}

TEST_F(SlamSequenceTest, MapViewAmeUnderThreeCentimetresAndGridMatchesGroundTruth) {
  // The default 2 cm map. Regression: the view metric's old z-buffer (5x5
  // pixels per point) left gaps between its points on near surfaces at this
  // 320x240 camera, and points behind, seen through them, scored the
  // occluder's distance (AME 7.7 cm with a median of 9 mm; a 1 cm map from
  // every pixel was needed to score 1.1 cm). Patches of the measured spacing
  // make the score independent of the map's density.
  Run(Sequence(), "run");
  const RunEvalResult eval = EvaluateRun(Sequence(), Path("run"));
  const double ame_all = eval.metrics["ame_view"]["all"]["rmse"].get<double>();
  EXPECT_LT(ame_all, kMaxAmeViewM);

  // Occupied cells of the SLAM grid, moved into the GT world by the
  // trajectory alignment, land on occupied GT cells.
  const OccupancyGrid slam_grid = ReadMapServerGrid(Path("run/grid.yaml"));
  const OccupancyGrid gt_grid = ReadMapServerGrid(Sequence() + "/gt_grid.yaml");
  const Sim3d S_gt_est = Score(Sequence(), Path("run")).alignment.S_gt_est;
  int occupied = 0, hits = 0;
  for (int y = 0; y < slam_grid.height; ++y) {
    for (int x = 0; x < slam_grid.width; ++x) {
      if (slam_grid.at(x, y) != OccupancyGrid::kOccupied) continue;
      ++occupied;
      const Eigen::Vector2d c = slam_grid.CellCenter(x, y);
      const Eigen::Vector3d p_gt = S_gt_est * Eigen::Vector3d(c.x(), c.y(), 0.5);
      int gx = 0, gy = 0;
      if (!gt_grid.WorldToCell(p_gt.head<2>(), &gx, &gy)) continue;
      bool hit = false;
      for (int dy = -1; dy <= 1 && !hit; ++dy) {
        for (int dx = -1; dx <= 1 && !hit; ++dx) {
          const int xx = gx + dx, yy = gy + dy;
          hit = xx >= 0 && yy >= 0 && xx < gt_grid.width && yy < gt_grid.height &&
                gt_grid.at(xx, yy) == OccupancyGrid::kOccupied;
        }
      }
      hits += hit;
    }
  }
  ASSERT_GT(occupied, 50);
  EXPECT_GE(static_cast<double>(hits) / occupied, kMinGridOccupiedOverlap);
}

TEST_F(SlamSequenceTest, InlineMappingIsBitReproducible) {
  RunSlamOptions o;
  o.slam.local_ba.threaded = false;
  Run(Sequence(), "a", o);
  Run(Sequence(), "b", o);
  for (const char* file : {"trajectory.txt", "keyframes.txt", "map.ply", "grid.pgm"}) {
    EXPECT_EQ(ReadFileBytes(Path(std::string("a/") + file)), ReadFileBytes(Path(std::string("b/") + file)))
        << file;
  }
}

}  // namespace
}  // namespace simslam
