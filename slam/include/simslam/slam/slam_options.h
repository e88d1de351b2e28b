// Every parameter of the RGB-D SLAM, grouped by stage, with the defaults of
// configs/slam/default.yaml, and the YAML loader.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "simslam/core/config.h"
#include "simslam/slam/dense_map.h"
#include "simslam/slam/place_recognition.h"
#include "simslam/slam/pose_graph.h"

namespace simslam {

struct FeatureOptions {
  int num_features = 1000;    // ORB keypoints kept per frame (ORB-SLAM2's TUM setting)
  int num_levels = 8;         // pyramid levels
  double scale_factor = 1.2;  // between pyramid levels
  int fast_threshold = 12;    // FAST corner threshold; low so dim rendered rooms still give corners
  // A frame with fewer than num_features corners is detected again at this
  // threshold (ORB-SLAM's minThFAST): plain walls still give a few.
  int min_fast_threshold = 5;
  // Keypoints are spread over a grid of cells of this size (px) so that a
  // textured poster does not take all the features.
  int grid_cell_px = 40;

  bool IsValid(std::string* why) const;
};

struct TrackingOptions {
  double reprojection_error_px = 2.0;  // PnP RANSAC and inlier threshold
  int min_inliers = 20;                // fewer after refinement = lost
  int ransac_iterations = 100;
  double search_radius_px = 12.0;  // around each projected map point (scaled by pyramid level)
  int max_hamming = 60;            // of 256 bits; above this a descriptor pair is no match
  double match_ratio = 0.85;       // best / second-best distance in the search window
  int local_keyframes = 8;         // latest keyframes whose points form the local map
  double min_depth = 0.1;          // m; keypoint depth outside [min, max] is not used
  double max_depth = 6.0;
  // Standard deviation of measured depth, sigma(z) = depth_sigma_m +
  // depth_sigma_growth * (z - 0.4 m)^2, which weighs the depth residual
  // against the reprojection residual. The default is the Kinect v1 axial
  // noise of Nguyen, Izadi and Lovell (2012). ORB-SLAM2's virtual stereo
  // (bf = fx * 8 cm) would weigh depth ~30x less at 320x240, which costs
  // exact depth most of its value.
  double depth_sigma_m = 0.0012;
  double depth_sigma_growth = 0.0019;
  // Relocalisation: frames with features that try to relocalise against the
  // keyframes before a new map segment is started.
  int relocalization_attempts = 5;
  // A relocalisation (or the segment join it makes) is taken once this many
  // frames in a row have found poses that follow each other at a plausible
  // speed, each passing the motion check and agreeing with the found
  // keyframe's depth: one match in a repeated place is not enough.
  int relocalization_frames = 3;
  // A tracked pose that implies moving faster than this since the last
  // tracked frame is rejected (tracking is lost): hand-held cameras and
  // indoor robots stay well below 3 m/s and 360 deg/s.
  double max_speed_mps = 3.0;
  double max_angular_speed_dps = 360.0;
  // A frame that cannot be tracked (a close wall with no depth and little
  // texture, a dropout) within this long of the last tracked frame is
  // bridged: the local map is still searched from the constant-velocity
  // prediction, the frame gets the predicted pose, and once tracking is back
  // the bridged frames are put on the path between. No new map segment
  // starts within it. 1 s covers the short gaps a robot or a hand-held
  // camera meets without trusting the motion model for long.
  double max_bridge_s = 1.0;
  // A frame with too few feature inliers is aligned densely (depth ICP and
  // image intensities, OpenCV rgbd's RgbdICPOdometry) against the last
  // keyframe before it counts as lost: plain walls keep the map going.
  bool dense_fallback = true;

  bool IsValid(std::string* why) const;
};

struct KeyframeOptions {
  // A new keyframe when the tracked points fall below this fraction of the
  // reference keyframe's, or below min_tracked, or the camera moved this far.
  double min_tracked_ratio = 0.7;
  int min_tracked = 120;
  double max_translation_m = 0.3;
  double max_rotation_deg = 20.0;
  int max_frames = 30;  // at most this many frames between keyframes

  bool IsValid(std::string* why) const;
};

struct LocalBaOptions {
  bool enabled = true;
  int window_keyframes = 6;  // optimised; the keyframes that also see their points are fixed
  int max_iterations = 8;
  double huber_px = 2.45;  // sqrt(chi2(2 dof, 95%)) in pixels, as ORB-SLAM
  // On a second thread, so tracking never waits for it; off makes runs
  // bit-reproducible (the test of determinism runs it inline).
  bool threaded = true;

  bool IsValid(std::string* why) const;
};

struct LoopOptions {
  bool enabled = true;
  PlaceRecognitionOptions place;
  int min_inliers = 40;  // PnP RANSAC inliers to accept a candidate geometrically
  // A loop whose own edge error after the pose graph exceeds these is
  // rejected (the graph is restored): it did not fit the rest.
  double max_residual_m = 0.10;
  double max_residual_deg = 5.0;
  // A loop in one map segment may correct the odometry by at most
  // max_drift_m + max_drift_ratio * (path length between the keyframes),
  // and max_drift_deg + max_drift_deg_per_m * (that length): RGB-D odometry
  // drifts ~1 % and ~0.5 deg/m, so wrong loops (another room with the same
  // furniture) that ask for metres are refused.
  double max_drift_m = 0.10;
  double max_drift_ratio = 0.05;
  double max_drift_deg = 3.0;
  double max_drift_deg_per_m = 1.0;
  PoseGraphOptions pose_graph;

  bool IsValid(std::string* why) const;
};

struct SlamOptions {
  FeatureOptions features;
  TrackingOptions tracking;
  KeyframeOptions keyframes;
  LocalBaOptions local_ba;
  LoopOptions loop;
  DenseMapOptions map;
  // Byte-identical trajectories and maps for the same input on any number
  // of threads: the mapping (local BA, dense map, loop closure) runs inline
  // after each keyframe, as with local_ba.threaded = false, whatever that
  // says. Off by default: the mapping thread keeps tracking from waiting.
  bool deterministic = false;
  // For depth that is consistent only up to a scale that drifts (a
  // monocular network): at each keyframe, the incoming depth is multiplied
  // by the median ratio of the tracked map points' depths to the frame's
  // depth at those keypoints, so new points agree with the map. Off for
  // sensor depth, whose scale is right.
  bool depth_scale_correction = false;

  // Whether the mapping runs on its own thread.
  bool MappingThreaded() const { return local_ba.threaded && !deterministic; }

  bool IsValid(std::string* why) const;
};

// Reads the sections features, tracking, keyframes, local_ba, loop (with
// place_recognition and pose_graph) and map, and the top-level switches
// deterministic and depth_scale_correction; absent keys keep their
// defaults, unknown keys are an InputError "file:line: key: problem".
SlamOptions ParseSlamOptions(const ConfigNode& root);
// Every option by its YAML key, as run.json records them.
nlohmann::json SlamOptionsJson(const SlamOptions& options);

}  // namespace simslam
