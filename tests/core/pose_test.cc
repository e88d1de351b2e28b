// Known-answer tests for SE3/Sim3, the SO(3) maps, quaternion helpers,
// interpolation and the camera look-at convention.
#include "simslam/core/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace simslam {
namespace {

constexpr double kPi = std::numbers::pi;
// Composition and inversion are a handful of flops on unit-scale values.
constexpr double kComposeTol = 1e-12;
// Exp/Log round trips keep the angle to a few ulps relative to itself, from
// 1e-15 rad (small-angle series) up to just below pi (atan2 on the quaternion).
constexpr double kLogRelTol = 1e-12;
constexpr double kAngleTol = 1e-12;

Eigen::Quaterniond AxisAngle(double angle, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

SE3d SomePose() { return SE3d(AxisAngle(0.7, {1.0, -2.0, 0.5}), Eigen::Vector3d(0.3, -1.2, 2.5)); }

const double kAngles[] = {1e-15, 1e-12, 1e-8, 1e-5,       1e-4,       2e-4,       1e-3,
                          0.5,   2.0,   3.0,  kPi - 1e-4, kPi - 1e-7, kPi - 1e-10};

TEST(SE3d, AppliesRotationThenTranslation) {
  const SE3d T_world_body(AxisAngle(kPi / 2, Eigen::Vector3d::UnitZ()), Eigen::Vector3d(1.0, 0.0, 0.0));
  const Eigen::Vector3d p_world = T_world_body * Eigen::Vector3d(1.0, 0.0, 0.0);
  EXPECT_LT((p_world - Eigen::Vector3d(1.0, 1.0, 0.0)).norm(), kComposeTol) << p_world.transpose();
}

TEST(SE3d, CompositionMatchesSequentialApplication) {
  const SE3d T_a_b = SomePose();
  const SE3d T_b_c(AxisAngle(-1.3, {0.2, 0.9, -0.4}), Eigen::Vector3d(-0.7, 0.1, 0.4));
  const Eigen::Vector3d p_c(0.5, -0.25, 3.0);
  EXPECT_LT(((T_a_b * T_b_c) * p_c - T_a_b * (T_b_c * p_c)).norm(), kComposeTol);
  EXPECT_LT(((T_a_b * T_b_c).Matrix() - T_a_b.Matrix() * T_b_c.Matrix()).norm(), kComposeTol);
}

TEST(SE3d, TimesInverseIsIdentity) {
  const SE3d T_a_b = SomePose();
  EXPECT_LT(((T_a_b * T_a_b.Inverse()).Matrix() - Eigen::Matrix4d::Identity()).norm(), kComposeTol);
  EXPECT_LT(((T_a_b.Inverse() * T_a_b).Matrix() - Eigen::Matrix4d::Identity()).norm(), kComposeTol);
  const Eigen::Vector3d p_b(1.0, 2.0, 3.0);
  EXPECT_LT((T_a_b.Inverse() * (T_a_b * p_b) - p_b).norm(), kComposeTol);
}

TEST(SE3d, FromMatrixRoundTripsAndReorthonormalises) {
  const SE3d T_a_b = SomePose();
  EXPECT_LT((SE3d::FromMatrix(T_a_b.Matrix()).Matrix() - T_a_b.Matrix()).norm(), kComposeTol);

  // A rotation block off by a 0.1% scale (a hand-written or rounded file)
  // gives back the same rotation, exactly orthonormal.
  Eigen::Matrix4d scaled = T_a_b.Matrix();
  scaled.topLeftCorner<3, 3>() *= 1.001;
  const SE3d repaired = SE3d::FromMatrix(scaled);
  const Eigen::Matrix3d R = repaired.rotation();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), kComposeTol);
  EXPECT_NEAR(R.determinant(), 1.0, kComposeTol);
  EXPECT_LT(AngleBetween(repaired.quaternion(), T_a_b.quaternion()), kAngleTol);
  EXPECT_EQ(repaired.translation(), T_a_b.translation());
}

TEST(SO3, ExpOfQuarterTurnAboutZ) {
  Eigen::Matrix3d expected;
  expected << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_LT((ExpSO3(Eigen::Vector3d(0.0, 0.0, kPi / 2)) - expected).norm(), kComposeTol);
  EXPECT_EQ(ExpSO3(Eigen::Vector3d::Zero()), Eigen::Matrix3d::Identity());
  EXPECT_EQ(LogSO3(Eigen::Matrix3d::Identity()), Eigen::Vector3d::Zero());
}

TEST(SO3, LogOfExpRoundTripsFromTinyToNearPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.8, 0.52).normalized();
  for (double angle : kAngles) {
    const Eigen::Vector3d omega = angle * axis;
    EXPECT_LT((LogSO3(ExpSO3(omega)) - omega).norm(), kLogRelTol * angle) << "angle " << angle;
  }
}

TEST(SO3, LogAtExactlyPiGivesAHalfTurnAboutTheAxis) {
  Eigen::Matrix3d R_half_turn_x;  // diag(1, -1, -1)
  R_half_turn_x << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Vector3d omega = LogSO3(R_half_turn_x);
  // +pi and -pi about x are the same rotation; either sign is right.
  EXPECT_NEAR(std::abs(omega.x()), kPi, kAngleTol);
  EXPECT_NEAR(omega.tail<2>().norm(), 0.0, kAngleTol);
  EXPECT_LT((ExpSO3(omega) - R_half_turn_x).norm(), kComposeTol);
}

TEST(SE3d, ExpOfScrewMotionIsTheIntegratedArc) {
  // Body velocity (1, 0, 0) while turning about z at pi/2 rad per unit time:
  // the position after one unit is the integral of (cos(pi s/2), sin(pi s/2)),
  // i.e. (2/pi, 2/pi, 0), not the naive (1, 0, 0).
  Eigen::Matrix<double, 6, 1> xi;
  xi << 1.0, 0.0, 0.0, 0.0, 0.0, kPi / 2;
  const SE3d T = SE3d::Exp(xi);
  EXPECT_LT((T.translation() - Eigen::Vector3d(2 / kPi, 2 / kPi, 0.0)).norm(), kComposeTol);
  EXPECT_LT(AngleBetween(T.quaternion(), AxisAngle(kPi / 2, Eigen::Vector3d::UnitZ())), kAngleTol);
}

TEST(SE3d, ExpOfPureTranslationIsThatTranslation) {
  Eigen::Matrix<double, 6, 1> xi;
  xi << 1.0, -2.0, 3.0, 0.0, 0.0, 0.0;
  const SE3d T = SE3d::Exp(xi);
  EXPECT_EQ(T.translation(), Eigen::Vector3d(1.0, -2.0, 3.0));
  EXPECT_EQ(T.rotation(), Eigen::Matrix3d::Identity());
}

TEST(SE3d, LogOfExpRoundTripsFromTinyToNearPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(-0.6, 0.2, 0.77).normalized();
  const Eigen::Vector3d upsilon(0.4, -1.5, 0.9);
  for (double angle : kAngles) {
    Eigen::Matrix<double, 6, 1> xi;
    xi << upsilon, angle * axis;
    const Eigen::Matrix<double, 6, 1> back = SE3d::Exp(xi).Log();
    EXPECT_LT((back.tail<3>() - xi.tail<3>()).norm(), kLogRelTol * angle) << "angle " << angle;
    EXPECT_LT((back.head<3>() - upsilon).norm(), kLogRelTol * upsilon.norm()) << "angle " << angle;
  }
}

TEST(Quaternion, CanonicalMakesQAndMinusQEqual) {
  const Eigen::Quaterniond q = AxisAngle(2.5, {0.1, 0.7, -0.3});
  const Eigen::Quaterniond minus_q(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_EQ(CanonicalQuaternion(q).coeffs(), CanonicalQuaternion(minus_q).coeffs());
  EXPECT_GE(CanonicalQuaternion(minus_q).w(), 0.0);
  EXPECT_NEAR(CanonicalQuaternion(Eigen::Quaterniond(2.0, 0.0, 0.0, 0.0)).norm(), 1.0, kComposeTol);
}

TEST(Quaternion, CanonicalHalfTurnsHavePositiveFirstNonzeroComponent) {
  // w = 0 is a half turn, where the sign of w cannot decide.
  const Eigen::Quaterniond about_minus_x(0.0, -1.0, 0.0, 0.0);
  EXPECT_EQ(CanonicalQuaternion(about_minus_x).coeffs(), Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0).coeffs());
  const Eigen::Quaterniond yz(0.0, 0.0, -0.6, 0.8);
  EXPECT_EQ(CanonicalQuaternion(yz).coeffs(), Eigen::Quaterniond(0.0, 0.0, 0.6, -0.8).coeffs());
}

TEST(Quaternion, CanonicalHasNoNegativeZeros) {
  // Negating (-1, 0, 0, 0) would give -0.0 components that hash differently
  // from the +0.0 of the identity.
  const Eigen::Quaterniond c = CanonicalQuaternion(Eigen::Quaterniond(-1.0, 0.0, 0.0, 0.0));
  EXPECT_EQ(c.w(), 1.0);
  EXPECT_FALSE(std::signbit(c.x()));
  EXPECT_FALSE(std::signbit(c.y()));
  EXPECT_FALSE(std::signbit(c.z()));
}

TEST(Rotation, AngleKnownAnswers) {
  EXPECT_EQ(RotationAngle(Eigen::Matrix3d::Identity()), 0.0);
  EXPECT_NEAR(RotationAngle(AxisAngle(0.3, {1.0, 2.0, 3.0}).toRotationMatrix()), 0.3, kAngleTol);
  EXPECT_NEAR(RotationAngle(AxisAngle(kPi, Eigen::Vector3d::UnitY()).toRotationMatrix()), kPi, kAngleTol);
  // acos(trace) would lose these to ~1e-8 and ~1e-4 of their size.
  const double tiny = 1e-9;
  EXPECT_NEAR(RotationAngle(ExpSO3(Eigen::Vector3d(0.0, tiny, 0.0))), tiny, kLogRelTol * tiny);
  const double near_pi = kPi - 1e-7;
  EXPECT_NEAR(RotationAngle(ExpSO3(Eigen::Vector3d(near_pi, 0.0, 0.0))), near_pi, kAngleTol);
}

TEST(Rotation, AngleBetweenRespectsSignOfQuaternion) {
  const Eigen::Quaterniond q = AxisAngle(1.1, {0.0, 1.0, 1.0});
  const Eigen::Quaterniond minus_q(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_NEAR(AngleBetween(q, minus_q), 0.0, kAngleTol);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(AngleBetween(AxisAngle(0.1, z), AxisAngle(0.4, z)), 0.3, kAngleTol);
  // 170 deg and -170 deg are 20 deg apart, not 340.
  EXPECT_NEAR(AngleBetween(AxisAngle(170.0 * kPi / 180, z), AxisAngle(-170.0 * kPi / 180, z)),
              20.0 * kPi / 180, kAngleTol);
}

TEST(Slerp, EndpointsAndMidpoint) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Quaterniond a = AxisAngle(0.2, z);
  const Eigen::Quaterniond b = AxisAngle(1.0, z);
  EXPECT_NEAR(AngleBetween(Slerp(a, b, 0.0), a), 0.0, kAngleTol);
  EXPECT_NEAR(AngleBetween(Slerp(a, b, 1.0), b), 0.0, kAngleTol);
  EXPECT_NEAR(AngleBetween(Slerp(a, b, 0.5), AxisAngle(0.6, z)), 0.0, kAngleTol);
  EXPECT_NEAR(AngleBetween(Slerp(a, b, 0.25), AxisAngle(0.4, z)), 0.0, kAngleTol);
}

TEST(Slerp, TakesTheShortPath) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Quaterniond b = AxisAngle(kPi / 2, z);
  const Eigen::Quaterniond minus_b(-b.w(), -b.x(), -b.y(), -b.z());
  // -b is the same quarter turn; the long way round would pass 225 deg.
  EXPECT_NEAR(AngleBetween(Slerp(Eigen::Quaterniond::Identity(), minus_b, 0.5), AxisAngle(kPi / 4, z)), 0.0,
              kAngleTol);
  // From 170 deg to -170 deg the short path crosses 180 deg, not 0.
  const Eigen::Quaterniond mid =
      Slerp(AxisAngle(170.0 * kPi / 180, z), AxisAngle(-170.0 * kPi / 180, z), 0.5);
  EXPECT_NEAR(AngleBetween(mid, AxisAngle(kPi, z)), 0.0, kAngleTol);
}

TEST(Interpolate, EndpointsAndMidpoint) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const SE3d a(AxisAngle(0.0, z), Eigen::Vector3d(0.1, 0.2, 0.3));
  const SE3d b(AxisAngle(1.0, z), Eigen::Vector3d(2.1, -0.2, 0.7));
  // (1 - u) a + u b makes the end positions exact, not just close.
  EXPECT_EQ(Interpolate(a, b, 0.0).translation(), a.translation());
  EXPECT_EQ(Interpolate(a, b, 1.0).translation(), b.translation());
  EXPECT_NEAR(AngleBetween(Interpolate(a, b, 0.0).quaternion(), a.quaternion()), 0.0, kAngleTol);
  EXPECT_NEAR(AngleBetween(Interpolate(a, b, 1.0).quaternion(), b.quaternion()), 0.0, kAngleTol);
  const SE3d mid = Interpolate(a, b, 0.5);
  EXPECT_LT((mid.translation() - Eigen::Vector3d(1.1, 0.0, 0.5)).norm(), kComposeTol);
  EXPECT_NEAR(AngleBetween(mid.quaternion(), AxisAngle(0.5, z)), 0.0, kAngleTol);
}

TEST(LookAt, AlongPlusXMatchesTheReferenceCamera) {
  const SE3d T_world_camera = LookAt(Eigen::Vector3d::Zero(), Eigen::Vector3d(5.0, 0.0, 0.0));
  const Eigen::Matrix3d R = T_world_camera.rotation();
  EXPECT_LT((R.col(2) - Eigen::Vector3d::UnitX()).norm(), kComposeTol);  // optical axis +x
  EXPECT_LT((R.col(1) + Eigen::Vector3d::UnitZ()).norm(), kComposeTol);  // image down = world -z
  EXPECT_LT((R.col(0) + Eigen::Vector3d::UnitY()).norm(), kComposeTol);  // image right = world -y
  EXPECT_LT((R - R_world_cvcamera_looking_x()).norm(), kComposeTol);
  EXPECT_EQ(T_world_camera.translation(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(R_world_cvcamera_looking_x().determinant(), 1.0, kComposeTol);
}

TEST(LookAt, PutsTheTargetOnTheOpticalAxisWithoutRoll) {
  const Eigen::Vector3d position(1.0, 2.0, 1.5);
  const Eigen::Vector3d target(-3.0, 4.0, 0.5);
  const SE3d T_world_camera = LookAt(position, target);
  const Eigen::Vector3d p_camera = T_world_camera.Inverse() * target;
  EXPECT_LT((p_camera - Eigen::Vector3d(0.0, 0.0, (target - position).norm())).norm(), kComposeTol);
  // No roll: the image x axis stays horizontal, and world up is image up.
  const Eigen::Matrix3d R = T_world_camera.rotation();
  EXPECT_NEAR(R.col(0).z(), 0.0, kComposeTol);
  EXPECT_LT(R.col(1).z(), 0.0);
}

TEST(LookAt, StraightDownUsesPlusXAsImageUp) {
  const SE3d T_world_camera = LookAt(Eigen::Vector3d(1.0, 2.0, 3.0), Eigen::Vector3d(1.0, 2.0, 0.0));
  const Eigen::Matrix3d R = T_world_camera.rotation();
  EXPECT_LT((R.col(2) + Eigen::Vector3d::UnitZ()).norm(), kComposeTol);
  EXPECT_LT((-R.col(1) - Eigen::Vector3d::UnitX()).norm(), kComposeTol);
  EXPECT_NEAR(R.determinant(), 1.0, kComposeTol);
}

TEST(Sim3d, AppliesScaleRotationTranslation) {
  const Sim3d S_a_b(2.0, SE3d(AxisAngle(kPi / 2, Eigen::Vector3d::UnitZ()), Eigen::Vector3d(1.0, 0.0, 0.0)));
  EXPECT_LT((S_a_b * Eigen::Vector3d(1.0, 0.0, 0.0) - Eigen::Vector3d(1.0, 2.0, 0.0)).norm(), kComposeTol);
}

TEST(Sim3d, InverseAndComposition) {
  const Sim3d S_a_b(2.5, SomePose());
  const Sim3d S_b_c(0.3, SE3d(AxisAngle(0.4, {1.0, 1.0, 0.0}), Eigen::Vector3d(0.0, 5.0, -1.0)));
  const Eigen::Vector3d p(0.7, -0.1, 2.2);
  EXPECT_LT((S_a_b.Inverse() * (S_a_b * p) - p).norm(), kComposeTol);
  EXPECT_NEAR(S_a_b.Inverse().scale(), 0.4, kComposeTol);
  const Sim3d S_a_c = S_a_b * S_b_c;
  EXPECT_LT((S_a_c * p - S_a_b * (S_b_c * p)).norm(), kComposeTol);
  EXPECT_NEAR(S_a_c.scale(), 0.75, kComposeTol);
}

TEST(Sim3d, ApplyToPoseMovesPositionAndComposesRotationOnly) {
  const Sim3d S_a_b(3.0, SomePose());
  const SE3d T_b_x(AxisAngle(-0.5, {0.0, 1.0, 0.2}), Eigen::Vector3d(1.0, -1.0, 0.5));
  const SE3d T_a_x = S_a_b.Apply(T_b_x);
  EXPECT_LT((T_a_x.translation() - S_a_b * T_b_x.translation()).norm(), kComposeTol);
  EXPECT_LT(AngleBetween(T_a_x.quaternion(), S_a_b.se3().quaternion() * T_b_x.quaternion()), kAngleTol);
}

}  // namespace
}  // namespace simslam
