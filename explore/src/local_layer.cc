// The local obstacle layer: depth points in the robot's height band, in the
// robot frame, remembered over a few frames (see local_layer.h).
#include "simslam/explore/local_layer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace simslam {
namespace {

// Obstacles already within radius + margin that the robot passes beside are
// still refused closer than radius + this (what actuation noise needs).
constexpr double kHardMarginM = 0.02;

Eigen::Vector2d Rotate(double yaw, const Eigen::Vector2d& p) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * p.x() - s * p.y(), s * p.x() + c * p.y()};
}

}  // namespace

bool LocalLayerOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (!(camera_height_m > 0.0)) return fail("local.camera_height_m: must be > 0");
  if (!(min_height_m >= 0.0 && max_height_m > min_height_m))
    return fail("local: need 0 <= min_height_m < max_height_m");
  if (pixel_stride < 1 || pixel_stride > 64) return fail("local.pixel_stride: must be in [1, 64]");
  if (!(max_range_m > 0.0)) return fail("local.max_range_m: must be > 0");
  if (!(cell_m > 0.0)) return fail("local.cell_m: must be > 0");
  if (memory_frames < 1) return fail("local.memory_frames: must be >= 1");
  if (!(margin_m >= 0.0)) return fail("local.margin_m: must be >= 0");
  if (!(mark_range_m >= 0.0)) return fail("local.mark_range_m: must be >= 0");
  if (!(max_step_motion_m > 0.0 && max_step_turn_rad > 0.0))
    return fail("local: step motion limits must be > 0");
  if (!(brake_mps2 > 0.0)) return fail("local.brake_mps2: must be > 0");
  return true;
}

PlanarMotion RelativeMotion(const PlanarPose& a, const PlanarPose& b) {
  const Eigen::Vector2d d = Rotate(-a.yaw, b.position - a.position);
  PlanarMotion motion;
  motion.forward_m = d.x();
  motion.left_m = d.y();
  motion.yaw_rad = std::remainder(b.yaw - a.yaw, 2.0 * std::numbers::pi);
  return motion;
}

void LocalObstacleLayer::Clear() {
  frames_odom_.clear();
  points_body_.clear();
}

void LocalObstacleLayer::Update(const PlanarMotion& motion, const ImageF32* depth_z,
                                const CameraModel* camera) {
  T_odom_body_.position += Rotate(T_odom_body_.yaw, Eigen::Vector2d(motion.forward_m, motion.left_m));
  T_odom_body_.yaw = std::remainder(T_odom_body_.yaw + motion.yaw_rad, 2.0 * std::numbers::pi);

  std::vector<Eigen::Vector2d> frame_odom;
  if (depth_z != nullptr && camera != nullptr && depth_z->width == camera->width &&
      depth_z->height == camera->height && depth_z->channels == 1) {
    const int stride = options_.pixel_stride;
    if (camera->width != ray_width_ || camera->height != ray_height_ || camera->fx != ray_fx_ ||
        camera->fy != ray_fy_ || camera->cx != ray_cx_ || camera->cy != ray_cy_) {
      rays_.clear();
      ray_pixels_.clear();
      for (int v = stride / 2; v < camera->height; v += stride) {
        for (int u = stride / 2; u < camera->width; u += stride) {
          const Eigen::Vector3d ray = camera->Unproject(Eigen::Vector2d(u, v));
          if (!(ray.z() > 1e-6)) continue;
          rays_.push_back(ray / ray.z());  // depth_z scales it to the point
          ray_pixels_.emplace_back(u, v);
        }
      }
      ray_width_ = camera->width;
      ray_height_ = camera->height;
      ray_fx_ = camera->fx;
      ray_fy_ = camera->fy;
      ray_cx_ = camera->cx;
      ray_cy_ = camera->cy;
    }
    // (cell key, range^2, point): one point per cell, the nearest, in a
    // deterministic order.
    std::vector<std::pair<std::pair<int64_t, double>, Eigen::Vector2d>> cells;
    const double max_range2 = options_.max_range_m * options_.max_range_m;
    for (size_t i = 0; i < rays_.size(); ++i) {
      const float z = depth_z->at(ray_pixels_[i].x(), ray_pixels_[i].y());
      if (!(z > 0.0f) || !std::isfinite(z)) continue;
      const Eigen::Vector3d p_camera = rays_[i] * static_cast<double>(z);
      const double height = options_.camera_height_m - p_camera.y();  // OpenCV y points down
      if (height < options_.min_height_m || height > options_.max_height_m) continue;
      const Eigen::Vector2d p_body(p_camera.z(), -p_camera.x());
      const double range2 = p_body.squaredNorm();
      if (range2 > max_range2) continue;
      const int64_t cx = static_cast<int64_t>(std::floor(p_body.x() / options_.cell_m));
      const int64_t cy = static_cast<int64_t>(std::floor(p_body.y() / options_.cell_m));
      cells.push_back({{cx * 1000003 + cy, range2}, p_body});
    }
    std::sort(cells.begin(), cells.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t i = 0; i < cells.size(); ++i) {
      if (i > 0 && cells[i].first.first == cells[i - 1].first.first) continue;
      frame_odom.push_back(T_odom_body_.position + Rotate(T_odom_body_.yaw, cells[i].second));
    }
  }
  frames_odom_.push_back(std::move(frame_odom));
  while (static_cast<int>(frames_odom_.size()) > options_.memory_frames) frames_odom_.pop_front();

  points_body_.clear();
  const double max_range2 = options_.max_range_m * options_.max_range_m;
  for (const std::vector<Eigen::Vector2d>& frame : frames_odom_) {
    for (const Eigen::Vector2d& p_odom : frame) {
      const Eigen::Vector2d p_body = Rotate(-T_odom_body_.yaw, p_odom - T_odom_body_.position);
      if (p_body.squaredNorm() <= max_range2) points_body_.push_back(p_body);
    }
  }
}

std::vector<Eigen::Vector2d> LocalObstacleLayer::PointsWorld(const PlanarPose& pose,
                                                             double max_range_m) const {
  std::vector<Eigen::Vector2d> points;
  points.reserve(points_body_.size());
  const double max_range2 = max_range_m * max_range_m;
  for (const Eigen::Vector2d& p_body : points_body_) {
    if (p_body.squaredNorm() <= max_range2) points.push_back(pose.position + Rotate(pose.yaw, p_body));
  }
  return points;
}

double LocalObstacleLayer::FreeDistanceAhead(double radius_m) const {
  const double reach = radius_m + options_.margin_m;
  const double hard = radius_m + std::min(options_.margin_m, kHardMarginM);
  double free = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& p : points_body_) {
    if (p.x() <= 0.0 || std::abs(p.y()) >= reach) continue;  // behind, or beside the swept corridor
    double s = p.x() - std::sqrt(reach * reach - p.y() * p.y());
    if (s < 0.0) {
      // Already within the margin: passing beside it is allowed while the
      // body stays clear of it by the hard margin.
      if (std::abs(p.y()) >= hard) continue;
      s = std::max(0.0, p.x() - std::sqrt(hard * hard - p.y() * p.y()));
    }
    free = std::min(free, s);
  }
  return free;
}

double LocalObstacleLayer::TurnAwaySign(double radius_m) const {
  const double reach = radius_m + options_.margin_m + 0.1;
  double best = std::numeric_limits<double>::infinity();
  double sign = 0.0;
  for (const Eigen::Vector2d& p : points_body_) {
    if (p.x() <= 0.0 || std::abs(p.y()) >= reach) continue;
    const double d2 = p.squaredNorm();
    if (d2 < best) {
      best = d2;
      sign = p.y() > 0.0 ? -1.0 : 1.0;
    }
  }
  return sign;
}

}  // namespace simslam
