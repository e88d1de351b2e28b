// Sensor models applied to rendered frames: the shared tone curve, RGB
// noise, vignetting and auto-exposure, motion blur and rolling shutter over
// a render callback, and depth-camera noise (Kinect v1, ICL-NUIM). Every
// model is off by default and draws its randomness from a seed in its
// options, forked per frame and per row so results do not depend on threads.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/image.h"
#include "simslam/core/pose.h"
#include "simslam/renderer/renderer.h"

namespace simslam {

// ---------------------------------------------------------------- tone curve

// Frame::rgb from Frame::rgb_linear (3 channels): the filmic tone curve
// (when tone_map, else a clamp) and 8-bit sRGB, exactly as the embree
// backend maps each pixel (shading::FilmicToneCurve, LinearToSrgbByte), so
// re-tonemapped noisy images and the osmesa backend match it.
ImageRgb8 ToneMapToSrgb8(const ImageF32& rgb_linear, bool tone_map);

// ----------------------------------------------------------------- RGB models

struct RgbNoiseOptions {
  bool enabled = false;
  // Poisson-Gaussian model on linear values y (after exposure): variance
  // = shot_gain * y + read_variance. Defaults are a mid-range CMOS at unit
  // exposure (about 1 % noise at mid-grey, visible in dark corners).
  double shot_gain = 1e-3;
  double read_variance = 2e-5;

  bool IsValid(std::string* why) const;
};

enum class VignettingModel {
  kNone,
  kCos4,        // natural cos^4 falloff of the angle to the optical axis
  kPolynomial,  // 1 + k1 r^2 + k2 r^4 + k3 r^6, r = normalised radius (x-cx)/fx, (y-cy)/fy
};

struct VignettingOptions {
  std::string model = "none";        // none | cos4 | polynomial
  std::vector<double> coefficients;  // polynomial: k1, k2, k3 (missing ones are 0)

  bool IsValid(std::string* why) const;
};

struct AutoExposureOptions {
  bool enabled = false;
  double target_luminance = 0.18;  // linear mean luminance to reach (mid-grey)
  bool use_median = false;         // median is robust to lamps/windows; mean follows overall brightness
  double smoothing = 0.3;          // per-frame weight of the new gain in log space (1 = instant)
  double min_gain = 1.0 / 16.0;    // limits of the gain, like a camera's exposure range
  double max_gain = 16.0;

  bool IsValid(std::string* why) const;
};

struct RgbSensorOptions {
  RgbNoiseOptions noise;
  VignettingOptions vignetting;
  AutoExposureOptions auto_exposure;
  bool tone_map = true;  // as RenderOptions::tone_map, for re-tonemapping Frame::rgb
  uint64_t seed = 0;     // noise; forked per frame index and row

  bool IsValid(std::string* why) const;
};

// Multiplies rgb_linear (3 channels) by the vignetting falloff.
void ApplyVignetting(const VignettingOptions& options, const CameraModel& camera, ImageF32* rgb_linear);
// Falloff factor at pixel (x, y); 1 at the principal point for both models.
double VignettingFactor(const VignettingOptions& options, const CameraModel& camera, double x, double y);

// Adds Poisson-Gaussian noise to rgb_linear (clamped at 0 afterwards, as a
// sensor cannot read negative light). Row y uses Rng(seed).Fork(frame).Fork(y).
void AddRgbNoise(const RgbNoiseOptions& options, uint64_t seed, uint64_t frame_index, ImageF32* rgb_linear);

// Auto-exposure across a sequence: each call measures the frame's luminance,
// moves the gain towards target/measured (exponential smoothing in log
// space, so brightening and darkening are symmetric; the first frame jumps)
// and scales the frame. Keep one per sequence.
class AutoExposure {
 public:
  explicit AutoExposure(const AutoExposureOptions& options) : options_(options) {}
  // Returns the gain applied to this frame.
  double Apply(ImageF32* rgb_linear);
  double gain() const { return gain_; }

 private:
  AutoExposureOptions options_;
  double gain_ = 1.0;
  bool first_ = true;
};

// The RGB chain in sensor order: vignetting (optics), auto-exposure (gain
// set from the vignetted image), noise (sensor), then Frame::rgb re-made
// from the noisy rgb_linear. auto_exposure may be null when disabled.
void ApplyRgbSensorModel(const RgbSensorOptions& options, const CameraModel& camera, uint64_t frame_index,
                         AutoExposure* auto_exposure, Frame* frame);

// ------------------------------------------------- motion blur, rolling shutter

// Renders one frame at a pose (a Renderer bound to a camera, or a test stub).
using RenderFunction = std::function<Frame(const SE3d& T_world_camera)>;
// The camera pose at fraction u in [0, 1] of a shutter interval, for motion
// that follows a trajectory rather than the straight path between two poses.
using PoseAtFunction = std::function<SE3d(double u)>;
// Renders the frame exposed at fraction u in [0, 1] of a readout interval
// (a single render, or a motion-blurred one centred there).
using RenderAtFunction = std::function<Frame(double u)>;

struct MotionBlurOptions {
  int samples = 8;       // sub-frame renders averaged over the shutter interval
  bool tone_map = true;  // as RenderOptions::tone_map, for Frame::rgb of the average

  bool IsValid(std::string* why) const;
};

// Averages rgb_linear of `samples` renders at poses interpolated (simslam::
// Interpolate) at u = (i + 0.5) / samples over [T_world_camera_open,
// T_world_camera_close]. Ground-truth channels are never blurred: they come
// from a render at mid-exposure (u = 0.5, shared with a sub-frame when
// samples is odd). The average accumulates in double, so a static pose gives
// the single render bit for bit.
Frame RenderMotionBlur(const RenderFunction& render, const SE3d& T_world_camera_open,
                       const SE3d& T_world_camera_close, const MotionBlurOptions& options);
// The same with the sub-frame poses taken from T_world_camera_at(u): the
// ground-truth channels are rendered at T_world_camera_at(0.5) exactly.
Frame RenderMotionBlur(const RenderFunction& render, const PoseAtFunction& T_world_camera_at,
                       const MotionBlurOptions& options);

struct RollingShutterOptions {
  int time_samples = 8;  // K discrete renders across the readout; rows take the nearest

  bool IsValid(std::string* why) const;
};

// Row r of an H-row image is read at u_r = r / (H - 1) of the readout
// interval [T_world_camera_first_row, T_world_camera_last_row] (line delay =
// interval / (H - 1)). Approximation: K renders at u_k = k / (K - 1) and each
// row, all channels, copied from the render nearest in time, so a row's pose
// is off by at most half a sample spacing, 1 / (2 (K - 1)) of the motion.
Frame RenderRollingShutter(const RenderFunction& render, const SE3d& T_world_camera_first_row,
                           const SE3d& T_world_camera_last_row, const RollingShutterOptions& options);
// The same with the K renders made by render_at(u_k), so each may itself be
// motion-blurred around its readout time.
Frame RenderRollingShutter(const RenderAtFunction& render_at, const RollingShutterOptions& options);

// --------------------------------------------------------------- depth models

enum class DepthNoiseModel {
  kNone,      // depth passes through untouched
  kKinectV1,  // Nguyen, Izadi, Lovell 2012: axial + lateral Gaussian noise
  kIclNuim,   // Handa et al. 2014 / Barron-Malik 2013: shifted bilinear sample, quantised disparity
};

struct SensorModelOptions {
  std::string model = "none";  // none | kinect_v1 | icl_nuim

  // Limits of the sensor (depth_z, metres): 0 outside. Kinect v1 defaults.
  double min_depth = 0.4;
  double max_depth = 8.0;

  // kinect_v1 axial sigma_z = axial_base + axial_quadratic (z - axial_offset)^2
  //   + axial_angle_coeff / sqrt(z) * theta^2 / (pi/2 - theta)^2 (Nguyen et al. eq. 5).
  double axial_base = 0.0012;
  double axial_quadratic = 0.0019;
  double axial_offset = 0.4;
  double axial_angle_coeff = 0.0001;
  // kinect_v1 lateral sigma_L [px] = lateral_base + lateral_angle_coeff * theta / (pi/2 - theta):
  // the depth is read at a pixel shifted by N(0, sigma_L) in x and y.
  double lateral_base = 0.8;
  double lateral_angle_coeff = 0.035;

  // icl_nuim: the depth is bilinearly sampled at a pixel shifted by
  // N(0, pixel_shift_sigma) per axis, turned into disparity d = focal_baseline
  // / z, perturbed by N(0, disparity_sigma), quantised to disparity_step and
  // turned back. The defaults are ICL-NUIM's constants in SI units: their
  // 35130 / z[cm] is disparity in 1/8 px, so focal_baseline = 35130 / 8 / 100
  // px*m (585 px * 0.075 m) and their N(0, 1/6) in those units is 1/48 px.
  // Unlike their code we round to the nearest step (they add 0.5 before
  // rounding, which biases depth by half a step) and skip their whole-cm
  // pre-rounding of depth.
  double pixel_shift_sigma = 0.5;
  double focal_baseline = 35130.0 / 800.0;
  double disparity_step = 0.125;
  double disparity_sigma = 0.125 / 6.0;

  // Holes at depth discontinuities (both models): a pixel within
  // edge_hole_radius px of a neighbour pair whose depths differ by more than
  // edge_jump_ratio * z (or of a no-hit pixel) reads 0. Radius 0 = off.
  int edge_hole_radius = 1;
  double edge_jump_ratio = 0.05;

  // Dropout at grazing incidence (both models): the probability of a 0
  // reading rises as ((theta - start) / (full - start))^2 from 0 at
  // dropout_start_angle to 1 at dropout_full_angle (radians, angle between
  // the pixel ray and the surface normal). start >= pi/2 = off.
  double dropout_start_angle = 1.2217;  // 70 degrees
  double dropout_full_angle = 1.5010;   // 86 degrees

  uint64_t seed = 0;  // forked per frame index and row

  bool IsValid(std::string* why) const;
  // The parameters of the chosen model as (key, value) pairs in this
  // struct's field names, for the dataset's calibration.yaml; only "model"
  // for none.
  std::vector<std::pair<std::string, std::string>> Describe() const;
};

// Parses "none" | "kinect_v1" | "icl_nuim"; throws InputError otherwise.
DepthNoiseModel ParseDepthNoiseModel(const std::string& name);

// Noisy depth_z from a frame's depth_z and normal channels (normal may be
// empty: incidence angle 0). rays is RayTable::Build(camera) and
// T_world_camera the pose the frame was rendered at (normals are in the
// world frame). Row y uses Rng(options.seed).Fork(frame_index).Fork(y).
ImageF32 ApplyDepthSensorModel(const SensorModelOptions& options, const Frame& frame, const RayTable& rays,
                               const SE3d& T_world_camera, uint64_t frame_index);

}  // namespace simslam
