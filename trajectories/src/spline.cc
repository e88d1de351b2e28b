// Centripetal Catmull-Rom evaluation (Barry-Goldman pyramid), arc-length
// tables, trapezoidal speed profile (see spline.h).
#include "simslam/trajectories/spline.h"

#include <algorithm>
#include <cmath>

#include "simslam/core/error.h"

namespace simslam {
namespace {

// Chord samples per segment for the arc-length table: the chord sum
// underestimates a segment's length by ~(kappa h)^2 / 24, below 1e-6 here.
constexpr int kSamples = 128;
// Fixed-point steps that move the in-cell parameter onto the arc length.
constexpr int kRefinements = 2;
// Waypoints closer than this count as the same point (a loop's seam).
constexpr double kSamePointM = 1e-9;

}  // namespace

CatmullRomPath::CatmullRomPath(std::vector<Eigen::Vector3d> waypoints) : waypoints_(std::move(waypoints)) {
  const size_t n = waypoints_.size();
  SIMSLAM_CHECK(n >= 2);
  for (size_t i = 0; i + 1 < n; ++i) SIMSLAM_CHECK((waypoints_[i + 1] - waypoints_[i]).norm() > kSamePointM);
  const bool loop = n >= 4 && (waypoints_.front() - waypoints_.back()).norm() <= kSamePointM;
  controls_.reserve(n + 2);
  controls_.push_back(loop ? waypoints_[n - 2] : Eigen::Vector3d(2.0 * waypoints_[0] - waypoints_[1]));
  controls_.insert(controls_.end(), waypoints_.begin(), waypoints_.end());
  controls_.push_back(loop ? waypoints_[1] : Eigen::Vector3d(2.0 * waypoints_[n - 1] - waypoints_[n - 2]));

  // Centripetal knots: t_{i+1} - t_i = |P_{i+1} - P_i|^(1/2); a coincident
  // phantom (a loop of two points) gets a tiny spacing instead of a 0/0.
  const auto knot = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::max(std::sqrt((b - a).norm()), 1e-6);
  };
  for (size_t seg = 0; seg + 1 < n; ++seg) {
    const Eigen::Vector3d* p = &controls_[seg];
    const double t1 = knot(p[0], p[1]), t2 = t1 + knot(p[1], p[2]), t3 = t2 + knot(p[2], p[3]);
    knots_.emplace_back(t1, t2, t3);
  }

  knot_s_.assign(1, 0.0);
  table_s_.reserve((n - 1) * (kSamples + 1));
  double s = 0.0;
  for (size_t seg = 0; seg + 1 < n; ++seg) {
    Eigen::Vector3d previous = Evaluate(seg, 0.0);
    table_s_.push_back(s);
    for (int k = 1; k <= kSamples; ++k) {
      const Eigen::Vector3d p = Evaluate(seg, static_cast<double>(k) / kSamples);
      s += (p - previous).norm();
      table_s_.push_back(s);
      previous = p;
    }
    knot_s_.push_back(s);
  }
}

Eigen::Vector3d CatmullRomPath::Evaluate(size_t segment, double u) const {
  SIMSLAM_CHECK(segment < num_segments());
  const Eigen::Vector3d& p0 = controls_[segment];
  const Eigen::Vector3d& p1 = controls_[segment + 1];
  const Eigen::Vector3d& p2 = controls_[segment + 2];
  const Eigen::Vector3d& p3 = controls_[segment + 3];
  // The pyramid reproduces P1 and P2 only up to round-off; the ends are exact.
  if (u == 0.0) return p1;
  if (u == 1.0) return p2;
  const double t0 = 0.0, t1 = knots_[segment].x(), t2 = knots_[segment].y(), t3 = knots_[segment].z();
  const double t = t1 + u * (t2 - t1);
  const Eigen::Vector3d a1 = ((t1 - t) * p0 + (t - t0) * p1) / (t1 - t0);
  const Eigen::Vector3d a2 = ((t2 - t) * p1 + (t - t1) * p2) / (t2 - t1);
  const Eigen::Vector3d a3 = ((t3 - t) * p2 + (t - t2) * p3) / (t3 - t2);
  const Eigen::Vector3d b1 = ((t2 - t) * a1 + (t - t0) * a2) / (t2 - t0);
  const Eigen::Vector3d b2 = ((t3 - t) * a2 + (t - t1) * a3) / (t3 - t1);
  return ((t2 - t) * b1 + (t - t1) * b2) / (t2 - t1);
}

size_t CatmullRomPath::SegmentAt(double s, double* fraction) const {
  s = std::clamp(s, 0.0, length());
  const auto it = std::upper_bound(knot_s_.begin(), knot_s_.end(), s);
  size_t seg = static_cast<size_t>(std::max<std::ptrdiff_t>(0, it - knot_s_.begin() - 1));
  seg = std::min(seg, num_segments() - 1);
  if (fraction) {
    const double seg_length = knot_s_[seg + 1] - knot_s_[seg];
    *fraction = seg_length > 0.0 ? std::clamp((s - knot_s_[seg]) / seg_length, 0.0, 1.0) : 0.0;
  }
  return seg;
}

Eigen::Vector3d CatmullRomPath::Position(double s) const {
  s = std::clamp(s, 0.0, length());
  const size_t seg = SegmentAt(s);
  const auto begin = table_s_.begin() + static_cast<std::ptrdiff_t>(seg * (kSamples + 1));
  const auto end = begin + kSamples + 1;
  auto it = std::upper_bound(begin + 1, end, s);
  if (it == end) --it;
  const int k = static_cast<int>(it - begin) - 1;
  const double span = *it - *(it - 1);
  const double target = s - *(it - 1);
  double within = span > 0.0 ? std::clamp(target / span, 0.0, 1.0) : 0.0;
  // Linear in u is off by the parameter speed's variation across the cell
  // (~1e-3 of the step); the chord from the cell start is proportional to
  // the fraction to second order, so rescaling by it converges quickly.
  const Eigen::Vector3d cell_start = Evaluate(seg, static_cast<double>(k) / kSamples);
  for (int iteration = 0; iteration < kRefinements && within > 0.0 && within < 1.0; ++iteration) {
    const double chord = (Evaluate(seg, (k + within) / kSamples) - cell_start).norm();
    if (chord <= 0.0) break;
    within = std::clamp(within * target / chord, 0.0, 1.0);
  }
  return Evaluate(seg, (k + within) / kSamples);
}

Eigen::Vector3d CatmullRomPath::Tangent(double s) const {
  constexpr double kHalfStep = 5e-4;
  const double lo = std::max(0.0, std::min(s, length()) - kHalfStep);
  const double hi = std::min(length(), std::max(s, 0.0) + kHalfStep);
  return (Position(hi) - Position(lo)).normalized();
}

SpeedProfile::SpeedProfile(double length, double max_speed, double max_acceleration)
    : length_(length), acceleration_(max_acceleration) {
  SIMSLAM_CHECK(length >= 0.0 && max_speed > 0.0 && max_acceleration > 0.0);
  // Ramping up and down to max_speed takes v^2/a of path; shorter paths peak lower.
  peak_speed_ = std::min(max_speed, std::sqrt(max_acceleration * length));
  ramp_time_ = peak_speed_ / max_acceleration;
  const double cruise_length = length - peak_speed_ * ramp_time_;
  duration_ = peak_speed_ > 0.0 ? 2.0 * ramp_time_ + std::max(0.0, cruise_length) / peak_speed_ : 0.0;
}

double SpeedProfile::ArcLengthAt(double t) const {
  t = std::clamp(t, 0.0, duration_);
  if (t <= ramp_time_) return 0.5 * acceleration_ * t * t;
  const double down = duration_ - t;
  if (down <= ramp_time_) return length_ - 0.5 * acceleration_ * down * down;
  return 0.5 * peak_speed_ * ramp_time_ + peak_speed_ * (t - ramp_time_);
}

double SpeedProfile::SpeedAt(double t) const {
  t = std::clamp(t, 0.0, duration_);
  return std::min({peak_speed_, acceleration_ * t, acceleration_ * (duration_ - t)});
}

}  // namespace simslam
