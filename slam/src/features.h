// ORB features of one RGB-D frame: keypoints spread over the image, their
// descriptors, undistorted normalised coordinates, depth, and a pixel grid
// for the search by projection.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/image.h"
#include "simslam/slam/slam_options.h"

namespace simslam::slam_internal {

using Descriptor = std::array<uint8_t, 32>;

int HammingDistance(const uint8_t* a, const uint8_t* b);  // of two 256-bit descriptors

struct Features {
  std::vector<cv::KeyPoint> keypoints;      // pixel coordinates of level 0, octave set
  cv::Mat descriptors;                      // CV_8U, one 32-byte row per keypoint
  std::vector<Eigen::Vector2d> normalized;  // undistorted x/z, y/z
  std::vector<float> depth;                 // depth_z in metres; 0 = none usable

  int size() const { return static_cast<int>(keypoints.size()); }
  int WithDepth() const;
  const uint8_t* descriptor(int i) const { return descriptors.ptr<uint8_t>(i); }
  // Keypoints within `radius` px of `pixel` whose octave is in [min, max].
  void InRadius(const Eigen::Vector2d& pixel, double radius, int min_octave, int max_octave,
                std::vector<int>* out) const;

  // The search grid (cells of kCellPx).
  static constexpr int kCellPx = 16;
  int grid_cols = 0, grid_rows = 0;
  std::vector<std::vector<int>> grid;
};

class FeatureExtractor {
 public:
  FeatureExtractor(const CameraModel& camera, const FeatureOptions& features,
                   const TrackingOptions& tracking);
  Features Extract(const ImageRgb8& rgb, const ImageF32& depth_z_m) const;
  // Scale of pyramid level `octave` relative to level 0.
  double LevelScale(int octave) const;

 private:
  CameraModel camera_;
  FeatureOptions options_;
  TrackingOptions tracking_;
  std::vector<cv::Ptr<cv::ORB>> orb_;  // at fast_threshold, then at min_fast_threshold
  std::vector<double> level_scale_;
};

}  // namespace simslam::slam_internal
