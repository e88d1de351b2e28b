// CONFIG.yaml of `simslam explore` -> ExploreConfig (see explore_config.h).
// Angles are degrees in YAML and radians in the options.
#include "simslam/sim/explore_config.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "config_checks.h"
#include "config_include.h"
#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/scenes/procedural.h"

namespace simslam {
namespace {

using config_checks::Fail;
using config_checks::Number;
using config_checks::Validate;

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr int kMaxImageSide = 4096;
constexpr int kMaxSteps = 10000000;

// Explore cameras are level pinholes: a size and a field of view.
CameraModel ParseCamera(const ConfigNode& node) {
  node.ExpectKeys({"width", "height", "hfov_deg"});
  const int width = node.Get<int>("width", 320);
  const int height = node.Get<int>("height", 240);
  if (width < 8 || width > kMaxImageSide) node["width"].Fail("must be in [8, 4096]");
  if (height < 8 || height > kMaxImageSide) node["height"].Fail("must be in [8, 4096]");
  const double hfov = Number(node, "hfov_deg", 90.0);
  if (!(hfov > 0.0 && hfov < 180.0)) node["hfov_deg"].Fail("must be in (0, 180)");
  return CameraModel::FromHfov(width, height, hfov * kDegToRad);
}

void ParseRenderer(const ConfigNode& node, ExploreConfig* config) {
  node.ExpectKeys({"backend", "preset"});
  config->backend = node.Get<std::string>("backend", config->backend);
  if (config->backend != "embree" && config->backend != "osmesa") {
    node["backend"].Fail("unknown backend '" + config->backend + "' (embree, osmesa)");
  }
  const std::string preset = node.Get<std::string>("preset", "fast");
  if (preset != "fast" && preset != "quality")
    node["preset"].Fail("unknown preset '" + preset + "' (fast, quality)");
  config->render = RenderOptions::Preset(preset);
}

void ParseSensor(const ConfigNode& node, SensorModelOptions* depth) {
  node.ExpectKeys({"depth"});
  if (!node.Has("depth")) return;
  const ConfigNode d = node["depth"];
  d.ExpectKeys({"model", "min_depth", "max_depth"});
  depth->model = d.Get<std::string>("model", depth->model);
  if (depth->model != "none" && depth->model != "kinect_v1" && depth->model != "icl_nuim") {
    d["model"].Fail("unknown depth model '" + depth->model + "' (none, kinect_v1, icl_nuim)");
  }
  depth->min_depth = Number(d, "min_depth", depth->min_depth);
  depth->max_depth = Number(d, "max_depth", depth->max_depth);
  std::string why;
  if (!depth->IsValid(&why)) d.Fail(why);
}

// depth: {source: gt|sensor|mono, model: PATH (relative to the config), refine: bool}
void ParseDepth(const ConfigNode& node, ExploreConfig* config) {
  node.ExpectKeys({"source", "model", "refine"});
  config->depth_source = node.Get<std::string>("source", config->depth_source);
  if (node.Has("model"))
    config->depth_provider.model_path = node.ResolvePath(node["model"].As<std::string>());
  config->depth_provider.refine = node.Get<bool>("refine", config->depth_provider.refine);
}

void ParseRobot(const ConfigNode& node, RobotOptions* robot) {
  node.ExpectKeys({"radius", "height", "obstacle_min_height", "camera_height", "forward_step",
                   "turn_step_deg", "max_speed", "max_angular_speed_deg", "max_acceleration",
                   "max_angular_acceleration_deg", "control_rate_hz", "forward_sigma", "turn_sigma_deg",
                   "start"});
  robot->radius = Number(node, "radius", robot->radius);
  robot->height = Number(node, "height", robot->height);
  robot->obstacle_min_height = Number(node, "obstacle_min_height", robot->obstacle_min_height);
  robot->camera_height = Number(node, "camera_height", robot->camera_height);
  robot->forward_step = Number(node, "forward_step", robot->forward_step);
  robot->turn_step = kDegToRad * Number(node, "turn_step_deg", robot->turn_step / kDegToRad);
  DiffDriveOptions& drive = robot->drive;
  drive.max_speed = Number(node, "max_speed", drive.max_speed);
  drive.max_angular_speed =
      kDegToRad * Number(node, "max_angular_speed_deg", drive.max_angular_speed / kDegToRad);
  drive.max_acceleration = Number(node, "max_acceleration", drive.max_acceleration);
  drive.max_angular_acceleration =
      kDegToRad * Number(node, "max_angular_acceleration_deg", drive.max_angular_acceleration / kDegToRad);
  robot->control_rate_hz = Number(node, "control_rate_hz", robot->control_rate_hz);
  robot->forward_sigma = Number(node, "forward_sigma", robot->forward_sigma);
  robot->turn_sigma = kDegToRad * Number(node, "turn_sigma_deg", robot->turn_sigma / kDegToRad);
  if (node.Has("start")) {
    const std::vector<double> start = node["start"].As<std::vector<double>>();
    if (start.size() != 3 || !std::isfinite(start[0]) || !std::isfinite(start[1]) ||
        !std::isfinite(start[2])) {
      node["start"].Fail("need [x, y, yaw_deg] (world metres, degrees)");
    }
    robot->start = Eigen::Vector3d(start[0], start[1], start[2] * kDegToRad);
  }
  Validate(node, *robot);
}

void ParsePolicy(const ConfigNode& node, ExploreConfig* config) {
  node.ExpectKeys({"name", "agent", "agent_timeout_s", "replan_interval_steps", "goal_hysteresis",
                   "progress_timeout_steps", "progress_min_m", "blacklist_radius_m", "spin_before_done",
                   "return_to_start", "min_frontier_size_m", "gain_scale", "potential_scale",
                   "inflation_radius_m", "unknown_cost", "lookahead_m", "goal_tolerance_m"});
  PolicyOptions& p = config->policy_options;
  config->policy = node.Get<std::string>("name", config->policy);
  p.agent_command = node.Get<std::string>("agent", p.agent_command);
  p.agent_timeout_s = Number(node, "agent_timeout_s", p.agent_timeout_s);
  p.replan_interval_steps = node.Get<int>("replan_interval_steps", p.replan_interval_steps);
  p.goal_hysteresis = Number(node, "goal_hysteresis", p.goal_hysteresis);
  p.progress_timeout_steps = node.Get<int>("progress_timeout_steps", p.progress_timeout_steps);
  p.progress_min_m = Number(node, "progress_min_m", p.progress_min_m);
  p.blacklist_radius_m = Number(node, "blacklist_radius_m", p.blacklist_radius_m);
  p.spin_before_done = node.Get<bool>("spin_before_done", p.spin_before_done);
  p.return_to_start = node.Get<bool>("return_to_start", p.return_to_start);
  p.frontier.min_frontier_size_m = Number(node, "min_frontier_size_m", p.frontier.min_frontier_size_m);
  p.frontier.gain_scale = Number(node, "gain_scale", p.frontier.gain_scale);
  p.frontier.potential_scale = Number(node, "potential_scale", p.frontier.potential_scale);
  p.costmap.inflation_radius_m = Number(node, "inflation_radius_m", p.costmap.inflation_radius_m);
  p.costmap.unknown_cost = Number(node, "unknown_cost", p.costmap.unknown_cost);
  p.controller.lookahead_m = Number(node, "lookahead_m", p.controller.lookahead_m);
  p.controller.goal_tolerance_m = Number(node, "goal_tolerance_m", p.controller.goal_tolerance_m);
}

void ParseScoring(const ConfigNode& node, ScoringOptions* scoring) {
  node.ExpectKeys({"grid_resolution", "max_range", "ray_stride", "floor_tolerance"});
  scoring->grid_resolution = Number(node, "grid_resolution", scoring->grid_resolution);
  scoring->max_range = Number(node, "max_range", scoring->max_range);
  scoring->ray_stride = node.Get<int>("ray_stride", scoring->ray_stride);
  scoring->floor_tolerance = Number(node, "floor_tolerance", scoring->floor_tolerance);
  Validate(node, *scoring);
}

std::optional<ActionMode> ParseActionMode(const std::string& name) {
  if (name == "discrete") return ActionMode::kDiscrete;
  if (name == "continuous") return ActionMode::kContinuous;
  return std::nullopt;
}

// What the rest of the config decides for the policy: the robot's size and
// limits, the action mode and the seed.
void FillPolicyOptions(ExploreConfig* config) {
  PolicyOptions& p = config->policy_options;
  p.mode = config->actions;
  p.seed = config->seed;
  p.costmap.robot_radius_m = config->robot.radius;
  p.controller.max_v_mps = config->robot.drive.max_speed;
  p.controller.max_omega_radps = config->robot.drive.max_angular_speed;
  p.controller.forward_step_m = config->robot.forward_step;
  p.controller.turn_step_rad = config->robot.turn_step;
  // The local obstacle layer: the camera's nominal mount, the robot's band
  // (from half the blocking height, so floor noise stays out and low
  // obstacles are kept), its braking.
  p.local.camera_height_m = config->robot.camera_height;
  p.local.min_height_m = 0.5 * config->robot.obstacle_min_height;
  p.local.max_height_m = config->robot.height;
  p.local.brake_mps2 = config->robot.drive.max_acceleration;
}

}  // namespace

const char* PoseSourceName(PoseSource source) { return source == PoseSource::kSlam ? "slam" : "oracle"; }

std::optional<PoseSource> ParsePoseSource(const std::string& name) {
  if (name == "slam") return PoseSource::kSlam;
  if (name == "oracle") return PoseSource::kOracle;
  return std::nullopt;
}

bool RobotOptions::IsValid(std::string* why) const {
  if (!(radius > 0.0 && radius <= 1.0)) return Fail(why, "radius: must be in (0, 1] m");
  if (!(obstacle_min_height >= 0.0)) return Fail(why, "obstacle_min_height: must be >= 0");
  if (!(height > obstacle_min_height)) return Fail(why, "height: must be above obstacle_min_height");
  // The collision body is a stack of spheres of the radius inside the band.
  if (!(height - obstacle_min_height >= 2.0 * radius)) {
    return Fail(why,
                "height: must be at least obstacle_min_height + 2 radius (the body's spheres fit the band)");
  }
  if (!(camera_height > 0.0 && camera_height <= height)) {
    return Fail(why, "camera_height: must be in (0, height]: the camera sits on the robot");
  }
  if (!(forward_step > 0.0 && forward_step <= 1.0)) return Fail(why, "forward_step: must be in (0, 1] m");
  if (!(turn_step > 0.0 && turn_step <= std::numbers::pi))
    return Fail(why, "turn_step_deg: must be in (0, 180]");
  std::string reason;
  if (!drive.IsValid(&reason)) return Fail(why, reason);
  if (!(control_rate_hz > 0.0 && control_rate_hz <= 1000.0))
    return Fail(why, "control_rate_hz: must be in (0, 1000]");
  if (!(forward_sigma >= 0.0)) return Fail(why, "forward_sigma: must be >= 0");
  if (!(turn_sigma >= 0.0)) return Fail(why, "turn_sigma_deg: must be >= 0");
  return true;
}

bool ScoringOptions::IsValid(std::string* why) const {
  if (!(grid_resolution >= 0.01 && grid_resolution <= 0.5))
    return Fail(why, "grid_resolution: must be in [0.01, 0.5] m");
  if (!(max_range > 0.0)) return Fail(why, "max_range: must be > 0");
  if (ray_stride < 1 || ray_stride > 64) return Fail(why, "ray_stride: must be in [1, 64]");
  if (!(floor_tolerance > 0.0)) return Fail(why, "floor_tolerance: must be > 0");
  return true;
}

bool ExploreConfig::IsValid(std::string* why) const {
  std::string reason;
  if (!camera.IsValid(&reason)) return Fail(why, "camera." + reason);
  if (!render.IsValid(&reason)) return Fail(why, "renderer." + reason);
  if (!depth_sensor.IsValid(&reason)) return Fail(why, "sensor.depth." + reason);
  if (depth_source != "gt" && depth_source != "sensor" && depth_source != "mono")
    return Fail(why, "depth.source: unknown source '" + depth_source + "' (gt, sensor or mono)");
  if (depth_source == "sensor" && depth_sensor.model == "none")
    return Fail(
        why, "depth.source: sensor needs a depth sensor model (sensor.depth.model: kinect_v1 or icl_nuim)");
  if (!depth_provider.IsValid(&reason)) return Fail(why, "depth." + reason);
  if (depth_source == "mono" && depth_provider.model_path.empty())
    return Fail(why,
                "depth.source: mono needs the network (depth.model or --depth-model, e.g. "
                "depth/models/fastdepth_sim.onnx)");
  if (!robot.IsValid(&reason)) return Fail(why, "robot." + reason);
  if (!scoring.IsValid(&reason)) return Fail(why, "scoring." + reason);
  if (!(scoring.floor_tolerance < robot.obstacle_min_height)) {
    return Fail(why, "scoring.floor_tolerance: must be below robot.obstacle_min_height");
  }
  if (!slam.IsValid(&reason)) return Fail(why, "slam." + reason);
  if (!policy_options.IsValid(&reason)) return Fail(why, "policy." + reason);
  if (steps < 1 || steps > kMaxSteps) return Fail(why, "steps: must be in [1, 10000000]");
  if (policy == "external" && policy_options.agent_command.empty()) {
    return Fail(why, "policy: the external policy needs an agent command (policy.agent or --agent)");
  }
  return true;
}

ExploreConfig LoadExploreConfig(const std::string& path, const ExploreOverrides& overrides) {
  ExploreConfig config;
  config.path = path;
  const ConfigNode root = ConfigNode::LoadFile(path);
  config.text = config_include::WithNamedFiles(ReadFileBytes(path), root, {"scene"});
  root.ExpectKeys({"scene", "camera", "renderer", "sensor", "robot", "actions", "policy", "pose", "steps",
                   "seed", "deterministic", "slam", "scoring", "depth"});
  if (root["scene"].IsNull()) root.Fail("missing required key 'scene'");
  // Inline, or the scene YAML it names (configs/scenes/*.yaml).
  const ConfigNode scene = config_include::Section(root, "scene");
  if (!scene.IsMap()) scene.Fail("expected a map with a scene 'type' (the keys of configs/scenes/*.yaml)");
  config.scene_procedural = scene.Require<std::string>("type") == "procedural";
  config.scene_seed = scene.Get<uint64_t>("seed", ProceduralOptions{}.seed);

  if (root.Has("camera")) config.camera = ParseCamera(root["camera"]);
  if (root.Has("renderer")) ParseRenderer(root["renderer"], &config);
  if (root.Has("sensor")) ParseSensor(root["sensor"], &config.depth_sensor);
  // A depth sensor model in the config is what the SLAM sees unless depth.source says otherwise.
  if (config.depth_sensor.model != "none") config.depth_source = "sensor";
  if (root.Has("depth")) ParseDepth(root["depth"], &config);
  if (root.Has("robot")) ParseRobot(root["robot"], &config.robot);
  std::string actions = root.Get<std::string>("actions", "discrete");
  std::string pose = root.Get<std::string>("pose", "slam");
  if (root.Has("policy")) ParsePolicy(root["policy"], &config);
  config.steps = root.Get<int>("steps", config.steps);
  if (config.steps < 1 || config.steps > kMaxSteps) root["steps"].Fail("must be in [1, 10000000]");
  config.seed = root.Get<uint64_t>("seed", config.seed);
  config.deterministic = root.Get<bool>("deterministic", config.deterministic);
  if (root.Has("slam")) {
    config.slam_config = root["slam"].ResolvePath(root["slam"].As<std::string>());
    config.slam = ParseSlamOptions(ConfigNode::LoadFile(config.slam_config));
  }
  if (root.Has("scoring")) ParseScoring(root["scoring"], &config.scoring);

  if (overrides.policy) config.policy = *overrides.policy;
  if (overrides.agent) config.policy_options.agent_command = *overrides.agent;
  if (overrides.pose) pose = *overrides.pose;
  if (overrides.actions) actions = *overrides.actions;
  if (overrides.steps) {
    if (*overrides.steps < 1 || *overrides.steps > kMaxSteps)
      throw InputError("--steps: must be in [1, 10000000]");
    config.steps = *overrides.steps;
  }
  if (overrides.depth) config.depth_source = *overrides.depth;
  if (overrides.depth_model) config.depth_provider.model_path = *overrides.depth_model;
  if (overrides.seed) {
    config.seed = *overrides.seed;
    config.scene_seed = *overrides.seed;
  }
  const std::vector<std::string> names = PolicyNames();
  if (std::find(names.begin(), names.end(), config.policy) == names.end()) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    const std::string message = "unknown policy '" + config.policy + "' (" + list + ")";
    if (overrides.policy) throw InputError("--policy: " + message);
    root["policy"]["name"].Fail(message);
  }
  const std::optional<PoseSource> source = ParsePoseSource(pose);
  if (!source) {
    if (overrides.pose) throw InputError("--pose: unknown pose source '" + pose + "' (slam, oracle)");
    root["pose"].Fail("unknown pose source '" + pose + "' (slam, oracle)");
  }
  config.pose = *source;
  const std::optional<ActionMode> mode = ParseActionMode(actions);
  if (!mode) {
    if (overrides.actions)
      throw InputError("--actions: unknown mode '" + actions + "' (discrete, continuous)");
    root["actions"].Fail("unknown mode '" + actions + "' (discrete, continuous)");
  }
  config.actions = *mode;
  if (config.deterministic) config.slam.local_ba.threaded = false;
  FillPolicyOptions(&config);
  std::string why;
  if (!config.IsValid(&why)) throw InputError(root.Location() + ": " + why);
  return config;
}

}  // namespace simslam
