// Dense RGB-D alignment of a frame against the last keyframe, the tracking
// fallback when features give too few inliers (a plain wall): OpenCV
// contrib's RgbdICPOdometry, a coarse-to-fine point-to-plane ICP with a
// photometric term, then a depth-agreement check of the result.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/rgbd.hpp>
#include <optional>

#include "simslam/core/camera.h"
#include "simslam/core/image.h"
#include "simslam/core/pose.h"

namespace simslam::slam_internal {

struct DenseAlignment {
  SE3d T_keyframe_camera;
  // Of the frame's sampled pixels with depth that land on the keyframe's
  // depth, the fraction within the agreement tolerance.
  double agreement = 0.0;
  int compared = 0;  // pixels compared
};

// Every `stride`-th pixel of a depth image in each direction (CV_32F), what
// a keyframe keeps for the depth check of a relocalisation.
cv::Mat SampleDepth(const ImageF32& depth_z_m, int stride);

// The depth agreement of a frame with a keyframe under a pose: of the
// frame's pixels with depth in [min, max] (every 4th in each direction, of
// its depth sampled every `stride`-th) that land on the keyframe's depth
// (sampled every `keyframe_stride`-th pixel), the fraction whose depth there
// is within 3 % + 1 cm of the keyframe's, or within 3 standard deviations of
// the depth noise sigma(z) = sigma_m + sigma_growth (z - 0.4)^2 where that is
// wider (a network's depth).
DenseAlignment DepthAgreement(const CameraModel& camera, const cv::Mat& depth_z_m, int stride,
                              const cv::Mat& keyframe_depth, int keyframe_stride,
                              const SE3d& T_keyframe_camera, double min_depth, double max_depth,
                              double sigma_m = 0.0, double sigma_growth = 0.0);

class DenseOdometry {
 public:
  // min/max depth in metres: pixels outside are not used.
  DenseOdometry(const CameraModel& camera, double min_depth, double max_depth);
  ~DenseOdometry();
  DenseOdometry(const DenseOdometry&) = delete;
  DenseOdometry& operator=(const DenseOdometry&) = delete;

  // The keyframe the next Align calls run against (its pyramids are built here, once).
  void SetKeyframe(int keyframe_id, const ImageRgb8& rgb, const ImageF32& depth_z_m);
  int keyframe_id() const { return keyframe_id_; }
  // The frame's pose in the keyframe, from a guess; nullopt when the
  // alignment fails or its depth does not agree with the keyframe's.
  std::optional<DenseAlignment> Align(const ImageRgb8& rgb, const ImageF32& depth_z_m,
                                      const SE3d& T_keyframe_camera_guess);
  // The depth agreement of the frame with the keyframe under a pose (also the
  // re-join check of a relocalisation).
  DenseAlignment Agreement(const ImageF32& depth_z_m, const SE3d& T_keyframe_camera) const;

 private:
  CameraModel camera_;
  double min_depth_, max_depth_;
  cv::Ptr<cv::rgbd::RgbdICPOdometry> odometry_;
  cv::Ptr<cv::rgbd::OdometryFrame> keyframe_;
  cv::Mat keyframe_depth_;
  int keyframe_id_ = -1;
};

}  // namespace simslam::slam_internal
