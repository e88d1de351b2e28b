// Paths through waypoints: a centripetal Catmull-Rom spline re-parameterised
// by arc length, and the trapezoidal speed profile that moves along it.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace simslam {

// Centripetal (alpha = 1/2) Catmull-Rom spline: it passes through every
// waypoint, and unlike the uniform variant it never forms cusps or loops
// inside a segment, so paths stay close to the polyline a planner checked.
// End tangents come from mirrored phantom points; a path whose first and last
// waypoints coincide (a loop) wraps around so the seam is smooth too.
class CatmullRomPath {
 public:
  // Needs >= 2 waypoints with consecutive ones distinct (callers validate
  // user input first; violating this is a bug and aborts).
  explicit CatmullRomPath(std::vector<Eigen::Vector3d> waypoints);

  double length() const { return knot_s_.back(); }
  size_t num_segments() const { return waypoints_.size() - 1; }
  const std::vector<Eigen::Vector3d>& waypoints() const { return waypoints_; }
  // Arc length at which waypoint i is passed.
  double WaypointArcLength(size_t i) const { return knot_s_[i]; }

  // Point at arc length s (clamped to [0, length]).
  Eigen::Vector3d Position(double s) const;
  // Unit tangent at arc length s (finite difference over a millimetre).
  Eigen::Vector3d Tangent(double s) const;
  // Segment i (between waypoints i and i+1) that contains arc length s, and
  // the fraction of that segment's arc length done at s.
  size_t SegmentAt(double s, double* fraction = nullptr) const;
  // The spline in its own segment parameter u in [0, 1] (not arc length).
  Eigen::Vector3d Evaluate(size_t segment, double u) const;

 private:
  std::vector<Eigen::Vector3d> waypoints_;
  std::vector<Eigen::Vector3d> controls_;  // waypoints plus one phantom point at each end
  std::vector<Eigen::Vector3d> knots_;     // per segment: its centripetal knots t1, t2, t3 (t0 = 0)
  std::vector<double> knot_s_;             // arc length at each waypoint
  std::vector<double> table_s_;            // arc length at kSamples + 1 uniform u per segment
};

// Constant cruise speed with constant-acceleration ramps at both ends (a
// triangle when the path is too short to reach max_speed).
class SpeedProfile {
 public:
  SpeedProfile(double length, double max_speed, double max_acceleration);
  double duration() const { return duration_; }
  double peak_speed() const { return peak_speed_; }
  // Arc length and speed at time t (clamped to [0, duration]).
  double ArcLengthAt(double t) const;
  double SpeedAt(double t) const;

 private:
  double length_, acceleration_, peak_speed_, ramp_time_, duration_;
};

}  // namespace simslam
