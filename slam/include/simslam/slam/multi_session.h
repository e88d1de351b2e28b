// Multi-session mapping: what a finished SLAM session keeps so that another
// session can find it again (SessionMap: each keyframe's ORB features, their
// 3D points and a half-resolution RGB-D image, saved in the run folder), and
// the merge of two sessions that know nothing of each other's frame:
// inter-session place recognition (the bag of binary words), geometric
// verification (PnP RANSAC, dense point-to-plane ICP that must agree with
// it, consistency over several keyframe matches) and one pose graph over
// both sessions' keyframes (docs/slam.md, "Multi-session").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/grid.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/core/pose.h"
#include "simslam/core/tum.h"
#include "simslam/slam/dense_map.h"
#include "simslam/slam/place_recognition.h"
#include "simslam/slam/pose_graph.h"
#include "simslam/slam/slam.h"

namespace simslam {

struct SessionKeyframe {
  int id = 0;  // the session's SlamKeyframe::id
  int64_t t_ns = 0;
  SE3d T_session_camera;  // the session's final keyframe pose
  int segment = 0;
  // Per keypoint: undistorted normalised coordinates (x/z, y/z) and the
  // camera-frame point from the frame's depth (z = 0 where it had none).
  std::vector<Eigen::Vector2f> normalized;
  std::vector<Eigen::Vector3f> p_camera;
  cv::Mat descriptors;  // CV_8U, one 32-byte ORB row per keypoint
  // Every second pixel of every second row of the frame (SessionMap::
  // HalfCamera): depth_z in metres (0 = none) and sRGB, for the dense check
  // and the merged map.
  ImageF32 depth;
  ImageRgb8 rgb;
};

struct SessionMap {
  CameraModel camera;                      // the sequence's, full resolution
  double floor_z = 0.0;                    // the floor's height in the session's frame (the grid's)
  std::vector<SessionKeyframe> keyframes;  // id order

  // The intrinsics of the keyframes' half-resolution images.
  CameraModel HalfCamera() const;
};

// Collects a session's keyframes while it runs: give it each frame the SLAM
// made a keyframe (TrackResult::keyframe), the images the SLAM was given.
// Memory stays flat however long the run: each keyframe goes to a spool
// file in spool_dir (unlinked at once, so it never outlives the recorder).
// Throws InputError when the spool cannot be written (a full disk).
class SessionRecorder {
 public:
  SessionRecorder(const CameraModel& camera, const SlamOptions& options, const std::string& spool_dir);
  ~SessionRecorder();
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  void AddKeyframeFrame(int64_t t_ns, const ImageRgb8& rgb, const ImageF32& depth_z_m);
  // Writes the session map (as WriteSessionMap) of the keyframes that
  // survived to the end (matched by timestamp; culled ones are dropped)
  // under their final poses, a keyframe at a time from the spool.
  void Write(const std::string& path, const std::vector<SlamKeyframe>& keyframes, double floor_z);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// RUN/session_map.bin: a little-endian binary with a magic and version;
// written atomically. Read throws InputError naming the file on anything
// that is not a complete session map of this version.
void WriteSessionMap(const std::string& path, const SessionMap& map);
SessionMap ReadSessionMap(const std::string& path);

struct MergeOptions {
  PlaceRecognitionOptions place;
  // First-session keyframes proposed per second-session keyframe, and the
  // least tf-idf similarity worth verifying.
  int candidates_per_query = 4;
  double min_place_score = 0.02;
  // Descriptor matching: nearest neighbour under this Hamming distance and
  // this ratio to the second nearest (Lowe's test; ORB-SLAM uses 0.7-0.9).
  int max_hamming = 64;
  double ratio = 0.8;
  // PnP RANSAC of the second keyframe's keypoints against the first's 3D
  // points: reprojection threshold, iterations, and ORB-SLAM's
  // relocalisation support (50 inliers: a loop with fewer is too often an
  // aliased place).
  double pnp_reprojection_px = 3.0;
  int pnp_iterations = 300;
  int min_pnp_inliers = 40;
  // Dense check: point-to-plane ICP of the second keyframe's depth against
  // the first's, from the PnP pose. It must agree with PnP (correction under
  // the limits), fit (inlier RMS), and see the same surfaces (the fraction
  // of the second's points that land on the first's depth within the
  // final distance, of those that project into its image).
  int icp_iterations = 15;
  double icp_start_distance_m = 0.10;  // association gate, halved twice
  double icp_final_distance_m = 0.03;
  double icp_max_rms_m = 0.015;
  double icp_min_overlap = 0.6;
  double icp_max_correction_m = 0.10;
  double icp_max_correction_deg = 5.0;
  // Consistency: verified matches whose session transforms agree within
  // these (moved points at the keyframes' positions, and rotation) form a
  // group; the largest must have this many matches over at least two
  // second-session keyframes, and a rival group at least half its size
  // makes the merge ambiguous (refused).
  int min_consistent_matches = 3;
  double consistency_m = 0.10;
  double consistency_deg = 3.0;
  // Pose graph: odometry between consecutive keyframes of a session (their
  // final relative poses), inter-session edges from the ICP; standard
  // deviations in m and deg.
  double odometry_sigma_m = 0.01;
  double odometry_sigma_deg = 0.5;
  double inter_sigma_m = 0.02;
  double inter_sigma_deg = 1.0;
  PoseGraphOptions graph;
  uint64_t seed = 1;  // PnP RANSAC's sampling

  bool IsValid(std::string* why) const;
};

struct InterSessionMatch {
  int first_id = -1;  // keyframe ids of each session
  int second_id = -1;
  double place_score = 0.0;
  int pnp_inliers = 0;
  double icp_rms_m = 0.0;
  double icp_overlap = 0.0;
  SE3d T_first_second;  // the session transform this match alone implies
};

struct MergeResult {
  bool merged = false;
  std::string reason;  // why not merged (empty when merged)
  // Maps second-session points into the first session's frame: the rigid
  // fit of the second's keyframes after the pose graph.
  SE3d T_first_second;
  int queries = 0;                            // second-session keyframes queried
  int candidates = 0;                         // keyframe pairs proposed by place recognition
  int verified = 0;                           // that passed PnP and the dense check
  std::vector<InterSessionMatch> consistent;  // the accepted group (the inter-session edges)
  // After the pose graph, in the first session's frame, by keyframe id.
  std::map<int, SE3d> T_first_keyframe_first;
  std::map<int, SE3d> T_first_keyframe_second;
};

// Throws InputError for options that fail IsValid. Deterministic.
MergeResult MergeSessions(const SessionMap& first, const SessionMap& second, const MergeOptions& options);

// A session's trajectory moved as its nearest keyframe (in time) moved from
// `session` poses to `merged` ones.
std::vector<StampedPose> MoveTrajectory(const std::vector<StampedPose>& trajectory, const SessionMap& session,
                                        const std::map<int, SE3d>& T_merged_keyframe);

// The merged dense cloud and grid (floor of the first session) under the
// merged poses, from both sessions' half-resolution keyframe images.
struct MergedMap {
  PlyData cloud;
  OccupancyGrid grid;
};
MergedMap BuildMergedMap(const SessionMap& first, const SessionMap& second, const MergeResult& merge,
                         const DenseMapOptions& map_options);

}  // namespace simslam
