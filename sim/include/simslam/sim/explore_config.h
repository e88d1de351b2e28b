// The `simslam explore` config: scene, camera, renderer, the depth the SLAM
// sees, the robot (size, mount height, motion limits, actuation noise, start),
// the action mode, the policy and the pose it uses, the step budget and the
// scoring grid, parsed with file:line errors (docs/explore.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "simslam/core/camera.h"
#include "simslam/depth/depth_provider.h"
#include "simslam/explore/policy.h"
#include "simslam/renderer/renderer.h"
#include "simslam/renderer/sensor.h"
#include "simslam/slam/slam_options.h"
#include "simslam/trajectories/motion.h"

namespace simslam {

struct RobotOptions {
  double radius = 0.18;              // m, a round base (TurtleBot 2 / LoCoBot class)
  double height = 0.9;               // m; obstacles between obstacle_min_height and this block the robot
  double obstacle_min_height = 0.1;  // m above the floor: thresholds and rugs below it do not block
  double camera_height = 0.8;  // m, the camera's mount height above the floor (level, at the base's centre)
  double forward_step = 0.25;  // m, the discrete forward action (Habitat's)
  double turn_step = 0.17453292519943295;  // rad, the discrete turn (10 deg, Habitat's)
  // Continuous mode: v in [0, max_speed], |omega| <= max_angular_speed, with
  // the acceleration limits between control periods (DiffDriveOptions).
  DiffDriveOptions drive;
  double control_rate_hz = 10.0;  // continuous commands per second; one step = one period
  // Actuation noise, Gaussian and seeded: on every forward distance (m) and
  // on every heading change (rad), both discrete and continuous. About a
  // LoCoBot's odometry error per step.
  double forward_sigma = 0.01;
  double turn_sigma = 0.008726646259971648;  // 0.5 deg
  // Start body pose (x, y, yaw rad) in the world; nullopt = sampled (seeded)
  // on a free, reachable spot of the GT grid.
  std::optional<Eigen::Vector3d> start;

  bool IsValid(std::string* why) const;
};

struct ScoringOptions {
  double grid_resolution = 0.05;  // m per cell of the GT grid and the coverage count (the GT grid's usual)
  // Coverage counts what the exact depth sees within this range (m): the
  // SLAM's dense map stops at 4 m, so farther cells are glimpsed, not explored.
  double max_range = 4.0;
  int ray_stride = 2;             // px between the coverage rays (both axes)
  double floor_tolerance = 0.03;  // m: a depth point this close to the floor frees its cell

  bool IsValid(std::string* why) const;
};

enum class PoseSource {
  kSlam,    // the policy gets the SLAM's pose and live grid
  kOracle,  // the true pose and a grid from exact depth at true poses (upper bound)
};
const char* PoseSourceName(PoseSource source);
std::optional<PoseSource> ParsePoseSource(const std::string& name);

struct ExploreConfig {
  std::string path;  // the config file
  std::string text;  // its bytes (the scene seed is patched in this text for batch runs)
  bool scene_procedural = false;
  uint64_t scene_seed = 1;

  CameraModel camera = CameraModel::FromHfov(320, 240, 1.5707963267948966);  // 320x240, hfov 90 deg
  std::string backend = "embree";
  RenderOptions render = RenderOptions::Preset("fast");
  SensorModelOptions depth_sensor;  // model none: no depth sensor model
  // What the SLAM and the policy's obstacle layer see as depth: gt (exact),
  // sensor (depth_sensor's noisy depth; the default when it has a model) or
  // mono (the network of depth_provider.model_path, from the RGB alone).
  std::string depth_source = "gt";
  DepthProviderOptions depth_provider;
  RobotOptions robot;
  ActionMode actions = ActionMode::kDiscrete;
  std::string policy = "frontier";  // frontier | random | external
  PolicyOptions policy_options;     // mode, seed and robot sizes are filled in from the rest
  PoseSource pose = PoseSource::kSlam;
  int steps = 1000;   // step budget (ANS's 1000)
  uint64_t seed = 1;  // actuation noise, start pose, render jitter, sensor noise, random policy
  // Mapping inline (SlamOptions local_ba.threaded = false) so the same config
  // and seed give the same run byte for byte.
  bool deterministic = true;
  SlamOptions slam;
  std::string slam_config;  // the slam: file it came from; empty = built-in defaults
  ScoringOptions scoring;

  bool IsValid(std::string* why) const;
};

struct ExploreOverrides {
  std::optional<std::string> policy;       // --policy
  std::optional<std::string> agent;        // --agent (external policy's command)
  std::optional<std::string> pose;         // --pose
  std::optional<std::string> actions;      // --actions
  std::optional<int> steps;                // --steps
  std::optional<uint64_t> seed;            // --seed: run seed and scene seed alike
  std::optional<std::string> depth;        // --depth
  std::optional<std::string> depth_model;  // --depth-model (relative to the working folder)
};

// Parses CONFIG.yaml (+ overrides); InputError "file:line: key: problem".
ExploreConfig LoadExploreConfig(const std::string& path, const ExploreOverrides& overrides = {});

}  // namespace simslam
