// The RGB-D SLAM system (see slam.h): tracking on the caller's thread,
// mapping (local BA, dense map, loop closure) on a second thread or inline.
#include "simslam/slam/slam.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>
#include <thread>
#include <tuple>
#include <unordered_map>

#include "bundle_adjustment.h"
#include "dense_odometry.h"
#include "features.h"
#include "simslam/core/cv_view.h"
#include "simslam/core/error.h"

namespace simslam {

const char* TrackingStateName(TrackingState state) {
  switch (state) {
    case TrackingState::kNotInitialized:
      return "not_initialized";
    case TrackingState::kTracking:
      return "tracking";
    case TrackingState::kRelocalized:
      return "relocalized";
    case TrackingState::kNewSegment:
      return "new_segment";
    case TrackingState::kLost:
      return "lost";
  }
  return "?";
}

namespace {
using namespace slam_internal;
using Clock = std::chrono::steady_clock;

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// A map (or a new segment) starts only from a frame with this many keypoints
// with depth: fewer cannot be tracked reliably into the next frames.
constexpr int kMinInitialPoints = 60;
// Relocalisation and loop candidates: descriptor matching ratio, and the
// number of best place-recognition candidates tried.
constexpr double kDescriptorRatio = 0.8;
constexpr int kRelocalizationCandidates = 5;
// Relocalisation has no motion prior to check against, so it asks for more
// support than tracking (ORB-SLAM's threshold).
constexpr int kMinRelocalizationInliers = 50;
// A relocalisation or a loop must also agree with the found keyframe's depth
// (kept at every 4th pixel): this fraction of the frame's depth that lands
// on it, where at least kMinDenseCompared pixels do (a frame without depth
// is judged by its features alone). Looser than the dense fallback's 80 %:
// a re-joined view is farther from its keyframe, so more of it is occluded.
constexpr int kKeyframeDepthStride = 4;
constexpr double kMinRejoinAgreement = 0.6;
// Information of the weak edge that joins a new segment to the previous one:
// it keeps the graph connected without pulling the segment anywhere.
constexpr double kSegmentJoinInformation = 1e-6;
// Odometry and loop edge information: 1 cm and 0.5 deg standard deviations.
constexpr double kEdgeSigmaM = 0.01;
constexpr double kEdgeSigmaRad = 0.5 * kRadPerDeg;

// Why a frame was not tracked (SlamSummary::lost_reason): an image whose
// mean grey level is below this (of 255) is too dark, and a frame whose
// valid depth covers less than half the image, all of it within this factor
// of the closest depth of the run, faces a surface too close for the sensor.
constexpr double kDarkMeanGrey = 12.0;
constexpr double kNearMinimumFactor = 1.5;
constexpr int kStatsStride = 4;  // pixels sampled in each direction for the statistics
// The dense fallback's pose is taken when at least this fraction of the
// frame's depth, over at least this many sampled pixels, lands within the
// agreement tolerance of the keyframe's depth (dense_odometry.cc).
constexpr double kMinDenseAgreement = 0.8;
constexpr int kMinDenseCompared = 300;
// depth_scale_correction: a scale change of the incoming depth larger than
// this is corrected before tracking; smaller ones at the next keyframe.
constexpr double kMaxUntrackedScaleChange = 0.05;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct MapPoint {
  Eigen::Vector3d p_world;
  Descriptor descriptor;
  int octave = 0;
  int ref_keyframe = 0;                           // moves with this keyframe when a loop corrects the map
  std::vector<std::pair<int, int>> observations;  // (keyframe, keypoint)
  bool bad = false;
};

struct Keyframe {
  int id = 0;
  int64_t t_ns = 0;
  SE3d T_world_camera;
  Features features;
  std::vector<int> point_of_keypoint;  // map point id or -1
  int segment = 0;
  int parent = -1;  // previous keyframe of the segment at creation; -1 starts a segment
  cv::Mat depth;    // every kKeyframeDepthStride-th pixel of its depth, for relocalisation's depth check
};

struct FrameRecord {
  int64_t t_ns = 0;
  int ref_keyframe = 0;
  SE3d T_ref_camera;
};

struct PendingKeyframe {
  int id = 0;
  ImageRgb8 rgb;
  ImageF32 depth;
};

// 2D-3D correspondences: keypoint index -> map point id.
using Matches = std::vector<std::pair<int, int>>;

Eigen::Matrix<double, 6, 6> EdgeInformation() {
  Eigen::Matrix<double, 6, 1> d;
  d << Eigen::Vector3d::Constant(1.0 / (kEdgeSigmaM * kEdgeSigmaM)),
      Eigen::Vector3d::Constant(1.0 / (kEdgeSigmaRad * kEdgeSigmaRad));
  return d.asDiagonal();
}

}  // namespace

struct SlamSystem::Impl {
  Impl(const CameraModel& camera_in, const SlamOptions& options_in, double camera_height_m)
      : camera(camera_in),
        o(options_in),
        extractor(camera_in, options_in.features, options_in.tracking),
        dense_odometry(camera_in, options_in.tracking.min_depth, options_in.map.max_depth),
        place(options_in.loop.place),
        dense(options_in.map) {
    T_world_camera0 = SE3d(R_world_cvcamera_looking_x(), Eigen::Vector3d(0.0, 0.0, camera_height_m));
    ba.fx = camera.fx;
    ba.fy = camera.fy;
    ba.huber_px = o.local_ba.huber_px;
    if (o.MappingThreaded()) mapper = std::thread([this] { MappingLoop(); });
  }

  ~Impl() { StopMapping(); }

  // ---- tracking (caller's thread) ----

  TrackResult Track(int64_t t_ns, const ImageRgb8& rgb, const ImageF32& depth) {
    SIMSLAM_CHECK(rgb.width == camera.width && rgb.height == camera.height);
    SIMSLAM_CHECK(depth.width == camera.width && depth.height == camera.height);
    SIMSLAM_CHECK(frames_seen == 0 || t_ns > last_t_ns);
    ++frames_seen;
    last_t_ns = t_ns;
    const Clock::time_point t0 = Clock::now();
    Features f = extractor.Extract(rgb, depth);
    if (o.depth_scale_correction && depth_scale != 1.0) {
      for (float& z : f.depth) z *= static_cast<float>(depth_scale);
    }
    const Clock::time_point t1 = Clock::now();

    TrackResult result;
    result.features = f.size();
    const int f_with_depth = f.WithDepth();
    for (float z : f.depth) {
      if (z > 0.0f) closest_depth = std::min(closest_depth, static_cast<double>(z));
    }
    std::unique_lock lock(mutex);
    if (state == TrackingState::kNotInitialized) {
      if (f.WithDepth() >= kMinInitialPoints) {
        RememberFrame(f, T_world_camera0);
        const int id = CreateKeyframe(t_ns, std::move(f), T_world_camera0, {}, rgb, depth, /*parent=*/-1);
        state = TrackingState::kTracking;
        result.keyframe = true;
        Record(t_ns, id, SE3d(), &result);
      }
      result.state = state;
    } else {
      // A short gap (a view without texture or depth) is bridged by the
      // motion model: the local map is searched from the predicted pose, and
      // a frame that still fails gets that pose until tracking comes back.
      const bool recent = 1e-9 * static_cast<double>(t_ns - last.t_ns) <= o.tracking.max_bridge_s;
      const SE3d predicted = PredictPose(t_ns);
      if (o.depth_scale_correction) RescaleToMap(f, predicted);
      std::optional<std::pair<SE3d, Matches>> tracked;
      if (state != TrackingState::kLost || recent) tracked = TrackLocalMap(f, predicted);
      if (tracked && !PlausibleMotion(tracked->first, t_ns)) tracked.reset();
      if (!tracked && (state != TrackingState::kLost || recent)) {
        // The view left the local map (a turn into unmapped space): the
        // previous frame's keypoints still overlap, and a keyframe here
        // extends the map into the new view.
        tracked = TrackPreviousFrame(f, t_ns);
        if (tracked) force_keyframe = true;
      }
      bool dense_tracked = false;
      if (!tracked && (state != TrackingState::kLost || recent) && o.tracking.dense_fallback) {
        // Too few feature inliers (a plain wall): dense alignment of the
        // depth and image against the last keyframe's keeps the map going.
        const Clock::time_point d0 = Clock::now();
        ImageF32 scaled;
        tracked = TrackDense(rgb, AtMapScale(depth, &scaled), predicted, t_ns);
        times.dense.push_back(Ms(d0, Clock::now()));
        dense_tracked = tracked.has_value();
        if (dense_tracked) ++dense_frames;
      }
      if (tracked) {
        if (state != TrackingState::kTracking) state = TrackingState::kTracking;
        streak = {};
        Accept(t_ns, std::move(f), tracked->first, tracked->second, rgb, depth, &result, dense_tracked);
      } else {
        state = TrackingState::kLost;
        // Relocalisation matches against all keyframes: done unlocked so the
        // mapping thread is not held up; keyframe data it reads never changes.
        lock.unlock();
        const std::optional<std::pair<int, SE3d>> found = Relocalize(f);
        lock.lock();
        std::optional<std::pair<SE3d, Matches>> relocalized;
        bool awaiting_confirmation = false;
        if (found) {
          // The local map around the keyframe found confirms the pose.
          const int previous_reference = reference;
          reference = found->first;
          relocalized = TrackLocalMap(f, found->second);
          // A place seen elsewhere (repeated furniture, textures) can match
          // as well as the right one; the camera cannot have got there
          // faster than it moves, its depth must be that place's, and the
          // next frames must find the same place.
          if (relocalized && !PlausibleMotion(relocalized->first, t_ns)) {
            relocalized.reset();
            ++relocalizations_refused_motion;
          }
          ImageF32 scaled;
          if (relocalized &&
              !DepthAgrees(found->first, CvView(AtMapScale(depth, &scaled)), 1, relocalized->first)) {
            relocalized.reset();
            ++relocalizations_refused_depth;
          }
          if (relocalized && !Confirmed(t_ns, relocalized->first)) {
            relocalized.reset();
            awaiting_confirmation = true;
          }
          if (!relocalized) reference = previous_reference;
        }
        if (!awaiting_confirmation) streak = {};
        if (relocalized) {
          ++relocalizations;
          lost_attempts = 0;
          velocity = SE3d();
          bridged.clear();
          ref_best_tracked = 0;
          last = {last.t_ns, reference, keyframes[reference]->T_world_camera.Inverse() * relocalized->first};
          state = TrackingState::kRelocalized;
          Accept(t_ns, std::move(f), relocalized->first, relocalized->second, rgb, depth, &result);
        } else if (!awaiting_confirmation && f.WithDepth() >= kMinInitialPoints &&
                   ++lost_attempts > o.tracking.relocalization_attempts && !recent) {
          // A new segment where the camera was last seen; the next loop
          // closure between the segments puts it in place.
          const int previous = static_cast<int>(keyframes.size()) - 1;
          ++segment;
          RememberFrame(f, LastPose());
          ImageF32 scaled;
          const int id = CreateKeyframe(t_ns, std::move(f), LastPose(), {}, rgb, AtMapScale(depth, &scaled),
                                        /*parent=*/-1);
          join_gaps[id] = 1e-9 * static_cast<double>(t_ns - last.t_ns);
          joins.emplace_back(previous, id);
          lost_attempts = 0;
          velocity = SE3d();
          bridged.clear();
          result.keyframe = true;
          Record(t_ns, id, SE3d(), &result);
          state = TrackingState::kNewSegment;
        } else if (recent) {
          // Bridged: the prediction now, interpolated once tracking is back.
          frames.push_back(
              {t_ns, last.ref_keyframe, keyframes[last.ref_keyframe]->T_world_camera.Inverse() * predicted});
          bridged.push_back(frames.size() - 1);
          ++bridged_frames;
          result.T_world_camera = predicted;
        }
      }
      result.state = state;
    }
    lock.unlock();
    if (!result.T_world_camera) ++lost_reasons[LostReason(rgb, depth, result.features, f_with_depth)];
    const Clock::time_point t2 = Clock::now();
    times.features.push_back(Ms(t0, t1));
    times.tracking.push_back(Ms(t1, t2));
    if (!o.MappingThreaded()) ProcessPending();
    return result;
  }

  // Why a frame with `features` keypoints, `with_depth` of them with depth,
  // was not tracked (the reasons of SlamSummary::lost_reason).
  std::string LostReason(const ImageRgb8& rgb, const ImageF32& depth, int features, int with_depth) {
    double grey_sum = 0.0;
    std::vector<float> valid;
    int samples = 0;
    for (int v = 0; v < rgb.height; v += kStatsStride) {
      for (int u = 0; u < rgb.width; u += kStatsStride) {
        const size_t i = static_cast<size_t>(v) * rgb.width + u;
        grey_sum += (rgb.data[3 * i] + rgb.data[3 * i + 1] + rgb.data[3 * i + 2]) / 3.0;
        ++samples;
        if (depth.data[i] > 0.0f && std::isfinite(depth.data[i])) valid.push_back(depth.data[i]);
      }
    }
    if (grey_sum < kDarkMeanGrey * samples) return "image too dark";
    if (features < o.tracking.min_inliers) return "no features";
    if (with_depth < kMinInitialPoints) {
      if (valid.empty()) return "no valid depth";
      std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
      const double median = valid[valid.size() / 2];
      const double closest =
          std::min(closest_depth, static_cast<double>(*std::min_element(valid.begin(), valid.end())));
      const bool holes = 2 * valid.size() < static_cast<size_t>(samples);
      if (median < o.tracking.min_depth || (holes && median <= kNearMinimumFactor * closest)) {
        return "depth out of range for the sensor's minimum";
      }
      return "no valid depth";
    }
    return "too few feature matches";
  }

  double DepthSigma(double z) const {
    return o.tracking.depth_sigma_m + o.tracking.depth_sigma_growth * (z - 0.4) * (z - 0.4);
  }

  // Whether the camera could have moved from the last tracked frame to
  // T_world_camera by t_ns. Periodic textures can make a pose one period
  // off look as well supported as the right one, and the motion prior then
  // extrapolates the error frame after frame; a speed limit stops that.
  bool PlausibleMotion(const SE3d& T_world_camera, int64_t t_ns) const {
    return PlausibleStep(LastPose(), last.t_ns, T_world_camera, t_ns);
  }
  bool PlausibleStep(const SE3d& T_world_from, int64_t from_t_ns, const SE3d& T_world_to,
                     int64_t to_t_ns) const {
    const double dt = std::max(1e-3, 1e-9 * static_cast<double>(to_t_ns - from_t_ns));
    const SE3d step = T_world_from.Inverse() * T_world_to;
    return step.translation().norm() <= o.tracking.max_speed_mps * dt &&
           RotationAngle(step.rotation()) <= o.tracking.max_angular_speed_dps * kRadPerDeg * dt;
  }

  // Whether a depth image at map scale (sampled every `stride`-th pixel), at
  // T_world_camera, agrees with keyframe `id`'s within the depth noise.
  bool DepthAgrees(int id, const cv::Mat& depth, int stride, const SE3d& T_world_camera) const {
    const Keyframe& kf = *keyframes[id];
    const DenseAlignment a = DepthAgreement(
        camera, depth, stride, kf.depth, kKeyframeDepthStride, kf.T_world_camera.Inverse() * T_world_camera,
        o.tracking.min_depth, o.map.max_depth, o.tracking.depth_sigma_m, o.tracking.depth_sigma_growth);
    return a.compared < kMinDenseCompared || a.agreement >= kMinRejoinAgreement;
  }

  // Whether this relocalised pose makes relocalization_frames frames in a
  // row whose poses follow each other at a plausible speed.
  bool Confirmed(int64_t t_ns, const SE3d& T_world_camera) {
    const bool follows =
        streak.frames > 0 && PlausibleStep(streak.T_world_camera, streak.t_ns, T_world_camera, t_ns);
    streak = {follows ? streak.frames + 1 : 1, t_ns, T_world_camera};
    return streak.frames >= o.tracking.relocalization_frames;
  }

  SE3d LastPose() const { return keyframes[last.ref_keyframe]->T_world_camera * last.T_ref_camera; }
  // Constant velocity from the last tracked frame to t_ns (the velocity was
  // measured over velocity_dt seconds; a gap scales it).
  SE3d PredictPose(int64_t t_ns) const {
    const double dt = 1e-9 * static_cast<double>(t_ns - last.t_ns);
    const double ratio = velocity_dt > 0.0 ? dt / velocity_dt : 1.0;
    if (std::abs(ratio - 1.0) < 1e-3) return LastPose() * velocity;
    return LastPose() * SE3d::Exp(velocity.Log() * ratio);
  }

  void Record(int64_t t_ns, int ref, const SE3d& T_ref_camera, TrackResult* result) {
    last = {t_ns, ref, T_ref_camera};
    frames.push_back(last);
    result->T_world_camera = keyframes[ref]->T_world_camera * T_ref_camera;
  }

  // A tracked frame: velocity, keyframe decision, record.
  // `dense`: the pose came from dense alignment (no matches), and a keyframe
  // is made on motion alone, with or without features.
  void Accept(int64_t t_ns, Features&& f, const SE3d& T_world_camera, const Matches& matches,
              const ImageRgb8& rgb, const ImageF32& depth, TrackResult* result, bool dense = false) {
    if (!bridged.empty()) {
      // The bridged frames since the last tracked one: on the path between
      // it and this frame, at their times.
      const SE3d T_world_last = LastPose();
      const SE3d T_last_world = keyframes[last.ref_keyframe]->T_world_camera.Inverse();
      for (size_t index : bridged) {
        FrameRecord& r = frames[index];
        const double u = static_cast<double>(r.t_ns - last.t_ns) /
                         static_cast<double>(std::max<int64_t>(1, t_ns - last.t_ns));
        r.ref_keyframe = last.ref_keyframe;
        r.T_ref_camera = T_last_world * Interpolate(T_world_last, T_world_camera, u);
      }
      bridged.clear();
    }
    velocity = LastPose().Inverse() * T_world_camera;
    velocity_dt = 1e-9 * static_cast<double>(t_ns - last.t_ns);
    const int inliers = static_cast<int>(matches.size());
    result->inliers = inliers;
    const Keyframe& ref = *keyframes[reference];
    const SE3d T_ref_camera = ref.T_world_camera.Inverse() * T_world_camera;
    ref_best_tracked = std::max(ref_best_tracked, inliers);
    ++frames_since_keyframe;
    const bool moved = T_ref_camera.translation().norm() > o.keyframes.max_translation_m ||
                       RotationAngle(T_ref_camera.rotation()) > o.keyframes.max_rotation_deg * kRadPerDeg;
    // A densely tracked frame has no inliers: the inlier rules would make
    // every such frame a keyframe, and each one a step of frame-to-frame drift.
    const bool need =
        dense ? moved || frames_since_keyframe >= o.keyframes.max_frames
              : frames_since_keyframe >= o.keyframes.max_frames || inliers < o.keyframes.min_tracked ||
                    inliers < o.keyframes.min_tracked_ratio * ref_best_tracked || moved ||
                    state == TrackingState::kRelocalized || std::exchange(force_keyframe, false);
    if (need && f.WithDepth() >= o.tracking.min_inliers && o.depth_scale_correction) {
      CorrectDepthScale(f, matches, T_world_camera);
    }
    RememberFrame(f, T_world_camera);
    if (need && (f.WithDepth() >= o.tracking.min_inliers || dense)) {
      ImageF32 scaled;
      const int id = CreateKeyframe(t_ns, std::move(f), T_world_camera, matches, rgb,
                                    AtMapScale(depth, &scaled), reference);
      result->keyframe = true;
      Record(t_ns, id, SE3d(), result);
    } else {
      Record(t_ns, reference, T_ref_camera, result);
    }
  }

  // depth_scale_correction at a keyframe: the median ratio of the matched
  // map points' depths to the frame's (already scaled) depths at them
  // updates the scale, and the frame's depths take the correction.
  void CorrectDepthScale(Features& f, const Matches& matches, const SE3d& T_world_camera) {
    if (const std::optional<double> correction = MedianDepthRatio(f, matches, T_world_camera))
      ScaleDepth(f, *correction);
  }

  // The frame's depths and the running depth scale take a correction.
  void ScaleDepth(Features& f, double correction) {
    depth_scale *= correction;
    for (float& z : f.depth) z *= static_cast<float>(correction);
  }

  // The median of the matched map points' depths in the camera over the
  // frame's depths at them; none with fewer than min_inliers such pairs.
  std::optional<double> MedianDepthRatio(const Features& f, const Matches& matches,
                                         const SE3d& T_world_camera) const {
    const SE3d T_camera_world = T_world_camera.Inverse();
    std::vector<double> ratios;
    for (const auto& [kp, pid] : matches) {
      const double z_map = (T_camera_world * points[pid].p_world).z();
      if (f.depth[kp] > 0.0f && z_map > 0.0) ratios.push_back(z_map / f.depth[kp]);
    }
    if (static_cast<int>(ratios.size()) < o.tracking.min_inliers) return std::nullopt;
    std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
    return ratios[ratios.size() / 2];
  }

  // depth_scale_correction before tracking: a depth whose scale jumped
  // (more than kMaxUntrackedScaleChange) would make every depth residual an
  // outlier, so the frame is first rescaled by the median ratio of the local
  // map's depths under the predicted pose to its depths at the matches.
  void RescaleToMap(Features& f, const SE3d& predicted) {
    const Matches matches = SearchByProjection(f, LocalPoints(), predicted, o.tracking.search_radius_px);
    const std::optional<double> correction = MedianDepthRatio(f, matches, predicted);
    if (correction && std::abs(*correction - 1.0) >= kMaxUntrackedScaleChange) ScaleDepth(f, *correction);
  }

  // The frame's depth at the map's scale (depth_scale_correction): `depth`
  // itself while the scale is 1, else a scaled copy in `*scaled`.
  const ImageF32& AtMapScale(const ImageF32& depth, ImageF32* scaled) const {
    if (depth_scale == 1.0) return depth;
    *scaled = depth;
    for (float& z : scaled->data) z *= static_cast<float>(depth_scale);
    return *scaled;
  }

  // The keypoints with depth of the last tracked frame, as landmarks for
  // frame-to-frame tracking.
  // A frame with too little depth keeps the landmarks of the one before.
  void RememberFrame(const Features& f, const SE3d& T_world_camera) {
    if (f.WithDepth() < kMinInitialPoints && !previous.ids.empty()) return;
    previous = {};
    for (int i = 0; i < f.size(); ++i) {
      if (f.depth[i] <= 0.0f) continue;
      previous.ids.push_back(-1);
      previous.p_world.push_back(T_world_camera * (f.depth[i] * f.normalized[i].homogeneous()));
      Descriptor d;
      std::copy_n(f.descriptor(i), 32, d.begin());
      previous.descriptors.push_back(d);
    }
  }

  // Dense alignment against the last keyframe made (the reference, unless a
  // relocalisation moved it), from the prediction; accepted when the depth
  // agrees with the keyframe's and the motion is plausible.
  std::optional<std::pair<SE3d, Matches>> TrackDense(const ImageRgb8& rgb, const ImageF32& depth,
                                                     const SE3d& predicted, int64_t t_ns) {
    if (dense_reference_id != reference || dense_reference_depth.empty()) return std::nullopt;
    if (dense_odometry.keyframe_id() != reference) {
      dense_odometry.SetKeyframe(reference, dense_reference_rgb, dense_reference_depth);
    }
    const SE3d& T_world_keyframe = keyframes[reference]->T_world_camera;
    const std::optional<DenseAlignment> a =
        dense_odometry.Align(rgb, depth, T_world_keyframe.Inverse() * predicted);
    if (!a || a->compared < kMinDenseCompared || a->agreement < kMinDenseAgreement) return std::nullopt;
    const SE3d T_world_camera = T_world_keyframe * a->T_keyframe_camera;
    if (!PlausibleMotion(T_world_camera, t_ns)) return std::nullopt;
    return std::make_pair(T_world_camera, Matches{});
  }

  // Frame-to-frame tracking against the previous frame, then a local-map
  // search from that pose for map-point matches (none when the view is new).
  std::optional<std::pair<SE3d, Matches>> TrackPreviousFrame(const Features& f, int64_t t_ns) const {
    std::optional<std::pair<SE3d, Matches>> odometry = PoseFromLandmarks(f, previous);
    if (!odometry || static_cast<int>(odometry->second.size()) < kMinRelocalizationInliers ||
        !PlausibleMotion(odometry->first, t_ns)) {
      return std::nullopt;
    }
    std::optional<std::pair<SE3d, Matches>> confirmed = TrackLocalMap(f, odometry->first);
    if (confirmed && PlausibleMotion(confirmed->first, t_ns)) return confirmed;
    return std::make_pair(odometry->first, Matches{});
  }

  // `depth` is at the map's scale (AtMapScale).
  int CreateKeyframe(int64_t t_ns, Features&& f, const SE3d& T_world_camera, const Matches& matches,
                     const ImageRgb8& rgb, const ImageF32& depth, int parent) {
    auto kf = std::make_unique<Keyframe>();
    kf->id = static_cast<int>(keyframes.size());
    kf->t_ns = t_ns;
    kf->T_world_camera = T_world_camera;
    kf->features = std::move(f);
    // A keyframe belongs to its parent's segment (after a relocalisation
    // into another segment, that one), else to the new segment.
    kf->segment = parent >= 0 ? keyframes[parent]->segment : segment;
    if (parent >= 0) segment = kf->segment;
    kf->parent = parent;
    kf->depth = SampleDepth(depth, kKeyframeDepthStride);
    const Features& kf_features = kf->features;
    kf->point_of_keypoint.assign(kf_features.size(), -1);
    for (const auto& [kp, pid] : matches) {
      kf->point_of_keypoint[kp] = pid;
      points[pid].observations.emplace_back(kf->id, kp);
    }
    for (int i = 0; i < kf_features.size(); ++i) {
      if (kf->point_of_keypoint[i] >= 0 || kf_features.depth[i] <= 0.0f) continue;
      MapPoint p;
      p.p_world = T_world_camera * (kf_features.depth[i] * kf_features.normalized[i].homogeneous());
      std::copy_n(kf_features.descriptor(i), 32, p.descriptor.begin());
      p.octave = kf_features.keypoints[i].octave;
      p.ref_keyframe = kf->id;
      p.observations.emplace_back(kf->id, i);
      kf->point_of_keypoint[i] = static_cast<int>(points.size());
      points.push_back(std::move(p));
    }
    const int id = kf->id;
    keyframes.push_back(std::move(kf));
    reference = id;
    if (o.tracking.dense_fallback) {
      dense_reference_id = id;
      dense_reference_rgb = rgb;
      dense_reference_depth = depth;
    }
    frames_since_keyframe = 0;
    ref_best_tracked = static_cast<int>(matches.size());
    {
      std::lock_guard queue_lock(queue_mutex);
      pending.push_back({id, rgb, depth});
    }
    queue_cv.notify_one();
    return id;
  }

  // The local map: the points of the latest keyframes of the segment and of
  // the keyframes that share the most points with the reference keyframe.
  std::vector<int> LocalPoints() const {
    std::set<int> local_keyframes;
    for (int id = static_cast<int>(keyframes.size()) - 1;
         id >= 0 && static_cast<int>(local_keyframes.size()) < o.tracking.local_keyframes; --id) {
      if (keyframes[id]->segment == keyframes[reference]->segment) local_keyframes.insert(id);
    }
    std::map<int, int> shared;
    for (int pid : keyframes[reference]->point_of_keypoint) {
      if (pid < 0 || points[pid].bad) continue;
      for (const auto& [kf, kp] : points[pid].observations) ++shared[kf];
    }
    std::vector<std::pair<int, int>> by_count;
    for (const auto& [kf, n] : shared) by_count.emplace_back(-n, kf);
    std::sort(by_count.begin(), by_count.end());
    for (size_t i = 0; i < by_count.size() && i < static_cast<size_t>(o.tracking.local_keyframes); ++i) {
      local_keyframes.insert(by_count[i].second);
    }
    return PointsOf(local_keyframes);
  }

  // The good map points the keyframes observe, sorted, each once.
  template <typename KeyframeIds>
  std::vector<int> PointsOf(const KeyframeIds& keyframe_ids) const {
    std::vector<int> ids;
    for (int kf : keyframe_ids) {
      for (int pid : keyframes[kf]->point_of_keypoint) {
        if (pid >= 0 && !points[pid].bad) ids.push_back(pid);
      }
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    return ids;
  }

  // Matches map points to keypoints near their projection under T.
  Matches SearchByProjection(const Features& f, const std::vector<int>& ids, const SE3d& T_world_camera,
                             double radius_px) const {
    const SE3d T_camera_world = T_world_camera.Inverse();
    std::vector<std::pair<int, int>> best(f.size(), {o.tracking.max_hamming + 1, -1});  // (distance, point)
    std::vector<int> near;
    for (int pid : ids) {
      const MapPoint& p = points[pid];
      const Eigen::Vector3d p_camera = T_camera_world * p.p_world;
      if (p_camera.z() < o.tracking.min_depth || p_camera.z() > o.tracking.max_depth) continue;
      const std::optional<Eigen::Vector2d> pixel = camera.Project(p_camera);
      if (!pixel || pixel->x() < 0 || pixel->y() < 0 || pixel->x() > camera.width - 1 ||
          pixel->y() > camera.height - 1) {
        continue;
      }
      f.InRadius(*pixel, radius_px * extractor.LevelScale(p.octave), p.octave - 1, p.octave + 1, &near);
      int best_distance = 256, second = 256, best_kp = -1;
      for (int kp : near) {
        const int d = HammingDistance(p.descriptor.data(), f.descriptor(kp));
        if (d < best_distance) {
          second = best_distance;
          best_distance = d;
          best_kp = kp;
        } else if (d < second) {
          second = d;
        }
      }
      if (best_kp < 0 || best_distance > o.tracking.max_hamming ||
          best_distance > o.tracking.match_ratio * second) {
        continue;
      }
      if (best_distance < best[best_kp].first) best[best_kp] = {best_distance, pid};
    }
    Matches matches;
    for (int kp = 0; kp < f.size(); ++kp) {
      if (best[kp].second >= 0) matches.emplace_back(kp, best[kp].second);
    }
    return matches;
  }

  // Motion-only refinement of T_world_camera against fixed map points,
  // `rounds` times, dropping outliers after each; returns the inliers.
  Matches Refine(const Features& f, const Matches& matches, const std::vector<Eigen::Vector3d>& p_world,
                 int rounds, SE3d* T_world_camera) const {
    Matches current = matches;
    std::vector<Eigen::Vector3d> current_points = p_world;
    for (int round = 0; round < rounds; ++round) {
      BaProblem problem;
      problem.T_world_camera = {*T_world_camera};
      problem.pose_fixed = {false};
      problem.p_world = current_points;
      problem.point_fixed.assign(current.size(), true);
      for (size_t i = 0; i < current.size(); ++i) {
        const int kp = current[i].first;
        const float z = f.depth[kp];
        problem.observations.push_back({0, static_cast<int>(i), f.normalized[kp], z, DepthSigma(z),
                                        extractor.LevelScale(f.keypoints[kp].octave)});
      }
      BaSettings settings = ba;
      settings.max_iterations = 10;
      const std::vector<double> chi2 = SolveBundleAdjustment(settings, &problem);
      *T_world_camera = problem.T_world_camera[0];
      Matches kept;
      std::vector<Eigen::Vector3d> kept_points;
      for (size_t i = 0; i < current.size(); ++i) {
        if (IsInlier(problem.observations[i], chi2[i])) {
          kept.push_back(current[i]);
          kept_points.push_back(current_points[i]);
        }
      }
      current = std::move(kept);
      current_points = std::move(kept_points);
    }
    return current;
  }

  // PnP RANSAC on undistorted normalised coordinates (so every distortion
  // model works through the same call); inliers as indices into the input.
  std::optional<SE3d> SolvePnpRansac(const std::vector<Eigen::Vector3d>& p_world,
                                     const std::vector<Eigen::Vector2d>& normalized, const SE3d* guess,
                                     std::vector<int>* inliers) const {
    if (static_cast<int>(p_world.size()) < o.tracking.min_inliers) return std::nullopt;
    std::vector<cv::Point3d> object(p_world.size());
    std::vector<cv::Point2d> image(p_world.size());
    for (size_t i = 0; i < p_world.size(); ++i) {
      object[i] = {p_world[i].x(), p_world[i].y(), p_world[i].z()};
      image[i] = {normalized[i].x(), normalized[i].y()};
    }
    cv::Mat rvec, tvec;
    if (guess) {
      const SE3d T_camera_world = guess->Inverse();
      cv::Mat R;
      cv::eigen2cv(T_camera_world.rotation(), R);
      cv::Rodrigues(R, rvec);
      cv::eigen2cv(T_camera_world.translation(), tvec);
    }
    const bool ok = cv::solvePnPRansac(object, image, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec,
                                       guess != nullptr, o.tracking.ransac_iterations,
                                       static_cast<float>(o.tracking.reprojection_error_px / camera.fx), 0.99,
                                       *inliers, cv::SOLVEPNP_EPNP);
    if (!ok || static_cast<int>(inliers->size()) < o.tracking.min_inliers) return std::nullopt;
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d R_camera_world;
    Eigen::Vector3d t_camera_world;
    cv::cv2eigen(R, R_camera_world);
    cv::cv2eigen(tvec, t_camera_world);
    return SE3d(R_camera_world, t_camera_world).Inverse();
  }

  // PnP RANSAC and refinement of 2D-3D matches with the points' positions;
  // the pose and the inliers when enough survive.
  std::optional<std::pair<SE3d, Matches>> PoseFromMatches(const Features& f, const Matches& matches,
                                                          const std::vector<Eigen::Vector3d>& p_world,
                                                          const SE3d* guess) const {
    std::vector<Eigen::Vector2d> normalized;
    for (const auto& [kp, pid] : matches) normalized.push_back(f.normalized[kp]);
    std::vector<int> ransac_inliers;
    std::optional<SE3d> T = SolvePnpRansac(p_world, normalized, guess, &ransac_inliers);
    if (!T) return std::nullopt;
    Matches inlier_matches;
    std::vector<Eigen::Vector3d> inlier_points;
    for (int i : ransac_inliers) {
      inlier_matches.push_back(matches[i]);
      inlier_points.push_back(p_world[i]);
    }
    // RANSAC removed the outliers already: one round suffices here.
    Matches refined = Refine(f, inlier_matches, inlier_points, 1, &*T);
    if (static_cast<int>(refined.size()) < o.tracking.min_inliers) return std::nullopt;
    return std::make_pair(*T, std::move(refined));
  }

  // Frame-to-local-map tracking from a predicted pose: projection search,
  // PnP RANSAC, refinement, then a second, tighter search with the refined
  // pose for more matches and a last refinement.
  std::optional<std::pair<SE3d, Matches>> TrackLocalMap(const Features& f, const SE3d& predicted) const {
    const std::vector<int> ids = LocalPoints();
    const double r = o.tracking.search_radius_px;
    Matches matches = SearchByProjection(f, ids, predicted, r);
    if (static_cast<int>(matches.size()) < 2 * o.tracking.min_inliers) {
      matches = SearchByProjection(f, ids, predicted, 3.0 * r);
    }
    std::optional<std::pair<SE3d, Matches>> tracked =
        PoseFromMatches(f, matches, PositionsOf(matches), &predicted);
    if (!tracked) return std::nullopt;
    const Matches more = SearchByProjection(f, ids, tracked->first, 0.5 * r);
    if (more.size() <= tracked->second.size()) return tracked;
    const std::vector<Eigen::Vector3d> p_world = PositionsOf(more);
    SE3d T = tracked->first;
    Matches refined = Refine(f, more, p_world, 2, &T);
    if (refined.size() < tracked->second.size()) return tracked;
    return std::make_pair(T, std::move(refined));
  }

  std::vector<Eigen::Vector3d> PositionsOf(const Matches& matches) const {
    std::vector<Eigen::Vector3d> p_world;
    for (const auto& [kp, pid] : matches) p_world.push_back(points[pid].p_world);
    return p_world;
  }

  // A copy of some keyframes' map points, so that matching against them
  // needs no lock.
  struct Landmarks {
    std::vector<int> ids;
    std::vector<Eigen::Vector3d> p_world;
    std::vector<Descriptor> descriptors;
  };

  Landmarks LandmarksOf(const std::vector<int>& keyframe_ids) const {
    Landmarks l;
    for (int pid : PointsOf(keyframe_ids)) {
      l.ids.push_back(pid);
      l.p_world.push_back(points[pid].p_world);
      l.descriptors.push_back(points[pid].descriptor);
    }
    return l;
  }

  // Brute-force descriptor matching of keypoints against landmarks with the
  // ratio test (each landmark taken once), then PnP RANSAC and refinement.
  std::optional<std::pair<SE3d, Matches>> PoseFromLandmarks(const Features& f, const Landmarks& l) const {
    const std::vector<int>& ids = l.ids;
    std::vector<std::pair<int, int>> best_for_point(ids.size(), {257, -1});  // (distance, keypoint)
    for (int kp = 0; kp < f.size(); ++kp) {
      int best = 256, second = 256, best_i = -1;
      for (size_t i = 0; i < ids.size(); ++i) {
        const int d = HammingDistance(l.descriptors[i].data(), f.descriptor(kp));
        if (d < best) {
          second = best;
          best = d;
          best_i = static_cast<int>(i);
        } else if (d < second) {
          second = d;
        }
      }
      if (best_i < 0 || best > o.tracking.max_hamming || best > kDescriptorRatio * second) continue;
      if (best < best_for_point[best_i].first) best_for_point[best_i] = {best, kp};
    }
    std::vector<std::tuple<int, int, size_t>> found;  // (keypoint, point id, landmark index)
    for (size_t i = 0; i < ids.size(); ++i) {
      if (best_for_point[i].second >= 0) found.emplace_back(best_for_point[i].second, ids[i], i);
    }
    std::sort(found.begin(), found.end());
    Matches matches;
    std::vector<Eigen::Vector3d> p_world;
    for (const auto& [kp, pid, i] : found) {
      matches.emplace_back(kp, pid);
      p_world.push_back(l.p_world[i]);
    }
    return PoseFromMatches(f, matches, p_world, nullptr);
  }

  // The keyframe the frame was found at and its pose, by PnP against the
  // points of the reference keyframe (a fast turn that outran the motion
  // prior is found there), then of the place-recognition candidates.
  std::optional<std::pair<int, SE3d>> Relocalize(const Features& f) {
    if (f.size() < o.tracking.min_inliers) return std::nullopt;
    std::vector<int> candidates = {reference};
    {
      std::lock_guard place_lock(place_mutex);
      for (const PlaceCandidate& c : place.Query(f.descriptors, -1, kRelocalizationCandidates)) {
        if (c.keyframe_id != reference) candidates.push_back(c.keyframe_id);
      }
    }
    for (int id : candidates) {
      Landmarks landmarks;
      {
        std::lock_guard lock(mutex);
        landmarks = LandmarksOf({id});
      }
      const std::optional<std::pair<SE3d, Matches>> found = PoseFromLandmarks(f, landmarks);
      if (found && static_cast<int>(found->second.size()) >= kMinRelocalizationInliers) {
        return std::make_pair(id, found->first);
      }
    }
    return std::nullopt;
  }

  // ---- mapping (second thread, or inline) ----

  // The next queued keyframe; `wait` blocks until there is one or the
  // mapping stops (the thread), else an empty queue ends at once (inline).
  std::optional<PendingKeyframe> NextPending(bool wait) {
    std::unique_lock queue_lock(queue_mutex);
    if (wait) queue_cv.wait(queue_lock, [this] { return stop || !pending.empty(); });
    if (pending.empty()) return std::nullopt;
    PendingKeyframe job = std::move(pending.front());
    pending.pop_front();
    return job;
  }

  void MappingLoop() {
    while (std::optional<PendingKeyframe> job = NextPending(/*wait=*/true)) ProcessKeyframe(*job);
  }

  void ProcessPending() {
    while (std::optional<PendingKeyframe> job = NextPending(/*wait=*/false)) ProcessKeyframe(*job);
  }

  void StopMapping() {
    if (!mapper.joinable()) return;
    {
      std::lock_guard queue_lock(queue_mutex);
      stop = true;
    }
    queue_cv.notify_one();
    mapper.join();
  }

  void ProcessKeyframe(const PendingKeyframe& job) {
    const Clock::time_point t0 = Clock::now();
    if (o.local_ba.enabled) LocalBundleAdjustment(job.id);
    const Clock::time_point t1 = Clock::now();
    dense.AddKeyframe(job.id, job.depth, job.rgb, camera);
    cv::Mat descriptors;
    {
      std::lock_guard lock(mutex);
      descriptors = keyframes[job.id]->features.descriptors;
    }
    double optimization_ms = 0.0;
    if (o.loop.enabled) {
      std::vector<PlaceCandidate> candidates;
      {
        std::lock_guard place_lock(place_mutex);
        candidates = place.DetectLoop(descriptors, job.id);
      }
      for (const PlaceCandidate& c : candidates) {
        if (TryCloseLoop(job.id, c.keyframe_id, &optimization_ms)) break;
      }
    }
    {
      std::lock_guard place_lock(place_mutex);
      place.Add(job.id, descriptors);
    }
    const Clock::time_point t2 = Clock::now();
    // Local BA and loop closure have moved keyframes: the live grid takes
    // the new keyframe and re-integrates the moved ones. The dense map is
    // the mapping's alone, so only the poses are read under the lock.
    std::map<int, SE3d> T_world_keyframe;
    {
      std::lock_guard lock(mutex);
      for (const auto& k : keyframes)
        T_world_keyframe.emplace_hint(T_world_keyframe.end(), k->id, k->T_world_camera);
    }
    dense.UpdateLiveGrid(T_world_keyframe, /*floor_z=*/0.0);
    const Clock::time_point t3 = Clock::now();
    std::lock_guard times_lock(times_mutex);
    mapping_times.local_ba.push_back(Ms(t0, t1));
    mapping_times.loop_detection.push_back(Ms(t1, t2) - optimization_ms);
    if (optimization_ms > 0.0) mapping_times.optimization.push_back(optimization_ms);
    mapping_times.live_grid.push_back(Ms(t2, t3));
  }

  void LocalBundleAdjustment(int newest) {
    BaProblem problem;
    std::vector<int> pose_keyframe, point_ids;
    {
      std::lock_guard lock(mutex);
      std::set<int> window;
      for (int id = newest; id >= 0 && static_cast<int>(window.size()) < o.local_ba.window_keyframes; --id) {
        if (keyframes[id]->segment == keyframes[newest]->segment) window.insert(id);
      }
      std::map<int, int> pose_index;
      std::unordered_map<int, int> point_index;
      for (int kf : window) {
        for (int pid : keyframes[kf]->point_of_keypoint) {
          if (pid < 0 || points[pid].bad || point_index.count(pid)) continue;
          point_index.emplace(pid, static_cast<int>(point_ids.size()));
          point_ids.push_back(pid);
        }
      }
      // Every keyframe that sees a window point takes part; those outside
      // the window are fixed and give the gauge.
      std::set<int> involved(window.begin(), window.end());
      for (int pid : point_ids) {
        for (const auto& [kf, kp] : points[pid].observations) involved.insert(kf);
      }
      // Keyframe 0 defines the world and never moves; without outside
      // observers (the first keyframes) the oldest of the window holds still.
      const bool has_outside = involved.size() > window.size();
      for (int kf : involved) {
        pose_index.emplace(kf, static_cast<int>(pose_keyframe.size()));
        pose_keyframe.push_back(kf);
        problem.T_world_camera.push_back(keyframes[kf]->T_world_camera);
        problem.pose_fixed.push_back(kf == 0 || !window.count(kf) || (!has_outside && kf == *window.begin()));
      }
      for (int pid : point_ids) {
        problem.p_world.push_back(points[pid].p_world);
        problem.point_fixed.push_back(false);
        for (const auto& [kf, kp] : points[pid].observations) {
          const Features& f = keyframes[kf]->features;
          const float z = f.depth[kp];
          problem.observations.push_back({pose_index.at(kf), point_index.at(pid), f.normalized[kp], z,
                                          DepthSigma(z), extractor.LevelScale(f.keypoints[kp].octave)});
        }
      }
    }
    if (problem.observations.empty()) return;
    BaSettings settings = ba;
    settings.max_iterations = o.local_ba.max_iterations;
    const std::vector<double> chi2 = SolveBundleAdjustment(settings, &problem);

    std::lock_guard lock(mutex);
    for (size_t i = 0; i < pose_keyframe.size(); ++i) {
      if (!problem.pose_fixed[i]) keyframes[pose_keyframe[i]]->T_world_camera = problem.T_world_camera[i];
    }
    for (size_t i = 0; i < point_ids.size(); ++i) points[point_ids[i]].p_world = problem.p_world[i];
    // Outlier observations leave the map; a point nobody sees any more is bad.
    for (size_t i = 0; i < problem.observations.size(); ++i) {
      const BaObservation& ob = problem.observations[i];
      if (IsInlier(ob, chi2[i])) continue;
      const int pid = point_ids[ob.point];
      const int kf = pose_keyframe[ob.pose];
      MapPoint& p = points[pid];
      auto it = std::find_if(p.observations.begin(), p.observations.end(),
                             [&](const std::pair<int, int>& x) { return x.first == kf; });
      if (it == p.observations.end()) continue;
      keyframes[kf]->point_of_keypoint[it->second] = -1;
      p.observations.erase(it);
      if (p.observations.empty()) p.bad = true;
    }
  }

  // Geometric verification of a place-recognition candidate and, when it
  // holds, the pose graph; false when the loop is not accepted.
  bool TryCloseLoop(int current, int candidate, double* optimization_ms) {
    std::unique_lock lock(mutex);
    // A keyframe's features never change after creation, so the matching
    // runs unlocked on a copy of the candidate's landmarks.
    const Keyframe* kf = keyframes[current].get();
    std::vector<int> neighbours;
    for (int id = std::max(0, candidate - 2); id <= std::min(current - 1, candidate + 2); ++id) {
      if (keyframes[id]->segment == keyframes[candidate]->segment) neighbours.push_back(id);
    }
    const Landmarks landmarks = LandmarksOf(neighbours);
    lock.unlock();
    std::optional<std::pair<SE3d, Matches>> verified = PoseFromLandmarks(kf->features, landmarks);
    if (!verified || static_cast<int>(verified->second.size()) < o.loop.min_inliers) return false;
    lock.lock();
    ++loops_detected;

    const Clock::time_point t0 = Clock::now();
    const SE3d& T_world_loop = verified->first;
    PoseGraphEdge loop_edge;
    loop_edge.from = candidate;
    loop_edge.to = current;
    loop_edge.T_from_to = keyframes[candidate]->T_world_camera.Inverse() * T_world_loop;
    loop_edge.information = EdgeInformation();
    loop_edge.is_loop = true;
    if (!WithinDrift(candidate, current, loop_edge.T_from_to)) {
      ++loops_refused_drift;
      return false;
    }
    // Two look-alike places with other geometry (a room's twin with its
    // furniture moved) pass appearance, PnP and, between segments, motion.
    if (!DepthAgrees(candidate, kf->depth, kKeyframeDepthStride, T_world_loop)) {
      ++loops_refused_depth;
      return false;
    }

    std::map<int, SE3d> T_world_node;
    std::vector<PoseGraphEdge> edges;
    for (const auto& k : keyframes) {
      T_world_node[k->id] = k->T_world_camera;
      if (k->parent < 0) continue;
      PoseGraphEdge e;
      e.from = k->parent;
      e.to = k->id;
      e.T_from_to = keyframes[k->parent]->T_world_camera.Inverse() * k->T_world_camera;
      e.information = EdgeInformation();
      edges.push_back(e);
    }
    for (const auto& [a, b] : joins) {
      PoseGraphEdge e;
      e.from = a;
      e.to = b;
      e.T_from_to = keyframes[a]->T_world_camera.Inverse() * keyframes[b]->T_world_camera;
      e.information = Eigen::Matrix<double, 6, 6>::Identity() * kSegmentJoinInformation;
      edges.push_back(e);
    }
    edges.insert(edges.end(), loops.begin(), loops.end());
    edges.push_back(loop_edge);
    const PoseGraphSummary summary = OptimizePoseGraph(edges, {0}, o.loop.pose_graph, &T_world_node);
    *optimization_ms += Ms(t0, Clock::now());
    const PoseGraphEdgeError& error = summary.edge_errors.back();
    if (!summary.success || error.translation_m > o.loop.max_residual_m ||
        error.rotation_rad > o.loop.max_residual_deg * kRadPerDeg) {
      ++loops_refused_residual;
      return false;
    }
    ++loops_accepted;
    loops.push_back(loop_edge);

    // Points move with their reference keyframe; the keyframe's matched
    // points become the old map's points, so tracking continues on them.
    std::vector<SE3d> correction(keyframes.size());
    for (const auto& k : keyframes) {
      correction[k->id] = T_world_node.at(k->id) * k->T_world_camera.Inverse();
      k->T_world_camera = T_world_node.at(k->id);
    }
    for (MapPoint& p : points) p.p_world = correction[p.ref_keyframe] * p.p_world;
    Keyframe& cur = *keyframes[current];
    for (const auto& [kp, old_pid] : verified->second) {
      const int new_pid = cur.point_of_keypoint[kp];
      if (new_pid == old_pid) continue;
      if (new_pid >= 0)
        Replace(new_pid, old_pid);
      else {
        cur.point_of_keypoint[kp] = old_pid;
        points[old_pid].observations.emplace_back(current, kp);
      }
    }
    const int old_segment = keyframes[candidate]->segment, new_segment = cur.segment;
    if (old_segment != new_segment) {
      for (const auto& k : keyframes) {
        if (k->segment == new_segment) k->segment = old_segment;
      }
      if (segment == new_segment) segment = old_segment;
    }
    return true;
  }

  // Whether a loop within one segment corrects the odometry by no more than
  // it can have drifted over the path between the two keyframes. Repeated
  // furniture and textures in other rooms pass geometric verification, and
  // in a long graph such a loop's own residual after optimisation is small
  // (the error spreads over hundreds of odometry edges), so the check comes
  // before the optimisation. Loops between segments are exempt: their
  // relation is unknown.
  bool WithinDrift(int candidate, int current, const SE3d& T_candidate_current) const {
    if (keyframes[candidate]->segment != keyframes[current]->segment) {
      return PlausibleJoin(candidate, current, T_candidate_current);
    }
    const double path_m = PathLength(candidate, current, keyframes[current]->segment);
    const SE3d correction =
        (keyframes[candidate]->T_world_camera.Inverse() * keyframes[current]->T_world_camera).Inverse() *
        T_candidate_current;
    return correction.translation().norm() <= o.loop.max_drift_m + o.loop.max_drift_ratio * path_m &&
           RotationAngle(correction.rotation()) <=
               (o.loop.max_drift_deg + o.loop.max_drift_deg_per_m * path_m) * kRadPerDeg;
  }

  // The path between two keyframes through the keyframes of one segment, m.
  double PathLength(int from, int to, int segment_id) const {
    double path_m = 0.0;
    const Keyframe* previous_kf = nullptr;
    for (int id = std::min(from, to); id <= std::max(from, to); ++id) {
      const Keyframe* k = keyframes[id].get();
      if (k->segment != segment_id) continue;
      if (previous_kf)
        path_m += (k->T_world_camera.translation() - previous_kf->T_world_camera.translation()).norm();
      previous_kf = k;
    }
    return path_m;
  }

  // A loop between two segments joins them; it is taken only where the
  // camera could have been. The current segment started at the last tracked
  // pose of the candidate's segment, `gap` seconds after it: the loop may put
  // that start at most max_speed_mps * gap away from there, plus the drift
  // allowed over the paths from the candidate to the loss and from the
  // segment's start to the current keyframe. Repeated places (two identical
  // rooms) pass appearance and geometry; they fail this.
  bool PlausibleJoin(int candidate, int current, const SE3d& T_candidate_current) const {
    const int from_segment = keyframes[candidate]->segment, to_segment = keyframes[current]->segment;
    for (const auto& [a, b] : joins) {
      if (keyframes[a]->segment != from_segment || keyframes[b]->segment != to_segment) continue;
      const SE3d& T_world_b = keyframes[b]->T_world_camera;
      const SE3d& T_world_current = keyframes[current]->T_world_camera;
      // Where the loop puts the segment's first keyframe, in the candidate segment's frame.
      const SE3d T_world_b_loop = keyframes[candidate]->T_world_camera * T_candidate_current *
                                  (T_world_b.Inverse() * T_world_current).Inverse();
      const double path_m = PathLength(candidate, a, from_segment) + PathLength(b, current, to_segment);
      const double gap_s = join_gaps.count(b) ? join_gaps.at(b) : 0.0;
      const double allowed_m =
          o.tracking.max_speed_mps * gap_s + o.loop.max_drift_m + o.loop.max_drift_ratio * path_m;
      // b was placed at the last tracked pose, in the same world coordinates.
      return (T_world_b.Inverse() * T_world_b_loop).translation().norm() <= allowed_m;
    }
    return true;  // segments joined through others: their relation is unknown here
  }

  // Map point `from` is a duplicate of `to`: its observations move over.
  void Replace(int from, int to) {
    MapPoint& a = points[from];
    MapPoint& b = points[to];
    for (const auto& [kf, kp] : a.observations) {
      const bool seen = std::any_of(b.observations.begin(), b.observations.end(),
                                    [&](const std::pair<int, int>& x) { return x.first == kf; });
      keyframes[kf]->point_of_keypoint[kp] = seen ? -1 : to;
      if (!seen) b.observations.emplace_back(kf, kp);
    }
    a.observations.clear();
    a.bad = true;
  }

  SlamSummary Finish() {
    StopMapping();
    ProcessPending();
    std::lock_guard lock(mutex);
    SlamSummary s;
    s.frames = frames_seen;
    s.tracked_frames = static_cast<int>(frames.size());
    for (const FrameRecord& r : frames) {
      s.trajectory.push_back({r.t_ns, keyframes[r.ref_keyframe]->T_world_camera * r.T_ref_camera});
    }
    std::set<int> segments;
    for (const auto& k : keyframes) {
      s.keyframes.push_back({k->id, k->t_ns, k->T_world_camera, k->segment});
      segments.insert(k->segment);
    }
    s.segments = static_cast<int>(segments.size());
    s.relocalizations = relocalizations;
    s.bridged_frames = bridged_frames;
    s.dense_frames = dense_frames;
    s.loops_detected = loops_detected;
    s.loops_accepted = loops_accepted;
    s.loops_refused_drift = loops_refused_drift;
    s.loops_refused_residual = loops_refused_residual;
    s.loops_refused_depth = loops_refused_depth;
    s.relocalizations_refused_motion = relocalizations_refused_motion;
    s.relocalizations_refused_depth = relocalizations_refused_depth;
    s.map_points = static_cast<int>(
        std::count_if(points.begin(), points.end(), [](const MapPoint& p) { return !p.bad; }));
    s.times = times;
    s.times.local_ba = mapping_times.local_ba;
    s.times.loop_detection = mapping_times.loop_detection;
    s.times.optimization = mapping_times.optimization;
    s.times.live_grid = mapping_times.live_grid;
    for (const auto& k : keyframes) final_poses[k->id] = k->T_world_camera;
    if (2 * s.tracked_frames < s.frames) {
      // The most common reason; ties go to the first in this order.
      int best = 0;
      for (const char* reason : {"image too dark", "no features", "no valid depth",
                                 "depth out of range for the sensor's minimum", "too few feature matches"}) {
        const auto it = lost_reasons.find(reason);
        if (it != lost_reasons.end() && it->second > best) {
          best = it->second;
          s.lost_reason = reason;
        }
      }
    }
    return s;
  }

  std::vector<SlamKeyframeFeatures> KeyframeFeatures() {
    std::lock_guard lock(mutex);
    std::vector<SlamKeyframeFeatures> out;
    out.reserve(keyframes.size());
    for (const auto& k : keyframes) {
      SlamKeyframeFeatures kf;
      kf.id = k->id;
      kf.t_ns = k->t_ns;
      kf.segment = k->segment;
      kf.T_world_camera = k->T_world_camera;
      const Features& f = k->features;
      const SE3d T_camera_world = k->T_world_camera.Inverse();
      kf.descriptors = f.descriptors.clone();
      kf.normalized = f.normalized;
      for (int i = 0; i < f.size(); ++i) {
        kf.pixels.emplace_back(f.keypoints[i].pt.x, f.keypoints[i].pt.y);
        kf.octaves.push_back(f.keypoints[i].octave);
        const int pid = k->point_of_keypoint[i];
        if (pid >= 0 && !points[pid].bad) {
          kf.p_camera.push_back(T_camera_world * points[pid].p_world);
          kf.has_point.push_back(1);
        } else if (f.depth[i] > 0.0f) {
          kf.p_camera.push_back(f.depth[i] * f.normalized[i].homogeneous());
          kf.has_point.push_back(1);
        } else {
          kf.p_camera.push_back(Eigen::Vector3d::Zero());
          kf.has_point.push_back(0);
        }
      }
      out.push_back(std::move(kf));
    }
    return out;
  }

  CameraModel camera;
  SlamOptions o;
  FeatureExtractor extractor;
  BaSettings ba;
  SE3d T_world_camera0;

  // Map state, guarded by `mutex`.
  std::mutex mutex;
  std::vector<std::unique_ptr<Keyframe>> keyframes;  // id = index
  std::deque<MapPoint> points;                       // id = index
  std::vector<FrameRecord> frames;
  std::vector<PoseGraphEdge> loops;
  std::vector<std::pair<int, int>> joins;  // (last keyframe of a segment, first of the next)
  std::map<int, double> join_gaps;         // first keyframe of a segment -> s since the last tracked frame
  int loops_detected = 0, loops_accepted = 0, loops_refused_drift = 0, loops_refused_residual = 0,
      loops_refused_depth = 0;

  // Tracking state (tracking thread; read under `mutex` by relocalisation).
  TrackingState state = TrackingState::kNotInitialized;
  FrameRecord last;
  SE3d velocity;                // T_last_current of the last two tracked frames
  double velocity_dt = 0.0;     // s between them
  std::vector<size_t> bridged;  // indices into `frames` of the bridged frames since the last tracked one
  int bridged_frames = 0;
  double depth_scale = 1.0;  // depth_scale_correction: map depth per measured depth
  // The dense fallback: the last keyframe's images (its pyramids are built
  // when the fallback first runs against it).
  DenseOdometry dense_odometry;
  int dense_reference_id = -1;
  ImageRgb8 dense_reference_rgb;
  ImageF32 dense_reference_depth;
  int dense_frames = 0;
  int reference = 0;
  int frames_since_keyframe = 0;
  int ref_best_tracked = 0;
  int lost_attempts = 0;
  bool force_keyframe = false;
  Landmarks previous;  // the last tracked frame's keypoints with depth
  int segment = 0;
  int relocalizations = 0;
  int relocalizations_refused_motion = 0, relocalizations_refused_depth = 0;
  // The relocalised frames in a row so far (relocalization_frames), the last of them.
  struct RelocalizationStreak {
    int frames = 0;
    int64_t t_ns = 0;
    SE3d T_world_camera;
  } streak;
  int frames_seen = 0;
  int64_t last_t_ns = 0;
  SlamStageTimes times;                                            // features and tracking
  double closest_depth = std::numeric_limits<double>::infinity();  // of any keypoint so far, m
  std::map<std::string, int> lost_reasons;                         // untracked frames by reason

  // Place recognition (mapping thread adds, tracking queries).
  std::mutex place_mutex;
  PlaceDatabase place;

  // Mapping thread.
  DenseMap dense;
  std::mutex queue_mutex;
  std::condition_variable queue_cv;
  std::deque<PendingKeyframe> pending;
  bool stop = false;
  std::thread mapper;
  std::mutex times_mutex;
  SlamStageTimes mapping_times;  // local BA, loop detection, optimisation, live grid

  std::map<int, SE3d> final_poses;  // set by Finish for the dense outputs
};

SlamSystem::SlamSystem(const CameraModel& camera, const SlamOptions& options, double camera_height_m) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("slam options: " + why);
  if (!camera.IsValid(&why)) throw InputError("slam camera: " + why);
  impl_ = std::make_unique<Impl>(camera, options, camera_height_m);
}

SlamSystem::~SlamSystem() = default;

TrackResult SlamSystem::Track(int64_t t_ns, const ImageRgb8& rgb, const ImageF32& depth_z_m) {
  return impl_->Track(t_ns, rgb, depth_z_m);
}

SlamSummary SlamSystem::Finish() { return impl_->Finish(); }

PlyData SlamSystem::BuildMap() const { return impl_->dense.BuildCloud(impl_->final_poses); }

OccupancyGrid SlamSystem::BuildGrid(double floor_z) const {
  return impl_->dense.BuildGrid(impl_->final_poses, floor_z);
}

std::vector<SlamKeyframeFeatures> SlamSystem::KeyframeFeatures() const { return impl_->KeyframeFeatures(); }

std::shared_ptr<const OccupancyGrid> SlamSystem::LiveGrid() const { return impl_->dense.LiveGrid(); }

}  // namespace simslam
