// Camera model: pinhole intrinsics with OpenCV radial-tangential or
// equidistant-fisheye distortion; projection, unprojection and ray tables.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace simslam {

enum class DistortionModel {
  kNone,         // ideal pinhole
  kRadTan,       // OpenCV plumb-bob: k1, k2, p1, p2, k3
  kEquidistant,  // OpenCV fisheye (Kannala-Brandt): k1..k4 on theta
};

const char* DistortionModelName(DistortionModel model);
// Parses "none" | "radtan" | "equidistant"; std::nullopt for anything else.
std::optional<DistortionModel> ParseDistortionModel(const std::string& name);

// Upper bounds of a camera's image, checked by CameraModel::IsValid: each
// frame's buffers (supersampled RGB, depth, range, normals, ids) take ~100
// bytes a pixel, so 4096x4096 is ~1.7 GB of frame memory; 8000x8000 was 6.5 GB.
inline constexpr int kMaxCameraSide = 16384;
inline constexpr int64_t kMaxCameraPixels = int64_t{4096} * 4096;

struct CameraModel {
  int width = 640;    // image width in pixels
  int height = 480;   // image height in pixels
  double fx = 525.0;  // focal length in pixels (TUM fr1 Kinect default)
  double fy = 525.0;
  double cx = 319.5;  // principal point; pixel centres at integer coordinates
  double cy = 239.5;
  DistortionModel distortion = DistortionModel::kNone;
  // radtan: {k1, k2, p1, p2, k3} (OpenCV order); equidistant: {k1, k2, k3, k4}.
  std::vector<double> coeffs;

  bool IsValid(std::string* why) const;

  // Pinhole camera with a horizontal field of view, principal point centred.
  static CameraModel FromHfov(int width, int height, double hfov_rad);

  // Pixel coordinates of a camera-frame point; nullopt behind the camera
  // (z <= 0 for pinhole/radtan, theta >= pi/2 guard for fisheye) and past the
  // radius where the distortion polynomial folds back (which would otherwise
  // map points far outside the field of view into the image).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_camera) const;
  // Ray direction with z = 1 for pinhole and radtan (so depth_z scales it to
  // the point); unit length for fisheye. Distortion is inverted iteratively.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;
  // Normalised image coordinates -> distorted normalised coordinates.
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy) const;
  // Inverse of Distort by Gauss-Newton, accurate to ~1e-12 in normalised units.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& xy_distorted) const;
};

// Per-pixel unit ray directions in the camera frame (row-major, pixel centre
// at integer coordinates), and the factor that turns range into depth_z.
struct RayTable {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> directions;  // unit length
  std::vector<float> z_over_range;          // directions[i].z(): depth_z = range * this

  static RayTable Build(const CameraModel& camera);
  const Eigen::Vector3f& at(int x, int y) const { return directions[static_cast<size_t>(y) * width + x]; }
};

}  // namespace simslam
