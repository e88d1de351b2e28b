// Dense RGB-D alignment against a keyframe (see dense_odometry.h).
#include "dense_odometry.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "simslam/core/cv_view.h"

namespace simslam::slam_internal {
namespace {

// Pyramid levels, coarse last, and ICP iterations on each: three levels of
// few iterations keep a 640x480 alignment near 10 ms on one core.
const std::vector<int> kIterations = {4, 5, 6};
// Correspondences whose depths differ by more than this are not used (m).
constexpr float kMaxDepthDiff = 0.07f;
// Part of the pixels the ICP samples (OpenCV draws them with a fixed seed).
constexpr float kPointsPart = 0.07f;
// Depth agreement: a pixel agrees when the keyframe's depth where it lands is
// within this fraction of its depth plus this offset.
constexpr double kAgreementRatio = 0.03;
constexpr double kAgreementOffsetM = 0.01;
constexpr int kAgreementStride = 4;  // pixels sampled in each direction
// ... or within this many standard deviations of the depth noise, if wider.
constexpr double kAgreementSigmas = 3.0;

cv::Mat Grey(const ImageRgb8& rgb) {
  const cv::Mat view = CvView(rgb);
  cv::Mat grey;
  cv::cvtColor(view, grey, cv::COLOR_RGB2GRAY);
  return grey;
}

}  // namespace

DenseOdometry::DenseOdometry(const CameraModel& camera, double min_depth, double max_depth)
    : camera_(camera), min_depth_(min_depth), max_depth_(max_depth) {
  const cv::Mat K = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  odometry_ =
      cv::rgbd::RgbdICPOdometry::create(K, static_cast<float>(min_depth), static_cast<float>(max_depth),
                                        kMaxDepthDiff, kPointsPart, kIterations);
}

DenseOdometry::~DenseOdometry() = default;

void DenseOdometry::SetKeyframe(int keyframe_id, const ImageRgb8& rgb, const ImageF32& depth_z_m) {
  keyframe_depth_ = CvView(depth_z_m).clone();
  keyframe_ = cv::rgbd::OdometryFrame::create(Grey(rgb), keyframe_depth_);
  odometry_->prepareFrameCache(keyframe_, cv::rgbd::OdometryFrame::CACHE_DST);
  keyframe_id_ = keyframe_id;
}

std::optional<DenseAlignment> DenseOdometry::Align(const ImageRgb8& rgb, const ImageF32& depth_z_m,
                                                   const SE3d& T_keyframe_camera_guess) {
  if (!keyframe_) return std::nullopt;
  cv::Ptr<cv::rgbd::OdometryFrame> frame =
      cv::rgbd::OdometryFrame::create(Grey(rgb), CvView(depth_z_m).clone());
  cv::Mat init;
  cv::eigen2cv(Eigen::Matrix4d(T_keyframe_camera_guess.Matrix()), init);
  cv::Mat Rt;
  // Rt takes source (this frame) points to the destination (the keyframe).
  if (!odometry_->compute(frame, keyframe_, Rt, init)) {
    return std::nullopt;
  }
  Eigen::Matrix4d T;
  cv::cv2eigen(Rt, T);
  const DenseAlignment a = Agreement(depth_z_m, SE3d::FromMatrix(T));
  return a;
}

DenseAlignment DenseOdometry::Agreement(const ImageF32& depth_z_m, const SE3d& T_keyframe_camera) const {
  if (keyframe_depth_.empty()) return {T_keyframe_camera, 0.0, 0};
  return DepthAgreement(camera_, CvView(depth_z_m), 1, keyframe_depth_, 1, T_keyframe_camera, min_depth_,
                        max_depth_);
}

cv::Mat SampleDepth(const ImageF32& depth_z_m, int stride) {
  cv::Mat sampled((depth_z_m.height + stride - 1) / stride, (depth_z_m.width + stride - 1) / stride,
                  CV_32FC1);
  for (int v = 0; v < sampled.rows; ++v) {
    for (int u = 0; u < sampled.cols; ++u) {
      sampled.at<float>(v, u) =
          depth_z_m.data[static_cast<size_t>(v * stride) * depth_z_m.width + u * stride];
    }
  }
  return sampled;
}

DenseAlignment DepthAgreement(const CameraModel& camera, const cv::Mat& depth_z_m, int stride,
                              const cv::Mat& keyframe_depth, int keyframe_stride,
                              const SE3d& T_keyframe_camera, double min_depth, double max_depth,
                              double sigma_m, double sigma_growth) {
  DenseAlignment a;
  a.T_keyframe_camera = T_keyframe_camera;
  int agree = 0;
  const int step = std::max(1, kAgreementStride / stride);
  for (int row = 0; row < depth_z_m.rows; row += step) {
    for (int col = 0; col < depth_z_m.cols; col += step) {
      const float z = depth_z_m.at<float>(row, col);
      if (!(z >= min_depth && z <= max_depth)) continue;
      const double u = col * stride, v = row * stride;
      const Eigen::Vector3d p_camera((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z);
      const Eigen::Vector3d p_keyframe = T_keyframe_camera * p_camera;
      if (p_keyframe.z() < min_depth) continue;
      const int ku = static_cast<int>(
          std::lround((camera.fx * p_keyframe.x() / p_keyframe.z() + camera.cx) / keyframe_stride));
      const int kv = static_cast<int>(
          std::lround((camera.fy * p_keyframe.y() / p_keyframe.z() + camera.cy) / keyframe_stride));
      if (ku < 0 || kv < 0 || ku >= keyframe_depth.cols || kv >= keyframe_depth.rows) continue;
      const float zk = keyframe_depth.at<float>(kv, ku);
      if (!(zk >= min_depth && zk <= max_depth)) continue;
      ++a.compared;
      const double sigma = sigma_m + sigma_growth * (zk - 0.4) * (zk - 0.4);
      const double tolerance = std::max(kAgreementRatio * zk + kAgreementOffsetM, kAgreementSigmas * sigma);
      if (std::abs(zk - p_keyframe.z()) <= tolerance) ++agree;
    }
  }
  a.agreement = a.compared > 0 ? static_cast<double>(agree) / a.compared : 0.0;
  return a;
}

}  // namespace simslam::slam_internal
