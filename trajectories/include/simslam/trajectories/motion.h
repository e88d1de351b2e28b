// Motion models that turn a path into camera motion: a planar
// differential-drive robot (unicycle following the path within speed,
// acceleration and turn-rate limits, optional pitch/roll wobble) and a
// hand-held camera's band-limited shake.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "simslam/core/pose.h"
#include "simslam/trajectories/spline.h"

namespace simslam {

// q_world_camera of an OpenCV camera on a z-up body: yaw about world z (0 =
// looking along +x), pitch positive nose up, roll positive right side down.
// Zero pitch and roll give a level horizon.
Eigen::Quaterniond CameraRotationFromYawPitchRoll(double yaw, double pitch, double roll);

struct DiffDriveOptions {
  double max_speed = 0.5;                 // m/s, forward only (a TurtleBot-class base)
  double max_acceleration = 0.5;          // m/s^2, |dv/dt| of the forward speed
  double max_angular_speed = 1.0;         // rad/s, |yaw rate|
  double max_angular_acceleration = 2.0;  // rad/s^2, |d(yaw rate)/dt|
  double look_ahead = 0.1;       // m, pure-pursuit carrot: shorter cuts corners less, too short oscillates
  double goal_tolerance = 0.02;  // m, the robot stops this close to the path's end

  bool IsValid(std::string* why) const;
};

// The robot body on the floor plane at one output instant.
struct PlanarState {
  double t_s = 0.0;  // seconds since the start
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double yaw = 0.0;       // heading, rad, 0 = +x
  double speed = 0.0;     // m/s
  double yaw_rate = 0.0;  // rad/s
};

struct DiffDriveResult {
  std::vector<PlanarState> states;  // at rate_hz from rest at the path's start to rest at its end
  bool reached_goal = false;        // false: gave up (the path needs motion a unicycle cannot make)
  double max_tracking_error_m = 0;  // largest distance between the robot and the path
};

// Follows the path's x-y projection with a pure-pursuit unicycle controller,
// integrated at 10 substeps per output frame. The forward speed is planned
// ahead (slower where the path curves, so the turn rate stays feasible, and a
// ramp down to the end); every limit is enforced on every substep, so finite
// differences of the output obey them too.
DiffDriveResult SimulateDiffDrive(const CatmullRomPath& path, const DiffDriveOptions& options,
                                  double rate_hz);

// Pitch and roll sinusoids (seeded phases) for a robot camera rocking on its
// suspension; roll runs at a different frequency so the two never lock.
class Wobble {
 public:
  Wobble(double amplitude_rad, double frequency_hz, uint64_t seed);
  double Pitch(double t_s) const;
  double Roll(double t_s) const;

 private:
  double amplitude_, frequency_hz_, pitch_phase_, roll_phase_;
};

struct ShakeOptions {
  double translation_amplitude = 0.005;  // m, bound on each camera-axis offset (hand tremor is mm-scale)
  double rotation_amplitude = 0.00873;   // rad (0.5 deg), bound on each axis of the rotation offset
  double cutoff_hz = 2.0;                // no component above this: slow sway, not sensor vibration
  int components = 4;                    // sinusoids per axis; more looks less periodic

  bool IsValid(std::string* why) const;
};

// Band-limited shake: each of the six camera-frame axes is a sum of
// `components` sinusoids with seeded frequencies in [cutoff / 5, cutoff],
// phases and weights; the weights sum to the amplitude, which therefore
// bounds the axis, and no frequency exceeds the cut-off.
class HandShake {
 public:
  HandShake(const ShakeOptions& options, uint64_t seed);
  // Translation (m) and rotation vector (rad) in the camera frame at t.
  Eigen::Matrix<double, 6, 1> Channels(double t_s) const;
  // T_camera_shaken, applied as T_world_camera * Offset(t).
  SE3d Offset(double t_s) const;

 private:
  struct Sinusoid {
    double amplitude, frequency_hz, phase;
  };
  std::array<std::vector<Sinusoid>, 6> channels_;
};

}  // namespace simslam
