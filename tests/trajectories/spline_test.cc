// Centripetal Catmull-Rom path and trapezoidal speed profile known answers.
#include "simslam/trajectories/spline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace simslam {
namespace {

constexpr double kWaypointTol = 1e-12;      // ends of a segment are returned exactly
constexpr double kLineTol = 1e-9;           // evenly spaced collinear points give a straight line
constexpr double kArcLengthTol = 1e-4;      // chord table vs a 10^5-sample reference, relative
constexpr double kConstantSpeedTol = 1e-3;  // chord / arc-length step of a re-parameterised curve
constexpr double kProfileTol = 1e-12;

std::vector<Eigen::Vector3d> Zigzag() {
  return {{0.0, 0.0, 1.0}, {1.0, 0.5, 1.2}, {1.5, 2.0, 1.0}, {3.0, 2.2, 0.8}, {3.1, 0.0, 1.0}};
}

TEST(CatmullRomPathTest, PassesThroughItsWaypoints) {
  const CatmullRomPath path(Zigzag());
  for (size_t i = 0; i < path.waypoints().size(); ++i) {
    EXPECT_LT((path.Position(path.WaypointArcLength(i)) - Zigzag()[i]).norm(), kWaypointTol)
        << "waypoint " << i;
  }
  EXPECT_EQ(path.SegmentAt(0.5 * (path.WaypointArcLength(2) + path.WaypointArcLength(3))), 2u);
}

TEST(CatmullRomPathTest, EvenlySpacedCollinearPointsGiveAStraightLine) {
  const CatmullRomPath path({{0.0, 0.0, 1.0}, {1.0, 1.0, 1.0}, {2.0, 2.0, 1.0}, {3.0, 3.0, 1.0}});
  EXPECT_NEAR(path.length(), 3.0 * std::sqrt(2.0), kLineTol);
  for (double s = 0.0; s <= path.length(); s += 0.1) {
    EXPECT_LT((path.Position(s) - Eigen::Vector3d(s / std::sqrt(2.0), s / std::sqrt(2.0), 1.0)).norm(),
              kLineTol);
  }
}

TEST(CatmullRomPathTest, ArcLengthParameterGivesConstantSpeed) {
  const CatmullRomPath path(Zigzag());
  double reference = 0.0;  // dense chord sum in the spline's own parameter
  constexpr int kDense = 20000;
  for (size_t seg = 0; seg < path.num_segments(); ++seg) {
    for (int k = 0; k < kDense; ++k) {
      reference +=
          (path.Evaluate(seg, (k + 1.0) / kDense) - path.Evaluate(seg, static_cast<double>(k) / kDense))
              .norm();
    }
  }
  EXPECT_NEAR(path.length() / reference, 1.0, kArcLengthTol);
  constexpr double kStep = 0.01;
  for (double s = 0.0; s + kStep <= path.length(); s += kStep) {
    EXPECT_NEAR((path.Position(s + kStep) - path.Position(s)).norm() / kStep, 1.0, kConstantSpeedTol)
        << "s " << s;
  }
}

TEST(CatmullRomPathTest, ClosedLoopHasSmoothSeam) {
  // One-sided tangents over 0.5 mm at the seam curvature (~3 /m) differ by
  // ~1.5e-3; without the wrap-around they would differ by ~0.7.
  constexpr double kSeamTol = 5e-3;
  const CatmullRomPath path(
      {{0.0, 0.0, 1.0}, {2.0, 0.0, 1.0}, {2.0, 2.0, 1.0}, {0.0, 2.0, 1.0}, {0.0, 0.0, 1.0}});
  EXPECT_LT((path.Tangent(0.0) - path.Tangent(path.length())).norm(), kSeamTol);
}

TEST(SpeedProfileTest, TrapezoidKnownAnswers) {
  // 10 m at up to 1 m/s with 0.5 m/s^2: 2 s ramps over 1 m each, 8 s cruise.
  const SpeedProfile profile(10.0, 1.0, 0.5);
  EXPECT_NEAR(profile.duration(), 12.0, kProfileTol);
  EXPECT_NEAR(profile.ArcLengthAt(1.0), 0.25, kProfileTol);
  EXPECT_NEAR(profile.ArcLengthAt(6.0), 5.0, kProfileTol);
  EXPECT_NEAR(profile.ArcLengthAt(11.0), 9.75, kProfileTol);
  EXPECT_NEAR(profile.ArcLengthAt(12.0), 10.0, kProfileTol);
  EXPECT_NEAR(profile.SpeedAt(6.0), 1.0, kProfileTol);
}

TEST(SpeedProfileTest, ShortPathPeaksBelowMaxSpeed) {
  // 0.5 m at 1 m/s^2 peaks at sqrt(0.5) m/s halfway.
  const SpeedProfile profile(0.5, 1.0, 1.0);
  EXPECT_NEAR(profile.peak_speed(), std::sqrt(0.5), kProfileTol);
  EXPECT_NEAR(profile.duration(), 2.0 * std::sqrt(0.5), kProfileTol);
  EXPECT_NEAR(profile.ArcLengthAt(0.5 * profile.duration()), 0.25, kProfileTol);
}

}  // namespace
}  // namespace simslam
