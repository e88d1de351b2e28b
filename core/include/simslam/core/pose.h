// Rigid-body and similarity transforms on Eigen with frame-named usage:
// T_a_b maps points in frame b to frame a (T_world_camera * p_camera = p_world).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace simslam {

// Quaternion with unit norm and w >= 0, so q and -q (the same rotation) map
// to one representative: comparisons and hashes see one value per rotation.
Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& q);

// Rotation angle of R in [0, pi], via atan2 (stable near 0 and pi, unlike acos).
double RotationAngle(const Eigen::Matrix3d& R);
// Angle between two rotations, q1 ~ -q1 respected.
double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// SO(3) exponential and logarithm (axis-angle vectors).
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& omega);
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R);

// Special Euclidean group element: rotation (unit quaternion) and translation.
class SE3d {
 public:
  SE3d() : q_(Eigen::Quaterniond::Identity()), t_(Eigen::Vector3d::Zero()) {}
  SE3d(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) : q_(q.normalized()), t_(t) {}
  SE3d(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) : q_(Eigen::Quaterniond(R).normalized()), t_(t) {}
  // From a 4x4 homogeneous matrix; the rotation block is re-orthonormalised.
  static SE3d FromMatrix(const Eigen::Matrix4d& T);
  // From a 6-vector (upsilon, omega): translation first, then axis-angle.
  static SE3d Exp(const Eigen::Matrix<double, 6, 1>& xi);
  Eigen::Matrix<double, 6, 1> Log() const;

  const Eigen::Quaterniond& quaternion() const { return q_; }
  Eigen::Matrix3d rotation() const { return q_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return t_; }
  Eigen::Vector3d& translation() { return t_; }
  void SetQuaternion(const Eigen::Quaterniond& q) { q_ = q.normalized(); }
  Eigen::Matrix4d Matrix() const;

  SE3d Inverse() const;
  SE3d operator*(const SE3d& other) const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q_ * p + t_; }

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d t_;
};

// Similarity transform: p -> s R p + t (monocular alignment, map merging).
class Sim3d {
 public:
  Sim3d() = default;
  Sim3d(double scale, const SE3d& T) : scale_(scale), T_(T) {}
  double scale() const { return scale_; }
  const SE3d& se3() const { return T_; }
  Sim3d Inverse() const;
  Sim3d operator*(const Sim3d& other) const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const {
    return scale_ * (T_.quaternion() * p) + T_.translation();
  }
  // Applies to a pose: rotation composed, position transformed.
  SE3d Apply(const SE3d& T_b_x) const;

 private:
  double scale_ = 1.0;
  SE3d T_;
};

// Interpolation on the manifold: slerp for rotation, linear for translation.
// u in [0, 1]; u = 0 returns a, u = 1 returns b.
SE3d Interpolate(const SE3d& a, const SE3d& b, double u);
Eigen::Quaterniond Slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double u);

// Rotation that takes OpenCV camera axes (x right, y down, z forward) to a
// world z-up frame where the camera looks along +x_world with y_world to its
// left: the convention used to build T_world_camera from yaw/pitch.
Eigen::Matrix3d R_world_cvcamera_looking_x();
// T_world_camera for an OpenCV camera at `position` looking at `target` with
// world +z up; the degenerate (looking straight up/down) case picks +x as up.
// position == target has no direction and is a caller bug (checked).
SE3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target);

}  // namespace simslam
