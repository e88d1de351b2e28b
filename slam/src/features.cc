// ORB extraction with grid bucketing, keypoint depth and undistortion (see features.h).
#include "features.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "simslam/core/cv_view.h"

namespace simslam::slam_internal {
namespace {

// A keypoint's depth is not used when its 3x3 neighbourhood spans more than
// this fraction of its depth: the corner sits on a depth edge and could
// belong to either side.
constexpr float kMaxDepthStepRatio = 0.03f;

}  // namespace

int HammingDistance(const uint8_t* a, const uint8_t* b) {
  int distance = 0;
  for (int i = 0; i < 32; i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    distance += std::popcount(x ^ y);
  }
  return distance;
}

int Features::WithDepth() const {
  return static_cast<int>(std::count_if(depth.begin(), depth.end(), [](float z) { return z > 0.0f; }));
}

void Features::InRadius(const Eigen::Vector2d& pixel, double radius, int min_octave, int max_octave,
                        std::vector<int>* out) const {
  out->clear();
  const int x0 = std::max(0, static_cast<int>(std::floor((pixel.x() - radius) / kCellPx)));
  const int x1 = std::min(grid_cols - 1, static_cast<int>(std::floor((pixel.x() + radius) / kCellPx)));
  const int y0 = std::max(0, static_cast<int>(std::floor((pixel.y() - radius) / kCellPx)));
  const int y1 = std::min(grid_rows - 1, static_cast<int>(std::floor((pixel.y() + radius) / kCellPx)));
  const double r2 = radius * radius;
  for (int gy = y0; gy <= y1; ++gy) {
    for (int gx = x0; gx <= x1; ++gx) {
      for (int i : grid[static_cast<size_t>(gy) * grid_cols + gx]) {
        const cv::KeyPoint& k = keypoints[i];
        if (k.octave < min_octave || k.octave > max_octave) continue;
        const double dx = k.pt.x - pixel.x(), dy = k.pt.y - pixel.y();
        if (dx * dx + dy * dy <= r2) out->push_back(i);
      }
    }
  }
}

FeatureExtractor::FeatureExtractor(const CameraModel& camera, const FeatureOptions& features,
                                   const TrackingOptions& tracking)
    : camera_(camera), options_(features), tracking_(tracking) {
  // Twice the wanted count is detected so the grid can choose among them.
  for (const int threshold : {options_.fast_threshold, options_.min_fast_threshold}) {
    orb_.push_back(cv::ORB::create(2 * options_.num_features, static_cast<float>(options_.scale_factor),
                                   options_.num_levels, /*edgeThreshold=*/19, /*firstLevel=*/0, /*WTA_K=*/2,
                                   cv::ORB::HARRIS_SCORE, /*patchSize=*/31, threshold));
  }
  level_scale_.resize(options_.num_levels);
  for (int i = 0; i < options_.num_levels; ++i) level_scale_[i] = std::pow(options_.scale_factor, i);
}

double FeatureExtractor::LevelScale(int octave) const {
  return level_scale_[std::clamp(octave, 0, options_.num_levels - 1)];
}

Features FeatureExtractor::Extract(const ImageRgb8& rgb, const ImageF32& depth_z_m) const {
  const cv::Mat color = CvView(rgb);
  cv::Mat gray;
  cv::cvtColor(color, gray, cv::COLOR_RGB2GRAY);

  std::vector<cv::KeyPoint> detected;
  orb_[0]->detect(gray, detected);
  if (static_cast<int>(detected.size()) < options_.num_features) orb_[1]->detect(gray, detected);
  // Grid bucketing: each cell keeps its strongest corners first, then the
  // rest fill up by response, so texture-rich spots cannot take everything.
  const int cell = options_.grid_cell_px;
  const int cols = (rgb.width + cell - 1) / cell, rows = (rgb.height + cell - 1) / cell;
  const int per_cell = std::max(1, options_.num_features / (cols * rows));
  std::stable_sort(detected.begin(), detected.end(),
                   [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response > b.response; });
  std::vector<int> taken(static_cast<size_t>(cols) * rows, 0);
  std::vector<cv::KeyPoint> chosen, rest;
  for (const cv::KeyPoint& k : detected) {
    const int c = std::min(cols - 1, static_cast<int>(k.pt.x) / cell) +
                  cols * std::min(rows - 1, static_cast<int>(k.pt.y) / cell);
    (taken[c]++ < per_cell ? chosen : rest).push_back(k);
  }
  for (size_t i = 0; i < rest.size() && static_cast<int>(chosen.size()) < options_.num_features; ++i) {
    chosen.push_back(rest[i]);
  }

  Features f;
  orb_[0]->compute(gray, chosen, f.descriptors);
  f.keypoints = std::move(chosen);
  const int n = f.size();
  // FAST corners sit on whole pixels of their level; sub-pixel refinement on
  // the full image removes that quantisation, which otherwise biases every
  // pose by a fraction of a pixel in the same direction.
  for (int octave = 0; octave < options_.num_levels; ++octave) {
    std::vector<cv::Point2f> corners;
    std::vector<int> index;
    for (int i = 0; i < n; ++i) {
      if (f.keypoints[i].octave != octave) continue;
      cv::Point2f pt = f.keypoints[i].pt;
      const float shift = 0.5f * static_cast<float>(LevelScale(octave) - 1.0);
      corners.emplace_back(pt.x + shift, pt.y + shift);
      index.push_back(i);
    }
    if (corners.empty()) continue;
    const int half = std::max(2, static_cast<int>(std::lround(2.0 * LevelScale(octave))));
    cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.01));
    for (size_t k = 0; k < corners.size(); ++k) {
      cv::KeyPoint& kp = f.keypoints[index[k]];
      const cv::Point2f moved = corners[k];
      // A refinement that runs away (no corner there) keeps the detected position.
      const float limit = static_cast<float>(LevelScale(octave));
      if (std::abs(moved.x - kp.pt.x) < limit + 1 && std::abs(moved.y - kp.pt.y) < limit + 1) kp.pt = moved;
    }
  }
  f.normalized.resize(n);
  f.depth.assign(n, 0.0f);
  f.grid_cols = (rgb.width + Features::kCellPx - 1) / Features::kCellPx;
  f.grid_rows = (rgb.height + Features::kCellPx - 1) / Features::kCellPx;
  f.grid.assign(static_cast<size_t>(f.grid_cols) * f.grid_rows, {});
  for (int i = 0; i < n; ++i) {
    const cv::Point2f& pt = f.keypoints[i].pt;
    const Eigen::Vector3d ray = camera_.Unproject(Eigen::Vector2d(pt.x, pt.y));
    f.normalized[i] = ray.head<2>() / ray.z();
    const int u = std::clamp(static_cast<int>(std::lround(pt.x)), 0, rgb.width - 1);
    const int v = std::clamp(static_cast<int>(std::lround(pt.y)), 0, rgb.height - 1);
    const float z = depth_z_m.data[static_cast<size_t>(v) * depth_z_m.width + u];
    if (z >= tracking_.min_depth && z <= tracking_.max_depth) {
      float lo = z, hi = z, sum = 0.0f;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int uu = std::clamp(u + du, 0, rgb.width - 1), vv = std::clamp(v + dv, 0, rgb.height - 1);
          const float zz = depth_z_m.data[static_cast<size_t>(vv) * depth_z_m.width + uu];
          lo = std::min(lo, zz);
          hi = std::max(hi, zz);
          sum += zz;
        }
      }
      // Off depth edges the 3x3 mean is the depth: a sensor's per-pixel
      // noise (Kinect v1: independent axial noise and a lateral shift)
      // averages down by 3, and on a smooth surface the mean is the centre's
      // depth to a few parts in 10^4.
      if (lo > 0.0f && hi - lo <= kMaxDepthStepRatio * z) f.depth[i] = sum / 9.0f;
    }
    const int gx = std::min(f.grid_cols - 1, static_cast<int>(pt.x) / Features::kCellPx);
    const int gy = std::min(f.grid_rows - 1, static_cast<int>(pt.y) / Features::kCellPx);
    f.grid[static_cast<size_t>(gy) * f.grid_cols + gx].push_back(i);
  }
  return f;
}

}  // namespace simslam::slam_internal
