// The SLAM where views are hard (issue 15): frames without depth tracked
// from the map, black frames bridged by the motion model, texture-less
// frames tracked by dense alignment, why nothing was tracked, the keyframe
// features exposed for multi-session merging, and deterministic mode giving
// the same bytes on one and two threads.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>

#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"
#include "simslam/eval/trajectory.h"
#include "simslam/slam/run_slam.h"
#include "slam_fixture.h"
#include "test_support.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 240;              // the hand-held loop of slam_sequence_test, 8 s at 30 Hz
constexpr double kMaxAteM = 0.01;         // exact depth, every frame
constexpr double kMaxAteBridgedM = 0.02;  // with a gap the motion model or the dense fallback bridges
constexpr int kGapStart = 100;
constexpr int kDepthlessFrames = 15;      // 0.5 s without any depth
constexpr int kBlackFrames = 20;          // 0.67 s, within tracking.max_bridge_s
constexpr int kTexturelessFrames = 45;    // 1.5 s of uniform grey, longer than max_bridge_s
constexpr double kDepthScaleJump = 1.25;  // a monocular network's depth, suddenly 25 % long
constexpr int kLongBlackFrames = 45;      // 1.5 s, longer than max_bridge_s: relocalisation finds the camera
// Frames bridged for max_bridge_s before the camera is found keep the motion
// model's prediction, which drifts: the run's ATE allowance.
constexpr double kMaxAteRelocalizedM = 0.03;
// The twin-room test: tracking is lost at kTwinGapStart, the frames after
// the gap show the map from frame kTwinReplayFrom on again (1.1 m away),
// the other-geometry twin with its depth this much longer.
constexpr int kTwinGapStart = 150;
constexpr int kTwinReplayFrom = 80;
constexpr double kTwinDepthScale = 1.3;
constexpr double kTourTopSpeedMps = 0.55;  // HandheldLoopConfig's max_speed 0.5 m/s and its wobble
// Reprojection of a keyframe's camera-frame point onto its own keypoint:
// at most this many pixels (times the pyramid scale) for this fraction.
constexpr double kMaxKeyframeReprojectionPx = 3.0;
constexpr double kMinKeyframeReprojectedFraction = 0.97;

class SlamRobustnessTest : public test::TempDirTest {
 protected:
  static const std::string& Sequence() {
    static const std::string seq = test::GeneratedSequence(test::HandheldLoopConfig(), kFrames);
    return seq;
  }

  // A private copy of the sequence whose frames [first, first + count) are
  // changed by `edit(rgb_path, depth_path)`.
  std::string EditedCopy(const std::string& name, int first, int count,
                         const std::function<void(const SequenceFrame&)>& edit) {
    const std::string seq = Path(name);
    fs::copy(Sequence(), seq, fs::copy_options::recursive);
    const std::vector<SequenceFrame> frames = ReadSequenceFrames(seq);
    for (int i = first; i < first + count; ++i) edit(frames[i]);
    return seq;
  }

  RunSlamResult Run(const std::string& seq, const std::string& name, RunSlamOptions o = {}) {
    o.seq_dir = seq;
    o.out_dir = Path(name);
    o.progress = false;
    return RunSlam(o);
  }

  static double Ate(const std::string& run) {
    return EvaluateTrajectory(ReadTumTrajectory(Sequence() + "/groundtruth.txt"),
                              ReadTumTrajectory(run + "/trajectory.txt"), TrajectoryEvalOptions{})
        .ate.rmse;
  }

  // The stamp of the first frame at or after frame `index` that has a pose.
  static int64_t FirstTrackedStampFrom(const std::string& run, int index) {
    const int64_t t_ns = ReadSequenceFrames(Sequence())[index].t_rgb_ns;
    for (const StampedPose& p : ReadTumTrajectory(run + "/trajectory.txt")) {
      if (p.t_ns >= t_ns) return p.t_ns;
    }
    return -1;
  }

  static ImageRgb8 Uniform(uint8_t grey) {
    ImageRgb8 image(320, 240, 3, grey);
    return image;
  }
  static void WriteZeroDepth(const SequenceFrame& f) { WriteImage(f.depth_path, ImageU16(320, 240, 1, 0)); }
  // The depth PNG at `from` times `scale` (saturated), written to `to` (may be `from`).
  static void WriteScaledDepth(const std::string& from, double scale, const std::string& to) {
    ImageU16 depth = ReadImageU16(from);
    for (uint16_t& d : depth.data) d = static_cast<uint16_t>(std::min(65535.0, std::round(d * scale)));
    WriteImage(to, depth);
  }
};

// Regression for issue 15's demo pair with the Kinect model: a close wall
// inside the sensor's minimum range gave 5 frames no depth, tracking was
// lost and a second map segment started that never rejoined (13 cm ATE).
// PnP needs no depth in the current frame: the map points are enough.
TEST_F(SlamRobustnessTest, FramesWithoutDepthAreTrackedFromTheMap) {
  const std::string seq = EditedCopy("seq", kGapStart, kDepthlessFrames, WriteZeroDepth);
  const RunSlamResult r = Run(seq, "run");
  EXPECT_EQ(r.summary.tracked_frames, kFrames);
  EXPECT_EQ(r.summary.segments, 1);
  EXPECT_EQ(r.summary.relocalizations, 0);
  EXPECT_LE(r.summary.bridged_frames, 2) << "the map points should track nearly every depthless frame";
  EXPECT_LT(Ate(Path("run")), kMaxAteM);
}

TEST_F(SlamRobustnessTest, BlackFramesAreBridgedByTheMotionModelWithoutANewSegment) {
  const std::string seq = EditedCopy("seq", kGapStart, kBlackFrames,
                                     [](const SequenceFrame& f) { WriteImage(f.rgb_path, Uniform(0)); });
  RunSlamOptions o;
  o.slam.tracking.dense_fallback = false;  // the motion model alone
  const RunSlamResult r = Run(seq, "run", o);
  EXPECT_EQ(r.summary.tracked_frames, kFrames);
  EXPECT_EQ(r.summary.bridged_frames, kBlackFrames);
  EXPECT_EQ(r.summary.segments, 1);
  EXPECT_LT(Ate(Path("run")), kMaxAteBridgedM);
}

// A texture-less stretch longer than the motion model may bridge: features
// find nothing, the depth still has the room's shape.
TEST_F(SlamRobustnessTest, TexturelessFramesAreTrackedByDenseAlignment) {
  const std::string seq = EditedCopy("seq", kGapStart, kTexturelessFrames,
                                     [](const SequenceFrame& f) { WriteImage(f.rgb_path, Uniform(128)); });
  const RunSlamResult dense = Run(seq, "dense");
  EXPECT_EQ(dense.summary.segments, 1);
  EXPECT_GE(dense.summary.dense_frames, kTexturelessFrames - 2);
  EXPECT_EQ(dense.summary.tracked_frames, kFrames);
  EXPECT_LT(Ate(Path("dense")), kMaxAteBridgedM);

  // Without the fallback the same stretch loses tracking.
  RunSlamOptions o;
  o.slam.tracking.dense_fallback = false;
  const RunSlamResult features_only = Run(seq, "features_only", o);
  EXPECT_LT(features_only.summary.tracked_frames, kFrames);
}

// After a gap longer than the bridge the camera is found by relocalisation,
// which is taken only once tracking.relocalization_frames frames in a row
// agree: with 3, the first two frames after the gap stay without a pose.
TEST_F(SlamRobustnessTest, RelocalisationIsTakenOnlyWhenConsecutiveFramesAgree) {
  const std::string seq = EditedCopy("seq", kGapStart, kLongBlackFrames,
                                     [](const SequenceFrame& f) { WriteImage(f.rgb_path, Uniform(0)); });
  const std::vector<SequenceFrame> frames_in = ReadSequenceFrames(Sequence());
  const int back = kGapStart + kLongBlackFrames;  // the first frame with an image again
  for (int frames : {1, 3}) {
    SCOPED_TRACE("relocalization_frames " + std::to_string(frames));
    RunSlamOptions o;
    o.slam.tracking.dense_fallback = false;
    o.slam.tracking.relocalization_frames = frames;
    const std::string name = "run" + std::to_string(frames);
    const RunSlamResult r = Run(seq, name, o);
    EXPECT_EQ(r.summary.relocalizations, 1);
    EXPECT_EQ(r.summary.segments, 1);
    EXPECT_EQ(FirstTrackedStampFrom(Path(name), back), frames_in[back + frames - 1].t_rgb_ns);
    EXPECT_LT(Ate(Path(name)), kMaxAteRelocalizedM);
  }
}

// A repeated place (issue 15). The loop is mapped up to frame kTwinGapStart,
// then kLongBlackFrames black frames lose tracking, then the frames show
// again the stretch of the map from frame kTwinReplayFrom, about 1.1 m from
// where the camera was lost:
// - as it was: a revisit, the camera is relocalised into the one map;
// - with its depth 30 % longer: a twin room with the same look and other
//   geometry, refused (PnP's depth residuals reject its matches);
// - as it was, but with a speed limit the camera could not have got there
//   under: a twin room with the same look and geometry, refused.
// Neither twin is relocalised into the map; each starts a second segment
// that stays apart (no loop between the segments is verified in these 45
// frames: the join checks are not reached here).
TEST_F(SlamRobustnessTest, ATwinRoomIsNeitherRelocalisedIntoNorJoined) {
  const int back = kTwinGapStart + kLongBlackFrames;
  const auto replay = [&](const std::string& name, double depth_scale, double max_speed_mps) {
    const std::string seq = EditedCopy(name, kTwinGapStart, kLongBlackFrames,
                                       [](const SequenceFrame& f) { WriteImage(f.rgb_path, Uniform(0)); });
    const std::vector<SequenceFrame> from = ReadSequenceFrames(Sequence()), to = ReadSequenceFrames(seq);
    for (int i = back; i < kFrames; ++i) {
      const int shown = i - back + kTwinReplayFrom;
      fs::copy_file(from[shown].rgb_path, to[i].rgb_path, fs::copy_options::overwrite_existing);
      WriteScaledDepth(from[shown].depth_path, depth_scale, to[i].depth_path);
    }
    RunSlamOptions o;
    o.slam.tracking.dense_fallback = false;
    o.slam.tracking.max_speed_mps = max_speed_mps;
    o.slam.deterministic = true;
    return Run(seq, name + "_run", o).summary;
  };
  // The speed limit of the same-geometry twin: below the replayed place's
  // distance over the gap, above the tour's top speed.
  const std::vector<StampedPose> gt = ReadTumTrajectory(Sequence() + "/groundtruth.txt");
  const double distance_m =
      (gt[kTwinReplayFrom].T_world_camera.translation() - gt[kTwinGapStart - 1].T_world_camera.translation())
          .norm();
  const double gap_s = 1e-9 * static_cast<double>(gt[back].t_ns - gt[kTwinGapStart - 1].t_ns);
  const double unreachable_speed = 0.8 * distance_m / gap_s;
  ASSERT_GT(unreachable_speed, kTourTopSpeedMps) << "the replayed place is too close to test the speed limit";

  const SlamSummary revisit = replay("revisit", 1.0, SlamOptions().tracking.max_speed_mps);
  EXPECT_EQ(revisit.relocalizations, 1);
  EXPECT_EQ(revisit.segments, 1);

  const SlamSummary other_geometry =
      replay("other_geometry", kTwinDepthScale, SlamOptions().tracking.max_speed_mps);
  EXPECT_EQ(other_geometry.relocalizations, 0);
  EXPECT_EQ(other_geometry.segments, 2);

  const SlamSummary out_of_reach = replay("out_of_reach", 1.0, unreachable_speed);
  EXPECT_EQ(out_of_reach.relocalizations, 0);
  EXPECT_GE(out_of_reach.relocalizations_refused_motion, 1)
      << "no relocalisation was tried: the test tests nothing";
  EXPECT_EQ(out_of_reach.segments, 2) << "the twin room's segment was joined to the map";
  EXPECT_EQ(out_of_reach.loops_accepted, 0);
}

TEST_F(SlamRobustnessTest, LostReasonSaysWhyNothingWasTracked) {
  const auto reason = [&](const std::string& name, const std::function<void(const SequenceFrame&)>& edit) {
    return Run(EditedCopy(name, 0, kFrames, edit), name + "_run").summary.lost_reason;
  };
  EXPECT_EQ(reason("no_depth", WriteZeroDepth), "no valid depth");
  EXPECT_EQ(reason("dark", [](const SequenceFrame& f) { WriteImage(f.rgb_path, Uniform(3)); }),
            "image too dark");
  EXPECT_EQ(reason("plain", [](const SequenceFrame& f) { WriteImage(f.rgb_path, Uniform(128)); }),
            "no features");
  // A surface at the sensor's minimum: a little depth just above it (a
  // band of 6 rows at 0.45 m, too few keypoints to start a map), holes
  // everywhere else.
  EXPECT_EQ(reason("close",
                   [](const SequenceFrame& f) {
                     ImageU16 depth(320, 240, 1, 0);
                     for (int v = 100; v < 106; ++v) {
                       for (int u = 0; u < 320; ++u) depth.at(u, v) = static_cast<uint16_t>(0.45 * 5000);
                     }
                     WriteImage(f.depth_path, depth);
                   }),
            "depth out of range for the sensor's minimum");
  EXPECT_EQ(Run(Sequence(), "tracked").summary.lost_reason, "");
}

// Issue 14's monocular depth drifts in scale; depth_scale_correction keeps
// new map points on the map's scale. From frame 100 on the depth reads 25 %
// long: without the correction the new points are 25 % off and the
// trajectory bends; with it, the scale is found again at the next keyframe.
TEST_F(SlamRobustnessTest, DepthScaleCorrectionFollowsADepthScaleJump) {
  const std::string seq = EditedCopy("seq", kGapStart, kFrames - kGapStart, [](const SequenceFrame& f) {
    WriteScaledDepth(f.depth_path, kDepthScaleJump, f.depth_path);
  });
  RunSlamOptions o;
  o.slam.deterministic = true;
  o.slam.depth_scale_correction = true;
  Run(seq, "corrected", o);
  o.slam.depth_scale_correction = false;
  Run(seq, "uncorrected", o);
  const double corrected = Ate(Path("corrected")), uncorrected = Ate(Path("uncorrected"));
  EXPECT_LT(corrected, kMaxAteBridgedM);
  EXPECT_LT(corrected, 0.5 * uncorrected);
}

// Cross-check of KeyframeFeatures against the keyframe's own keypoints:
// each 3D point (map point or measured depth, in the camera frame) projects
// back onto its keypoint, and every keyframe of the run is there.
TEST_F(SlamRobustnessTest, KeyframeFeaturesProjectOntoTheirKeypoints) {
  const std::vector<SequenceFrame> frames = ReadSequenceFrames(Sequence());
  const CameraModel camera = ReadSequenceCalibration(Sequence() + "/calibration.yaml").camera;
  SlamOptions options;
  options.deterministic = true;
  SlamSystem slam(camera, options);
  for (int i = 0; i < 60; ++i) {
    slam.Track(frames[i].t_rgb_ns, ReadImageRgb8(frames[i].rgb_path),
               DecodeDepth(ReadImageU16(frames[i].depth_path)));
  }
  const SlamSummary summary = slam.Finish();
  const std::vector<SlamKeyframeFeatures> kfs = slam.KeyframeFeatures();
  ASSERT_EQ(kfs.size(), summary.keyframes.size());
  int checked = 0, close = 0;
  for (size_t k = 0; k < kfs.size(); ++k) {
    const SlamKeyframeFeatures& kf = kfs[k];
    EXPECT_EQ(kf.id, summary.keyframes[k].id);
    EXPECT_EQ(kf.descriptors.rows, static_cast<int>(kf.pixels.size()));
    EXPECT_EQ(kf.descriptors.cols, 32);
    ASSERT_EQ(kf.p_camera.size(), kf.pixels.size());
    EXPECT_LT((kf.T_world_camera.translation() - summary.keyframes[k].T_world_camera.translation()).norm(),
              1e-12);
    for (size_t i = 0; i < kf.pixels.size(); ++i) {
      if (!kf.has_point[i]) continue;
      const std::optional<Eigen::Vector2d> pixel = camera.Project(kf.p_camera[i]);
      ASSERT_TRUE(pixel.has_value());
      // Bundle adjustment keeps inliers within chi-square 7.8 (2.8 px at
      // level 0), in units of the keypoint's pyramid scale.
      const double scale = std::pow(options.features.scale_factor, kf.octaves[i]);
      close += (*pixel - kf.pixels[i]).norm() < kMaxKeyframeReprojectionPx * scale;
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
  EXPECT_GE(close, kMinKeyframeReprojectedFraction * checked);
}

// Deterministic mode: the mapping inline whatever local_ba.threaded says,
// and the same bytes with TBB (the dense map) and OpenCV on one thread and
// on two.
TEST_F(SlamRobustnessTest, DeterministicModeIsByteIdenticalOnOneAndTwoThreads) {
  RunSlamOptions o;
  o.slam.deterministic = true;
  o.slam.local_ba.threaded = true;
  const auto run = [&](const std::string& name, int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const int cv_threads = cv::getNumThreads();
    cv::setNumThreads(threads);
    Run(Sequence(), name, o);
    cv::setNumThreads(cv_threads);
  };
  run("one", 1);
  run("two", 2);
  for (const char* file : {"trajectory.txt", "keyframes.txt", "map.ply", "grid.pgm"}) {
    EXPECT_EQ(ReadFileBytes(Path(std::string("one/") + file)),
              ReadFileBytes(Path(std::string("two/") + file)))
        << file;
  }
}

}  // namespace
}  // namespace simslam
