// Bundle adjustment with Ceres on plain arrays: reprojection residuals in
// pixels over the keypoint's scale plus, where the keypoint has depth, the
// depth residual over the depth's standard deviation, under a Huber loss. One pose and fixed points is the
// motion-only refinement of tracking; a window of keyframes is local BA.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "simslam/core/pose.h"

namespace simslam::slam_internal {

struct BaObservation {
  int pose = 0;                // index into BaProblem::T_world_camera
  int point = 0;               // index into BaProblem::p_world
  Eigen::Vector2d normalized;  // undistorted x/z, y/z of the keypoint
  double depth = 0.0;          // measured depth_z in metres; 0 = no depth
  double depth_sigma = 1.0;    // its standard deviation in metres
  double sigma = 1.0;          // keypoint scale (pyramid level) in pixels
};

struct BaProblem {
  std::vector<SE3d> T_world_camera;
  std::vector<bool> pose_fixed;
  std::vector<Eigen::Vector3d> p_world;
  std::vector<bool> point_fixed;
  std::vector<BaObservation> observations;
};

struct BaSettings {
  double fx = 1.0, fy = 1.0;  // normalised -> pixel scale of the residuals
  double huber_px = 2.45;
  int max_iterations = 10;
};

// The chi-square thresholds (95 %) that separate inliers after a solve, for
// observations without and with depth.
constexpr double kChi2Mono = 5.991;
constexpr double kChi2Depth = 7.815;

// Solves in place; returns each observation's squared whitened residual
// (reprojection px^2 / sigma^2 + depth m^2 / depth_sigma^2) at the solution.
std::vector<double> SolveBundleAdjustment(const BaSettings& settings, BaProblem* problem);
// The same squared residuals without solving.
std::vector<double> ObservationChi2(const BaSettings& settings, const BaProblem& problem);
// Whether observation i is an inlier given its chi-square.
inline bool IsInlier(const BaObservation& o, double chi2) {
  return chi2 < (o.depth > 0.0 ? kChi2Depth : kChi2Mono);
}

}  // namespace simslam::slam_internal
