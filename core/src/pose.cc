// SO(3), SE(3) and Sim(3) maps, interpolation and camera look-at (see pose.h).
#include "simslam/core/pose.h"

#include <Eigen/SVD>
#include <cmath>

#include "simslam/core/error.h"

namespace simslam {
namespace {

// Below this angle the closed forms divide ~0 by ~0; their two-term Taylor
// series are then exact to well below double precision (next term ~theta^4).
constexpr double kSmallAngle = 1e-4;

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// Exponential on unit quaternions: the half-angle form has no cancellation at
// any angle, unlike Rodrigues' (1 - cos) term near zero.
Eigen::Quaterniond QuaternionExp(const Eigen::Vector3d& omega) {
  const double theta = omega.norm();
  const double half = 0.5 * theta;
  const double sin_half_over_theta =
      theta < kSmallAngle ? 0.5 - theta * theta / 48.0 : std::sin(half) / theta;
  const Eigen::Vector3d v = sin_half_over_theta * omega;
  return Eigen::Quaterniond(std::cos(half), v.x(), v.y(), v.z());
}

// Axis-angle of a quaternion with angle in [0, pi]; atan2 keeps it accurate
// near pi, where the vector part has unit norm and w carries the angle.
Eigen::Vector3d QuaternionLog(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double n = q.vec().norm();
  if (n < kSmallAngle) {
    // 2 atan(n / w) / n = (2 / w) (1 - n^2 / (3 w^2) + ...), with w ~ 1 here.
    return (2.0 / q.w()) * (1.0 - n * n / (3.0 * q.w() * q.w())) * q.vec();
  }
  return (2.0 * std::atan2(n, q.w()) / n) * q.vec();
}

}  // namespace

Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& q) {
  Eigen::Quaterniond c = q.normalized();
  bool flip = c.w() < 0.0;
  if (c.w() == 0.0) {
    const double first_nonzero = c.x() != 0.0 ? c.x() : (c.y() != 0.0 ? c.y() : c.z());
    flip = first_nonzero < 0.0;
  }
  if (flip) c.coeffs() = -c.coeffs();
  // Adding +0.0 turns -0.0 into +0.0, so bitwise hashes see one value too.
  c.coeffs().array() += 0.0;
  return c;
}

double RotationAngle(const Eigen::Matrix3d& R) {
  // |vee(R - R^T)| = 2 sin(theta) and trace(R) - 1 = 2 cos(theta).
  const Eigen::Vector3d skew(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(skew.norm(), R.trace() - 1.0);
}

double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a.normalized().conjugate() * b.normalized();
  // |w| folds q and -q onto the same, shorter rotation.
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& omega) { return QuaternionExp(omega).toRotationMatrix(); }

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R) { return QuaternionLog(Eigen::Quaterniond(R)); }

SE3d SE3d::FromMatrix(const Eigen::Matrix4d& T) {
  // Nearest rotation in the Frobenius norm, so accumulated round-off in a
  // file's matrix does not turn into shear.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(T.topLeftCorner<3, 3>(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
  return SE3d(Eigen::Matrix3d(U * svd.matrixV().transpose()), Eigen::Vector3d(T.topRightCorner<3, 1>()));
}

SE3d SE3d::Exp(const Eigen::Matrix<double, 6, 1>& xi) {
  const Eigen::Vector3d upsilon = xi.head<3>();
  const Eigen::Vector3d omega = xi.tail<3>();
  const double theta = omega.norm();
  const double theta2 = theta * theta;
  // V = I + A W + B W^2 integrates the rotating velocity into a translation.
  double a;
  double b;
  if (theta < kSmallAngle) {
    a = 0.5 - theta2 / 24.0;
    b = 1.0 / 6.0 - theta2 / 120.0;
  } else {
    const double sin_half = std::sin(0.5 * theta);
    a = 2.0 * sin_half * sin_half / theta2;  // (1 - cos) / theta^2 without cancellation
    b = (theta - std::sin(theta)) / (theta2 * theta);
  }
  const Eigen::Matrix3d W = Skew(omega);
  const Eigen::Matrix3d V = Eigen::Matrix3d::Identity() + a * W + b * W * W;
  return SE3d(QuaternionExp(omega), Eigen::Vector3d(V * upsilon));
}

Eigen::Matrix<double, 6, 1> SE3d::Log() const {
  const Eigen::Vector3d omega = QuaternionLog(q_);
  const double theta = omega.norm();
  const double theta2 = theta * theta;
  // V^-1 = I - W / 2 + C W^2 with C = (1 - (theta/2) cot(theta/2)) / theta^2.
  double c;
  if (theta < kSmallAngle) {
    c = 1.0 / 12.0 + theta2 / 720.0;
  } else {
    const double half = 0.5 * theta;
    c = (1.0 - half * std::cos(half) / std::sin(half)) / theta2;
  }
  const Eigen::Matrix3d W = Skew(omega);
  const Eigen::Matrix3d V_inv = Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
  Eigen::Matrix<double, 6, 1> xi;
  xi.head<3>() = V_inv * t_;
  xi.tail<3>() = omega;
  return xi;
}

Eigen::Matrix4d SE3d::Matrix() const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = rotation();
  T.topRightCorner<3, 1>() = t_;
  return T;
}

SE3d SE3d::Inverse() const {
  const Eigen::Quaterniond q_inv = q_.conjugate();
  return SE3d(q_inv, Eigen::Vector3d(-(q_inv * t_)));
}

SE3d SE3d::operator*(const SE3d& other) const {
  return SE3d(q_ * other.q_, Eigen::Vector3d(q_ * other.t_ + t_));
}

Sim3d Sim3d::Inverse() const {
  const Eigen::Quaterniond q_inv = T_.quaternion().conjugate();
  return Sim3d(1.0 / scale_, SE3d(q_inv, Eigen::Vector3d(-(q_inv * T_.translation()) / scale_)));
}

Sim3d Sim3d::operator*(const Sim3d& other) const {
  return Sim3d(scale_ * other.scale_, SE3d(T_.quaternion() * other.T_.quaternion(),
                                           Eigen::Vector3d(*this * other.T_.translation())));
}

SE3d Sim3d::Apply(const SE3d& T_b_x) const {
  return SE3d(T_.quaternion() * T_b_x.quaternion(), Eigen::Vector3d(*this * T_b_x.translation()));
}

Eigen::Quaterniond Slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double u) {
  // QuaternionLog takes the w >= 0 representative of a^-1 b: the short path.
  const Eigen::Vector3d omega = QuaternionLog(a.normalized().conjugate() * b.normalized());
  return (a.normalized() * QuaternionExp(u * omega)).normalized();
}

SE3d Interpolate(const SE3d& a, const SE3d& b, double u) {
  // (1 - u) a + u b, not a + u (b - a): exact at both ends.
  return SE3d(Slerp(a.quaternion(), b.quaternion(), u),
              Eigen::Vector3d((1.0 - u) * a.translation() + u * b.translation()));
}

Eigen::Matrix3d R_world_cvcamera_looking_x() {
  // Columns are the camera axes in world coordinates: x right = -y_world,
  // y down = -z_world, z forward = +x_world.
  Eigen::Matrix3d R;
  R << 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0;
  return R;
}

SE3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target) {
  // Below this sine of the angle to the vertical, world up gives no usable
  // right direction.
  constexpr double kVerticalSin = 1e-9;
  const Eigen::Vector3d offset = target - position;
  SIMSLAM_CHECK(offset.norm() > 0.0);
  const Eigen::Vector3d z_axis = offset.normalized();
  Eigen::Vector3d x_axis = z_axis.cross(Eigen::Vector3d::UnitZ());
  if (x_axis.norm() < kVerticalSin) x_axis = z_axis.cross(Eigen::Vector3d::UnitX());
  x_axis.normalize();
  Eigen::Matrix3d R_world_camera;
  R_world_camera.col(0) = x_axis;
  R_world_camera.col(1) = z_axis.cross(x_axis);
  R_world_camera.col(2) = z_axis;
  return SE3d(R_world_camera, position);
}

}  // namespace simslam
