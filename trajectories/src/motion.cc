// Differential-drive robot, wobble and hand-held shake (see motion.h).
#include "simslam/trajectories/motion.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>

#include "simslam/core/error.h"
#include "simslam/core/rng.h"

namespace simslam {
namespace {

double WrapAngle(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

Eigen::Vector2d Planar(const Eigen::Vector3d& p) { return p.head<2>(); }

}  // namespace

Eigen::Quaterniond CameraRotationFromYawPitchRoll(double yaw, double pitch, double roll) {
  // Body frame x forward, y left, z up: a positive rotation about +y tips the
  // nose down, hence -pitch; about +x it lifts the left side, as roll wants.
  const Eigen::Matrix3d R_world_body = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                        Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()) *
                                        Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                           .toRotationMatrix();
  return Eigen::Quaterniond(R_world_body * R_world_cvcamera_looking_x()).normalized();
}

bool DiffDriveOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (!(max_speed > 0.0)) return fail("max_speed must be > 0");
  if (!(max_acceleration > 0.0)) return fail("max_acceleration must be > 0");
  if (!(max_angular_speed > 0.0)) return fail("max_angular_speed must be > 0");
  if (!(max_angular_acceleration > 0.0)) return fail("max_angular_acceleration must be > 0");
  if (!(look_ahead > 0.0)) return fail("look_ahead must be > 0");
  if (!(goal_tolerance > 0.0)) return fail("goal_tolerance must be > 0");
  return true;
}

DiffDriveResult SimulateDiffDrive(const CatmullRomPath& path, const DiffDriveOptions& options,
                                  double rate_hz) {
  SIMSLAM_CHECK(options.IsValid(nullptr) && rate_hz > 0.0);
  constexpr int kSubsteps = 10;
  constexpr double kTableStep = 0.02;        // m between speed-plan samples
  constexpr double kProjectionStep = 0.01;   // m, resolution of the progress search
  constexpr double kProjectionWindow = 0.3;  // m ahead searched for the nearest path point
  constexpr double kTurnShare = 0.7;         // of max_angular_speed the plan uses; the rest corrects errors
  constexpr double kHeadingGain = 3.0;       // 1/s, yaw-rate command per radian of heading error
  const double dt = 1.0 / (rate_hz * kSubsteps);
  const double length = path.length();

  // Speed plan along the path: curvature caps the speed so that v * kappa
  // stays within the turn rate, and a backward pass makes every cap reachable
  // by braking at max_acceleration (the end is a cap of zero).
  const int n = std::max(2, static_cast<int>(std::ceil(length / kTableStep)) + 1);
  const double ds = length / (n - 1);
  std::vector<double> heading(n), v_cap(n);
  for (int i = 0; i < n; ++i) {
    const double s = i * ds;
    const Eigen::Vector2d d =
        Planar(path.Position(std::min(length, s + ds)) - path.Position(std::max(0.0, s - ds)));
    heading[i] = d.norm() > 0.0 ? std::atan2(d.y(), d.x()) : (i > 0 ? heading[i - 1] : 0.0);
  }
  for (int i = 0; i < n; ++i) {
    const int lo = std::max(0, i - 1), hi = std::min(n - 1, i + 1);
    const double curvature = std::abs(WrapAngle(heading[hi] - heading[lo])) / std::max(ds * (hi - lo), 1e-9);
    v_cap[i] =
        std::min(options.max_speed, kTurnShare * options.max_angular_speed / std::max(curvature, 1e-9));
  }
  v_cap[n - 1] = 0.0;
  for (int i = n - 2; i >= 0; --i) {
    v_cap[i] =
        std::min(v_cap[i], std::sqrt(v_cap[i + 1] * v_cap[i + 1] + 2.0 * options.max_acceleration * ds));
  }
  auto planned_speed = [&](double s) {
    const double x = std::clamp(s / ds, 0.0, static_cast<double>(n - 1));
    const int i = std::min(n - 2, static_cast<int>(x));
    return v_cap[i] + (x - i) * (v_cap[i + 1] - v_cap[i]);
  };

  DiffDriveResult result;
  const Eigen::Vector2d end = Planar(path.Position(length));
  const Eigen::Vector2d start_tangent = Planar(path.Tangent(0.0));
  PlanarState state;
  state.position = Planar(path.Position(0.0));
  state.yaw = start_tangent.norm() > 0.0 ? std::atan2(start_tangent.y(), start_tangent.x()) : 0.0;
  result.states.push_back(state);
  // A generous budget: the cruise time, the ramps, a full turn in place per
  // metre of path would still fit; exceeding it means the robot is stuck.
  const double budget_s = 3.0 * (length / options.max_speed + options.max_speed / options.max_acceleration) +
                          (length + 1.0) * 2.0 * std::numbers::pi / options.max_angular_speed;
  double s_progress = 0.0;
  // The search window's path points, from s_progress on. Its samples are
  // s_progress + k steps summed one step at a time, and progress moves to
  // one of them, so a moved window shares its samples bit for bit with the
  // old one: each path point is evaluated once, not once per substep.
  std::deque<std::pair<double, Eigen::Vector2d>> window = {{0.0, Planar(path.Position(0.0))}};
  // The point look_ahead past the progress, kept while the progress stays.
  double carrot_s = -1.0;
  Eigen::Vector2d carrot_ahead = Eigen::Vector2d::Zero();
  for (int64_t frame = 1; frame / rate_hz <= budget_s; ++frame) {
    double to_end = 0.0;
    for (int sub = 0; sub < kSubsteps; ++sub) {
      // Progress: the nearest path point a little ahead of the last one, so
      // a path that doubles back is not short-cut.
      while (window.front().first != s_progress) window.pop_front();
      const double window_end = std::min(length, s_progress + kProjectionWindow);
      for (double s = window.back().first + kProjectionStep; s <= window_end; s += kProjectionStep)
        window.emplace_back(s, Planar(path.Position(s)));
      double best_s = s_progress;
      double best_d = (window.front().second - state.position).norm();
      for (const auto& [s, point] : window) {
        const double d = (point - state.position).norm();
        if (d < best_d) best_d = d, best_s = s;
      }
      s_progress = best_s;
      result.max_tracking_error_m = std::max(result.max_tracking_error_m, best_d);
      to_end = (end - state.position).norm();
      const bool final_approach = length - s_progress < options.look_ahead;
      double v_target = 0.0, w_target = 0.0;
      if (to_end >= options.goal_tolerance || !final_approach) {
        if (!final_approach && carrot_s != s_progress + options.look_ahead) {
          carrot_s = s_progress + options.look_ahead;
          carrot_ahead = Planar(path.Position(carrot_s));
        }
        const Eigen::Vector2d carrot = final_approach ? end : carrot_ahead;
        const Eigen::Vector2d to_carrot = carrot - state.position;
        const double error =
            to_carrot.norm() > 0.0 ? WrapAngle(std::atan2(to_carrot.y(), to_carrot.x()) - state.yaw) : 0.0;
        double v_plan = planned_speed(s_progress);
        if (final_approach) v_plan = std::min(v_plan, std::sqrt(2.0 * options.max_acceleration * to_end));
        // Facing away from the carrot, turn in place before driving on.
        const double alignment = std::max(0.0, std::cos(error));
        v_target = v_plan * alignment * alignment;
        // The sqrt term brakes the turn in time to stop at zero error.
        w_target =
            std::copysign(std::min({options.max_angular_speed, kHeadingGain * std::abs(error),
                                    std::sqrt(2.0 * options.max_angular_acceleration * std::abs(error))}),
                          error);
      }
      const double dv = options.max_acceleration * dt, dw = options.max_angular_acceleration * dt;
      state.speed =
          std::clamp(state.speed + std::clamp(v_target - state.speed, -dv, dv), 0.0, options.max_speed);
      state.yaw_rate = std::clamp(state.yaw_rate + std::clamp(w_target - state.yaw_rate, -dw, dw),
                                  -options.max_angular_speed, options.max_angular_speed);
      const double yaw_mid = state.yaw + 0.5 * state.yaw_rate * dt;
      state.position += state.speed * dt * Eigen::Vector2d(std::cos(yaw_mid), std::sin(yaw_mid));
      state.yaw = WrapAngle(state.yaw + state.yaw_rate * dt);
    }
    state.t_s = frame / rate_hz;
    result.states.push_back(state);
    to_end = (end - state.position).norm();
    if (length - s_progress < options.look_ahead && to_end < options.goal_tolerance && state.speed == 0.0 &&
        state.yaw_rate == 0.0) {
      result.reached_goal = true;
      break;
    }
  }
  return result;
}

Wobble::Wobble(double amplitude_rad, double frequency_hz, uint64_t seed)
    : amplitude_(amplitude_rad), frequency_hz_(frequency_hz) {
  Rng rng(seed);
  pitch_phase_ = rng.Uniform(0.0, 2.0 * std::numbers::pi);
  roll_phase_ = rng.Uniform(0.0, 2.0 * std::numbers::pi);
}

double Wobble::Pitch(double t_s) const {
  return amplitude_ * std::sin(2.0 * std::numbers::pi * frequency_hz_ * t_s + pitch_phase_);
}

double Wobble::Roll(double t_s) const {
  // An irrational ratio (the golden one) keeps pitch and roll out of phase lock.
  return amplitude_ *
         std::sin(2.0 * std::numbers::pi * frequency_hz_ * std::numbers::phi / 2.0 * t_s + roll_phase_);
}

bool ShakeOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (!(translation_amplitude >= 0.0)) return fail("translation_amplitude must be >= 0");
  if (!(rotation_amplitude >= 0.0)) return fail("rotation_amplitude must be >= 0");
  if (!(cutoff_hz > 0.0)) return fail("cutoff_hz must be > 0");
  if (components < 1) return fail("components must be >= 1");
  return true;
}

HandShake::HandShake(const ShakeOptions& options, uint64_t seed) {
  SIMSLAM_CHECK(options.IsValid(nullptr));
  // Lowest component frequency, as a share of the cut-off: slower sway would
  // read as path, not shake.
  constexpr double kLowestShare = 0.2;
  Rng rng(seed);
  for (size_t axis = 0; axis < channels_.size(); ++axis) {
    const double amplitude = axis < 3 ? options.translation_amplitude : options.rotation_amplitude;
    std::vector<Sinusoid>& channel = channels_[axis];
    double weight_sum = 0.0;
    for (int k = 0; k < options.components; ++k) {
      Sinusoid s;
      s.amplitude = rng.Uniform(0.5, 1.0);
      s.frequency_hz = rng.Uniform(kLowestShare * options.cutoff_hz, options.cutoff_hz);
      s.phase = rng.Uniform(0.0, 2.0 * std::numbers::pi);
      weight_sum += s.amplitude;
      channel.push_back(s);
    }
    for (Sinusoid& s : channel) s.amplitude *= amplitude / weight_sum;
  }
}

Eigen::Matrix<double, 6, 1> HandShake::Channels(double t_s) const {
  Eigen::Matrix<double, 6, 1> values = Eigen::Matrix<double, 6, 1>::Zero();
  for (size_t axis = 0; axis < channels_.size(); ++axis) {
    for (const Sinusoid& s : channels_[axis]) {
      values[static_cast<Eigen::Index>(axis)] +=
          s.amplitude * std::sin(2.0 * std::numbers::pi * s.frequency_hz * t_s + s.phase);
    }
  }
  return values;
}

SE3d HandShake::Offset(double t_s) const {
  const Eigen::Matrix<double, 6, 1> c = Channels(t_s);
  return SE3d(Eigen::Matrix3d(ExpSO3(c.tail<3>())), Eigen::Vector3d(c.head<3>()));
}

}  // namespace simslam
