// CONFIG.yaml of `simslam generate` -> GenerateConfig (see generate_config.h).
// Angles are degrees in YAML and radians in the options.
#include "simslam/sim/generate_config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "config_checks.h"
#include "config_include.h"
#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/scenes/procedural.h"
#include "simslam/scenes/scene_config.h"

namespace simslam {
namespace {

using config_checks::Fail;
using config_checks::Number;
using config_checks::Validate;

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr int kMaxSets = 100000;
// Frames a run may ask for: 10^7 is ~4 days at 30 Hz.
constexpr int64_t kMaxFrames = 10'000'000;
// Ranges of the numbers that have no tighter rule (docs/generate.md).
constexpr NumberRange kFocalPx{0.0, 1e6, true};
constexpr NumberRange kPrincipalPointPx{-1e6, 1e6};
constexpr NumberRange kLengthM{0.0, 100.0, true};
constexpr NumberRange kSensorCoeff{0.0, 100.0};

CameraModel ParseCamera(const ConfigNode& node) {
  if (node.IsNull()) node.Fail("missing required key 'camera'");
  node.ExpectKeys({"width", "height", "fx", "fy", "cx", "cy", "hfov_deg", "distortion", "coeffs"});
  if (!node.Has("width")) node.Fail("missing required key 'width'");
  if (!node.Has("height")) node.Fail("missing required key 'height'");
  const int width = static_cast<int>(GetIntegerInRange(node, "width", 0, 1, kMaxCameraSide, "px"));
  const int height = static_cast<int>(GetIntegerInRange(node, "height", 0, 1, kMaxCameraSide, "px"));
  if (int64_t{width} * height > kMaxCameraPixels) {
    node.Fail("camera size " + std::to_string(width) + "x" + std::to_string(height) + " is more than " +
              std::to_string(kMaxCameraPixels) + " pixels (4096x4096): each frame needs ~100 bytes a pixel");
  }
  CameraModel camera;
  if (node.Has("hfov_deg")) {
    for (const char* key : {"fx", "fy", "cx", "cy"}) {
      if (node.Has(key)) node[key].Fail("give hfov_deg or fx/fy/cx/cy, not both");
    }
    const double hfov = Number(node, "hfov_deg", 90.0);
    if (!(hfov > 0.0 && hfov < 180.0)) node["hfov_deg"].Fail("must be in (0, 180)");
    camera = CameraModel::FromHfov(width, height, hfov * kDegToRad);
  } else {
    if (!node.Has("fx")) node.Fail("missing required key 'fx' (or give hfov_deg)");
    camera.width = width;
    camera.height = height;
    camera.fx = GetNumberInRange(node, "fx", 0.0, kFocalPx, "px");
    camera.fy = GetNumberInRange(node, "fy", camera.fx, kFocalPx, "px");
    camera.cx = GetNumberInRange(node, "cx", 0.5 * (width - 1), kPrincipalPointPx, "px");
    camera.cy = GetNumberInRange(node, "cy", 0.5 * (height - 1), kPrincipalPointPx, "px");
  }
  const std::string distortion = node.Get<std::string>("distortion", "none");
  const std::optional<DistortionModel> model = ParseDistortionModel(distortion);
  if (!model) node["distortion"].Fail("unknown distortion '" + distortion + "' (none, radtan, equidistant)");
  camera.distortion = *model;
  camera.coeffs = node.Get<std::vector<double>>("coeffs", {});
  if (camera.distortion == DistortionModel::kNone && !camera.coeffs.empty()) {
    node["coeffs"].Fail("coefficients need a distortion model (radtan or equidistant)");
  }
  std::string why;
  if (!camera.IsValid(&why)) node.Fail(why);
  return camera;
}

void ParseRenderer(const ConfigNode& node, GenerateConfig* config) {
  node.ExpectKeys({"backend", "preset", "samples_per_pixel", "area_light_samples", "ao_samples",
                   "ao_distance", "exposure", "tone_map", "band_rows", "shadow_patch_size"});
  config->backend = node.Get<std::string>("backend", config->backend);
  if (config->backend != "embree" && config->backend != "osmesa") {
    node["backend"].Fail("unknown backend '" + config->backend + "' (embree, osmesa)");
  }
  const std::string preset = node.Get<std::string>("preset", config->render.preset);
  if (preset != "fast" && preset != "quality")
    node["preset"].Fail("unknown preset '" + preset + "' (fast, quality)");
  RenderOptions& r = config->render;
  r = RenderOptions::Preset(preset);
  r.samples_per_pixel = node.Get<int>("samples_per_pixel", r.samples_per_pixel);
  r.area_light_samples = node.Get<int>("area_light_samples", r.area_light_samples);
  r.ao_samples = node.Get<int>("ao_samples", r.ao_samples);
  r.ao_distance = static_cast<float>(GetNumberInRange(node, "ao_distance", r.ao_distance, kLengthM, "m"));
  r.exposure = static_cast<float>(GetNumberInRange(node, "exposure", r.exposure, {0.0, 1e3, true}));
  r.tone_map = node.Get<bool>("tone_map", r.tone_map);
  r.band_rows = node.Get<int>("band_rows", r.band_rows);
  r.shadow_patch_size = static_cast<float>(Number(node, "shadow_patch_size", r.shadow_patch_size));
  Validate(node, r);
}

void ParseDepthSensor(const ConfigNode& node, SensorModelOptions* depth) {
  node.ExpectKeys({"model", "min_depth", "max_depth", "axial_base", "axial_quadratic", "axial_offset",
                   "axial_angle_coeff", "lateral_base", "lateral_angle_coeff", "pixel_shift_sigma",
                   "focal_baseline", "disparity_step", "disparity_sigma", "edge_hole_radius",
                   "edge_jump_ratio", "dropout_start_angle_deg", "dropout_full_angle_deg"});
  depth->model = node.Get<std::string>("model", depth->model);
  if (depth->model != "none" && depth->model != "kinect_v1" && depth->model != "icl_nuim") {
    node["model"].Fail("unknown depth model '" + depth->model + "' (none, kinect_v1, icl_nuim)");
  }
  const bool kinect = depth->model == "kinect_v1";
  const bool icl = depth->model == "icl_nuim";
  const auto only = [&](std::initializer_list<const char*> keys, bool allowed, const char* model) {
    for (const char* key : keys) {
      if (node.Has(key) && !allowed) node[key].Fail(std::string("only allowed with model: ") + model);
    }
  };
  only({"axial_base", "axial_quadratic", "axial_offset", "axial_angle_coeff", "lateral_base",
        "lateral_angle_coeff"},
       kinect, "kinect_v1");
  only({"pixel_shift_sigma", "focal_baseline", "disparity_step", "disparity_sigma"}, icl, "icl_nuim");
  only({"min_depth", "max_depth", "edge_hole_radius", "edge_jump_ratio", "dropout_start_angle_deg",
        "dropout_full_angle_deg"},
       kinect || icl, "kinect_v1 or icl_nuim");
  // Depth PNGs hold at most 65535 / 5000 = 13.1 m; 1 km bounds a typo.
  depth->min_depth = GetNumberInRange(node, "min_depth", depth->min_depth, {0.0, 1e3}, "m");
  depth->max_depth = GetNumberInRange(node, "max_depth", depth->max_depth, {0.0, 1e3, true}, "m");
  depth->axial_base = GetNumberInRange(node, "axial_base", depth->axial_base, kSensorCoeff);
  depth->axial_quadratic = GetNumberInRange(node, "axial_quadratic", depth->axial_quadratic, kSensorCoeff);
  depth->axial_offset = GetNumberInRange(node, "axial_offset", depth->axial_offset, kSensorCoeff);
  depth->axial_angle_coeff =
      GetNumberInRange(node, "axial_angle_coeff", depth->axial_angle_coeff, kSensorCoeff);
  depth->lateral_base = GetNumberInRange(node, "lateral_base", depth->lateral_base, kSensorCoeff);
  depth->lateral_angle_coeff =
      GetNumberInRange(node, "lateral_angle_coeff", depth->lateral_angle_coeff, kSensorCoeff);
  depth->pixel_shift_sigma =
      GetNumberInRange(node, "pixel_shift_sigma", depth->pixel_shift_sigma, kSensorCoeff, "px");
  depth->focal_baseline =
      GetNumberInRange(node, "focal_baseline", depth->focal_baseline, {0.0, 1e6, true}, "px m");
  depth->disparity_step =
      GetNumberInRange(node, "disparity_step", depth->disparity_step, {0.0, 100.0, true}, "px");
  depth->disparity_sigma =
      GetNumberInRange(node, "disparity_sigma", depth->disparity_sigma, kSensorCoeff, "px");
  depth->edge_hole_radius = node.Get<int>("edge_hole_radius", depth->edge_hole_radius);
  depth->edge_jump_ratio =
      GetNumberInRange(node, "edge_jump_ratio", depth->edge_jump_ratio, {0.0, 100.0, true});
  depth->dropout_start_angle =
      kDegToRad * Number(node, "dropout_start_angle_deg", depth->dropout_start_angle / kDegToRad);
  depth->dropout_full_angle =
      kDegToRad * Number(node, "dropout_full_angle_deg", depth->dropout_full_angle / kDegToRad);
  std::string why;
  if (!depth->IsValid(&why)) node.Fail(why);
}

// sensor.rgb.motion_blur and sensor.rgb.rolling_shutter. A camera cannot
// expose or read out for longer than its frame interval, a bound that also
// catches milliseconds written as seconds; TUM files have no fixed rate.
void ParseShutter(const ConfigNode& rgb, const TrajectoryOptions& trajectory, ShutterOptions* shutter) {
  const auto interval = [&](const ConfigNode& node, const std::string& key) {
    const double value = node.Require<double>(key);
    if (!(std::isfinite(value) && value >= 0.0)) node[key].Fail("must be >= 0 (seconds)");
    const double frame_interval = 1.0 / trajectory.rate_hz;
    if (trajectory.type != TrajectoryType::kTum && value > frame_interval) {
      char bound[96];
      std::snprintf(bound, sizeof bound, "must be <= the frame interval 1 / rate_hz = %.6g s",
                    frame_interval);
      node[key].Fail(bound);
    }
    return value;
  };
  if (rgb.Has("motion_blur")) {
    const ConfigNode m = rgb["motion_blur"];
    m.ExpectKeys({"exposure_time", "samples"});
    shutter->exposure_time = interval(m, "exposure_time");
    shutter->motion_blur.samples = m.Get<int>("samples", shutter->motion_blur.samples);
    Validate(m, shutter->motion_blur);
  }
  if (rgb.Has("rolling_shutter")) {
    const ConfigNode r = rgb["rolling_shutter"];
    r.ExpectKeys({"readout_time", "time_samples"});
    shutter->readout_time = interval(r, "readout_time");
    shutter->rolling_shutter.time_samples = r.Get<int>("time_samples", shutter->rolling_shutter.time_samples);
    Validate(r, shutter->rolling_shutter);
  }
}

void ParseRgbSensor(const ConfigNode& node, RgbSensorOptions* rgb) {
  node.ExpectKeys({"noise", "vignetting", "auto_exposure", "motion_blur", "rolling_shutter"});
  if (node.Has("noise")) {
    const ConfigNode n = node["noise"];
    n.ExpectKeys({"shot_gain", "read_variance"});
    rgb->noise.enabled = true;
    rgb->noise.shot_gain = GetNumberInRange(n, "shot_gain", rgb->noise.shot_gain, {0.0, 1e3});
    rgb->noise.read_variance = GetNumberInRange(n, "read_variance", rgb->noise.read_variance, {0.0, 1e3});
  }
  if (node.Has("vignetting")) {
    const ConfigNode v = node["vignetting"];
    v.ExpectKeys({"model", "coefficients"});
    rgb->vignetting.model = v.Require<std::string>("model");
    rgb->vignetting.coefficients = v.Get<std::vector<double>>("coefficients", {});
    Validate(v, rgb->vignetting);
  }
  if (node.Has("auto_exposure")) {
    const ConfigNode a = node["auto_exposure"];
    a.ExpectKeys({"target_luminance", "use_median", "smoothing", "min_gain", "max_gain"});
    AutoExposureOptions& ae = rgb->auto_exposure;
    ae.enabled = true;
    ae.target_luminance = Number(a, "target_luminance", ae.target_luminance);
    ae.use_median = a.Get<bool>("use_median", ae.use_median);
    ae.smoothing = Number(a, "smoothing", ae.smoothing);
    ae.min_gain = Number(a, "min_gain", ae.min_gain);
    ae.max_gain = Number(a, "max_gain", ae.max_gain);
    Validate(a, ae);
  }
}

void ParseOutput(const ConfigNode& node, OutputOptions* output) {
  node.ExpectKeys({"range", "normals", "instance", "gt_cloud_voxel", "surface_samples_per_m2",
                   "grid_resolution", "grid_height_band", "grid_floor_tolerance"});
  output->range = node.Get<bool>("range", output->range);
  output->normals = node.Get<bool>("normals", output->normals);
  output->instance = node.Get<bool>("instance", output->instance);
  // Below 1 mm the cloud and grid outgrow memory for any room; above 1 m they say nothing.
  output->gt_cloud_voxel =
      GetNumberInRange(node, "gt_cloud_voxel", output->gt_cloud_voxel, {0.001, 1.0}, "m");
  output->surface_samples_per_m2 =
      GetNumberInRange(node, "surface_samples_per_m2", output->surface_samples_per_m2, {0.0, 1e6}, "per m^2");
  output->grid_resolution =
      GetNumberInRange(node, "grid_resolution", output->grid_resolution, {0.005, 1.0}, "m");
  output->grid_floor_tolerance =
      GetNumberInRange(node, "grid_floor_tolerance", output->grid_floor_tolerance, {0.0, 10.0, true}, "m");
  if (node.Has("grid_height_band")) {
    const Eigen::Vector2d band = node["grid_height_band"].As<Eigen::Vector2d>();
    if (!band.allFinite() || !(band[0] < band[1]))
      node["grid_height_band"].Fail("need [min, max] with min < max");
    output->grid_height_min = band[0];
    output->grid_height_max = band[1];
  }
  Validate(node, *output);
}

void ParsePair(const ConfigNode& node, PairOptions* pair) {
  node.ExpectKeys({"iou_min", "iou_max", "attempts", "iou_resolution", "ray_stride", "min_length",
                   "max_length", "second"});
  pair->enabled = true;
  pair->iou_min = Number(node, "iou_min", pair->iou_min);
  pair->iou_max = Number(node, "iou_max", pair->iou_max);
  pair->attempts = static_cast<int>(GetIntegerInRange(node, "attempts", pair->attempts, 1, 10000));
  pair->iou_resolution = GetNumberInRange(node, "iou_resolution", pair->iou_resolution, {0.005, 1.0}, "m");
  pair->ray_stride = static_cast<int>(GetIntegerInRange(node, "ray_stride", pair->ray_stride, 1, 1024, "px"));
  pair->min_length = GetNumberInRange(node, "min_length", pair->min_length, {0.0, 1e5}, "m");
  pair->max_length = GetNumberInRange(node, "max_length", pair->max_length, {0.0, 1e5}, "m");
  if (node.Has("second")) pair->second = ParseTrajectoryOptions(node["second"]);
  Validate(node, *pair);
}

// Byte offset just past a plain scalar token that starts at `pos`.
size_t ScalarEnd(const std::string& text, size_t pos) {
  while (pos < text.size() && std::string_view(" \t\r\n,}]#").find(text[pos]) == std::string_view::npos)
    ++pos;
  return pos;
}

// CONFIG text with scene.seed set to `seed`, editing only that token (or
// adding the key) so every other line keeps its number for error messages.
std::string PatchSceneSeed(const std::string& text, uint64_t seed) {
  const YAML::Node scene = YAML::Load(text)["scene"];
  const std::string value = std::to_string(seed);
  std::string patched = text;
  if (scene["seed"]) {
    const size_t begin = static_cast<size_t>(scene["seed"].Mark().pos);
    return patched.replace(begin, ScalarEnd(text, begin) - begin, value);
  }
  if (scene.Style() == YAML::EmitterStyle::Flow) {
    const size_t brace = text.find('{', static_cast<size_t>(scene.Mark().pos));
    return patched.insert(brace + 1, "seed: " + value + ", ");
  }
  // A new line before the first key (the lines below it shift by one).
  const YAML::Mark first = scene.begin()->first.Mark();
  const size_t line_start = static_cast<size_t>(first.pos - first.column);
  return patched.insert(line_start,
                        std::string(static_cast<size_t>(first.column), ' ') + "seed: " + value + "\n");
}

}  // namespace

bool OutputOptions::IsValid(std::string* why) const {
  if (!(gt_cloud_voxel > 0.0)) return Fail(why, "gt_cloud_voxel: must be > 0");
  if (!(surface_samples_per_m2 >= 0.0)) return Fail(why, "surface_samples_per_m2: must be >= 0");
  if (!(grid_resolution > 0.0)) return Fail(why, "grid_resolution: must be > 0");
  if (!(grid_height_min < grid_height_max)) return Fail(why, "grid_height_band: min must be < max");
  if (!(grid_floor_tolerance > 0.0)) return Fail(why, "grid_floor_tolerance: must be > 0");
  if (!(grid_floor_tolerance < grid_height_min)) {
    return Fail(why, "grid_floor_tolerance: must be below the height band's minimum");
  }
  return true;
}

bool ShutterOptions::IsValid(std::string* why) const {
  if (!(std::isfinite(exposure_time) && exposure_time >= 0.0))
    return Fail(why, "motion_blur.exposure_time: must be >= 0");
  if (!(std::isfinite(readout_time) && readout_time >= 0.0))
    return Fail(why, "rolling_shutter.readout_time: must be >= 0");
  std::string reason;
  if (!motion_blur.IsValid(&reason)) return Fail(why, "motion_blur." + reason);
  if (!rolling_shutter.IsValid(&reason)) return Fail(why, "rolling_shutter." + reason);
  return true;
}

bool PairOptions::IsValid(std::string* why) const {
  if (!(iou_min >= 0.0 && iou_min <= iou_max && iou_max <= 1.0)) {
    return Fail(why, "iou_max: need 0 <= iou_min <= iou_max <= 1");
  }
  if (attempts < 1) return Fail(why, "attempts: must be >= 1");
  if (!(iou_resolution > 0.0)) return Fail(why, "iou_resolution: must be > 0");
  if (ray_stride < 1) return Fail(why, "ray_stride: must be >= 1");
  if (!(min_length >= 0.0)) return Fail(why, "min_length: must be >= 0 m");
  if (!(max_length == 0.0 || max_length > min_length))
    return Fail(why, "max_length: must be 0 (no limit) or more than min_length");
  return true;
}

bool GenerateConfig::IsValid(std::string* why) const {
  std::string reason;
  const auto nested = [&](const char* name, bool ok) {
    if (!ok) Fail(why, std::string(name) + "." + reason);
    return ok;
  };
  if (sets < 0 || sets > kMaxSets) return Fail(why, "sets: must be in [0, 100000]");
  if (max_frames < 0) return Fail(why, "frames: must be >= 0");
  if (pair.enabled && !pair.second && trajectory.type != TrajectoryType::kTour) {
    return Fail(why, "pair: varying the trajectories needs trajectory type tour, or give pair.second");
  }
  return nested("trajectory", trajectory.IsValid(&reason)) && nested("camera", camera.IsValid(&reason)) &&
         nested("renderer", render.IsValid(&reason)) &&
         nested("sensor.depth", sensor.depth.IsValid(&reason)) &&
         nested("sensor.rgb", sensor.rgb.IsValid(&reason)) &&
         nested("sensor.rgb", sensor.shutter.IsValid(&reason)) && nested("output", output.IsValid(&reason)) &&
         nested("pair", !pair.enabled || pair.IsValid(&reason));
}

GenerateConfig LoadGenerateConfig(const std::string& path, const ConfigOverrides& overrides) {
  GenerateConfig config;
  config.path = path;
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectKeys({"scene", "trajectory", "camera", "renderer", "sensor", "output", "seed", "pair", "sets"});
  config.text = config_include::WithNamedFiles(ReadFileBytes(path), root, {"scene", "trajectory"});

  if (root["scene"].IsNull()) root.Fail("missing required key 'scene'");
  const ConfigNode scene = config_include::Section(root, "scene");
  if (!scene.IsMap()) scene.Fail("expected a map with a scene 'type', or a scene YAML file");
  config.scene_procedural = scene.Require<std::string>("type") == "procedural";
  config.scene_seed = scene.Get<uint64_t>("seed", ProceduralOptions{}.seed);

  if (root["trajectory"].IsNull()) root.Fail("missing required key 'trajectory'");
  config.trajectory = ParseTrajectoryOptions(config_include::Section(root, "trajectory"));
  config.camera = ParseCamera(root["camera"]);
  if (root.Has("renderer")) ParseRenderer(root["renderer"], &config);
  if (root.Has("sensor")) {
    const ConfigNode sensor = root["sensor"];
    sensor.ExpectKeys({"depth", "rgb"});
    if (sensor.Has("depth")) ParseDepthSensor(sensor["depth"], &config.sensor.depth);
    if (sensor.Has("rgb")) {
      ParseRgbSensor(sensor["rgb"], &config.sensor.rgb);
      ParseShutter(sensor["rgb"], config.trajectory, &config.sensor.shutter);
    }
  }
  config.sensor.rgb.tone_map = config.render.tone_map;
  config.sensor.shutter.motion_blur.tone_map = config.render.tone_map;
  if (root.Has("output")) ParseOutput(root["output"], &config.output);
  config.seed = root.Get<uint64_t>("seed", config.seed);
  if (root.Has("pair")) ParsePair(root["pair"], &config.pair);
  config.sets = root.Get<int>("sets", 0);
  if (config.sets < 0 || config.sets > kMaxSets) root["sets"].Fail("must be in [0, 100000]");
  if (config.pair.enabled && !config.pair.second && config.trajectory.type != TrajectoryType::kTour) {
    root["pair"].Fail("varying the trajectories needs trajectory type tour, or give pair.second");
  }

  if (overrides.seed) {
    config.seed = *overrides.seed;
    config.scene_seed = *overrides.seed;
    config.trajectory.seed = *overrides.seed;
    if (config.pair.second) config.pair.second->seed = *overrides.seed;
  }
  if (overrides.max_frames < 0 || overrides.max_frames > kMaxFrames) {
    throw InputError(
        "--frames: " +
        OutOfRangeMessage(static_cast<double>(overrides.max_frames), {0.0, static_cast<double>(kMaxFrames)}) +
        " (0 = the whole trajectory)");
  }
  config.max_frames = overrides.max_frames;
  std::string why;
  if (!config.IsValid(&why)) throw InputError(root.Location() + ": " + why);
  return config;
}

Scene BuildScene(const GenerateConfig& config, uint64_t scene_seed) {
  // The scene map's own file: the config, or the scene YAML it names.
  const ConfigNode config_root = ConfigNode::LoadString(config.text, config.path);
  std::string path = config.path;
  std::string text = config.text;
  if (config_include::NamesFile(config_root, "scene")) {
    path = config_include::ResolveSectionFile(config_root, "scene");
    text = ReadFileBytes(path);
  }
  const bool patch =
      config.scene_procedural && scene_seed != ConfigNode::LoadString(text, path)["scene"].Get<uint64_t>(
                                                   "seed", ProceduralOptions{}.seed);
  const ConfigNode root = ConfigNode::LoadString(patch ? PatchSceneSeed(text, scene_seed) : text, path);
  return LoadScene(root["scene"]);
}

}  // namespace simslam
