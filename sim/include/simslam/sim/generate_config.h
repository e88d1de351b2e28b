// The `simslam generate` config: scene, trajectory, camera, renderer, sensor
// models, output channels and ground-truth settings, MAOMaps-like pairs and
// sets of scenes, parsed with file:line errors (docs/generate.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "simslam/core/camera.h"
#include "simslam/renderer/renderer.h"
#include "simslam/renderer/sensor.h"
#include "simslam/scenes/scene.h"
#include "simslam/trajectories/trajectory.h"

namespace simslam {

struct OutputOptions {
  bool range = true;      // range/<t>.exr, float32 Euclidean metres (eval's depth metric reads it)
  bool normals = false;   // normals/<t>.exr, world-frame unit normals (3 x float32, ~3x the size of range)
  bool instance = false;  // instance/<t>.png, 16-bit Mesh::instance_id
  double gt_cloud_voxel = 0.01;  // m; one point per voxel: finer than SLAM maps, coarse enough to stay small
  double surface_samples_per_m2 =
      0.0;                        // > 0 also writes gt_surface.ply, the whole mesh area-sampled (seeded)
  double grid_resolution = 0.05;  // m per cell of gt_grid (ROS navigation's usual 5 cm)
  double grid_height_min = 0.1;   // m above the floor: obstacles start here (ignores thresholds, rugs)
  double grid_height_max = 1.8;  // m above the floor: a robot's height; lamps and ceilings above do not block
  double grid_floor_tolerance = 0.03;  // m: points this close to the floor height mark a cell free

  bool IsValid(std::string* why) const;
};

// The RGB camera's shutter in time (config keys sensor.rgb.motion_blur and
// sensor.rgb.rolling_shutter). Both intervals are centred on the frame's
// timestamp, so groundtruth.txt holds the pose at mid-exposure and
// mid-readout; the generator turns times into poses along the sampled
// trajectory (TrajectoryPoseAt). Ground-truth channels stay a single
// global-shutter render at the timestamp, like RGB-D cameras whose depth
// imager has a global shutter beside a rolling-shutter colour sensor.
struct ShutterOptions {
  double exposure_time = 0.0;     // s the shutter is open; > 0 renders motion blur; 0 = an instant (off)
  MotionBlurOptions motion_blur;  // renders averaged over the exposure
  double readout_time = 0.0;      // s from the first row's read to the last's; > 0 = rolling shutter
  RollingShutterOptions rolling_shutter;  // renders across the readout; each row takes the nearest

  bool blur() const { return exposure_time > 0.0; }
  bool rolling() const { return readout_time > 0.0; }
  bool IsValid(std::string* why) const;
};

struct SensorOptions {
  SensorModelOptions depth;  // model none = no depth_sensor/ channel
  RgbSensorOptions rgb;      // all off by default: rgb/ is the renderer's image
  ShutterOptions shutter;    // global shutter, no blur by default

  bool depth_enabled() const { return depth.model != "none"; }
  bool rgb_enabled() const {
    return rgb.noise.enabled || rgb.vignetting.model != "none" || rgb.auto_exposure.enabled;
  }
  // Auto-exposure that smooths over frames carries state from one frame to
  // the next, so a frame cannot be rendered alone (shards, resume).
  bool stateful() const { return rgb.auto_exposure.enabled && rgb.auto_exposure.smoothing < 1.0; }
};

// MAOMaps-like pairs: two sequences in one scene whose observed floor areas
// overlap with an IoU in [iou_min, iou_max].
struct PairOptions {
  bool enabled = false;
  double iou_min = 0.2;
  double iou_max = 0.6;
  int attempts = 20;  // candidate trajectory pairs tried before giving up
  double iou_resolution =
      0.25;            // m, cells of the observed-area grid the IoU counts (coarse: robust to sampling)
  int ray_stride = 4;  // px between the rays that estimate a candidate's observed area
  // Tours of both sequences must be this long (m; max 0 = no limit), as
  // MAOMaps' 4-33 m; attempts outside are skipped.
  double min_length = 0.0;
  double max_length = 0.0;
  // The second sequence's trajectory when given; otherwise both are tours
  // varied per attempt (start room, rooms visited, seed).
  std::optional<TrajectoryOptions> second;

  bool IsValid(std::string* why) const;
};

struct GenerateConfig {
  std::string path;  // the config file
  std::string text;  // its bytes (+ named scene/trajectory files as comments): hashed into the dataset state,
                     // copied into the manifest
  uint64_t scene_seed = 1;  // procedural scene seed (after --seed); unused for mesh-file scenes
  bool scene_procedural = false;

  TrajectoryOptions trajectory;
  CameraModel camera;
  std::string backend = "embree";
  RenderOptions render = RenderOptions::Preset("fast");
  SensorOptions sensor;
  OutputOptions output;
  uint64_t seed = 1;  // render jitter, sensor noise, surface samples, pair attempts
  PairOptions pair;
  int sets = 0;  // 0: one dataset in --out; N: set_000 .. set_<N-1>, seeds + k (scene, trajectory, seed)
  int max_frames = 0;  // --frames: keep the first N poses; 0 = all

  bool IsValid(std::string* why) const;
};

struct ConfigOverrides {
  std::optional<uint64_t> seed;  // --seed: scene, trajectory and generator seeds alike
  int max_frames = 0;            // --frames
};

// Parses CONFIG.yaml; InputError "file:line: key: problem" on bad input.
// The scene is not built here (it is slow): see BuildScene.
GenerateConfig LoadGenerateConfig(const std::string& path, const ConfigOverrides& overrides = {});

// The config's scene with its procedural seed replaced by `scene_seed`
// (ignored for mesh-file scenes).
Scene BuildScene(const GenerateConfig& config, uint64_t scene_seed);

}  // namespace simslam
