// `simslam render SCENE --pose "x y z qx qy qz qw" --out DIR`: one frame of a
// scene from a T_world_camera pose, written as rgb.png, depth.png (TUM x5000),
// range.exr, normals.exr and instance.png (the names of generate's
// channel folders); with --shutter blur|rolling and
// --pose-end, the RGB of a camera moving over the shutter interval.
// Everything is rendered before anything is written, and files go to a
// temporary folder first, so bad input or a failed write leaves DIR as it was.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "parse_args.h"
#include "simslam/core/camera.h"
#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/core/image.h"
#include "simslam/core/pose.h"
#include "simslam/renderer/renderer.h"
#include "simslam/renderer/sensor.h"
#include "simslam/scenes/scene_config.h"

namespace simslam::cli {
namespace {

// Above this share of back-face hits the camera is most likely inside a
// closed object (or the mesh has inverted faces).
constexpr float kInsideGeometryFraction = 0.5f;

SE3d ParsePose(const std::string& text) {
  const std::vector<double> v = ParseNumbers(text, 7, "--pose", "x y z qx qy qz qw");
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  // Far below any quaternion a person or a file writes; normalising it would
  // amplify noise into an arbitrary rotation.
  constexpr double kMinQuaternionNorm = 1e-9;
  if (!(q.norm() > kMinQuaternionNorm)) throw InputError("--pose: quaternion (qx qy qz qw) is zero");
  const Eigen::Vector3d position(v[0], v[1], v[2]);
  // Embree asserts on rays from ~1e20 m; float meshes lose centimetres past 1e5 m.
  if (position.cwiseAbs().maxCoeff() > kMaxWorldCoordinate)
    throw InputError("--pose: x y z must be in [-1e+05, 1e+05] m");
  return SE3d(q, position);
}

// Writes every output into a hidden sibling folder, then moves the files
// into `out_dir`; on failure the sibling is removed and out_dir is untouched.
void WriteOutputs(const Frame& frame, const std::filesystem::path& out_dir) {
  namespace fs = std::filesystem;
  const fs::path temp_dir =
      out_dir.parent_path() / ("." + out_dir.filename().string() + ".tmp" + std::to_string(::getpid()));
  const char* const kNames[] = {"rgb.png", "depth.png", "range.exr", "normals.exr", "instance.png"};
  std::error_code ec;
  try {
    fs::create_directories(temp_dir, ec);
    if (ec) throw InputError(temp_dir.string() + ": cannot create directory: " + ec.message());
    WriteImage((temp_dir / "rgb.png").string(), frame.rgb);
    WriteImage((temp_dir / "depth.png").string(), EncodeDepth(frame.depth_z));
    WriteImage((temp_dir / "range.exr").string(), frame.range);
    WriteImage((temp_dir / "normals.exr").string(), frame.normal);
    WriteImage((temp_dir / "instance.png").string(), frame.instance);
    fs::create_directories(out_dir, ec);
    if (ec) throw InputError(out_dir.string() + ": cannot create directory: " + ec.message());
    for (const char* name : kNames) {
      fs::rename(temp_dir / name, out_dir / name, ec);
      if (ec) throw InputError((out_dir / name).string() + ": cannot write: " + ec.message());
    }
  } catch (...) {
    fs::remove_all(temp_dir, ec);
    throw;
  }
  fs::remove_all(temp_dir, ec);
}

}  // namespace

void RegisterRenderCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("render", "Render one frame (RGB, depth, range, normals, instance ids) of a scene");
  struct Args {
    std::string input, pose, pose_end, out, camera, renderer = "embree";
    std::string preset = "fast";  // generate's default (RenderOptions in generate_config.h)
    std::string shutter = "global";
    int shutter_samples = 8;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("input", args->input, "scene YAML, a mesh file assimp reads, or 'default'")->required();
  cmd->add_option("--pose", args->pose,
                  "T_world_camera as \"x y z qx qy qz qw\" (OpenCV camera: x right, y down, z forward)")
      ->required();
  cmd->add_option("--out,-o", args->out, "output folder")->required();
  cmd->add_option("--camera", args->camera,
                  "\"W H fx fy cx cy\" pinhole intrinsics (default 640x480, TUM fr1)");
  cmd->add_option("--renderer", args->renderer, "embree (ray tracer) or osmesa (rasterizer)")
      ->check(CLI::IsMember({"embree", "osmesa"}));
  cmd->add_option("--preset", args->preset, "fast (default, as generate) or quality")
      ->check(CLI::IsMember({"fast", "quality"}));
  cmd->add_option("--shutter", args->shutter,
                  "global (default), blur (exposure from --pose to --pose-end) or rolling (first row at "
                  "--pose, last row at --pose-end); ground truth is global-shutter at mid-interval")
      ->check(CLI::IsMember({"global", "blur", "rolling"}));
  cmd->add_option("--pose-end", args->pose_end, "T_world_camera at the end of the shutter interval");
  cmd->add_option("--shutter-samples", args->shutter_samples,
                  "renders across the shutter interval (blur: averaged; rolling: rows take the nearest)");
  cmd->callback([args] {
    // All input is checked before the (slow) scene build and render.
    const SE3d T_world_camera = ParsePose(args->pose);
    const bool moving = args->shutter != "global";
    if (moving != !args->pose_end.empty()) {
      throw InputError(moving ? "--shutter " + args->shutter + ": needs --pose-end"
                              : "--pose-end: needs --shutter blur or --shutter rolling");
    }
    const SE3d T_world_camera_end = moving ? ParsePose(args->pose_end) : T_world_camera;
    MotionBlurOptions blur;
    RollingShutterOptions rolling;
    blur.samples = rolling.time_samples = args->shutter_samples;
    std::string why;
    if (!(args->shutter == "rolling" ? rolling.IsValid(&why) : blur.IsValid(&why)))
      throw InputError("--shutter-samples: " + why.substr(why.find(": ") + 2));
    const CameraModel camera = args->camera.empty() ? CameraModel{} : ParseCamera(args->camera);
    std::filesystem::path out_dir = std::filesystem::path(args->out).lexically_normal();
    if (!out_dir.has_filename()) out_dir = out_dir.parent_path();
    if (out_dir.empty()) throw InputError("--out: empty path");

    const Scene scene = args->input == "default" ? DefaultScene() : LoadSceneFromPath(args->input);
    const RenderOptions options = RenderOptions::Preset(args->preset);
    blur.tone_map = options.tone_map;
    const auto start = std::chrono::steady_clock::now();
    auto renderer = CreateRenderer(args->renderer, scene, options);
    const RenderFunction render = [&](const SE3d& T) { return renderer->Render(camera, T); };
    Frame frame;
    if (args->shutter == "blur") {
      frame = RenderMotionBlur(render, T_world_camera, T_world_camera_end, blur);
    } else if (args->shutter == "rolling") {
      frame = RenderRollingShutter(render, T_world_camera, T_world_camera_end, rolling);
      // Ground truth is global-shutter at mid-readout, as generate writes it.
      Frame centre = render(Interpolate(T_world_camera, T_world_camera_end, 0.5));
      centre.rgb = std::move(frame.rgb);
      centre.rgb_linear = std::move(frame.rgb_linear);
      frame = std::move(centre);
    } else {
      frame = render(T_world_camera);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (frame.back_face_fraction > kInsideGeometryFraction) {
      std::fprintf(
          stderr,
          "simslam render: warning: %.0f%% of camera-ray hits are back faces: the camera is probably inside "
          "geometry\n",
          100.0 * frame.back_face_fraction);
    }
    WriteOutputs(frame, out_dir);
    std::printf(
        "rendered '%s' %dx%d with %s (%s) in %.2f s; wrote %s/{rgb.png,depth.png,range.exr,normals.exr,"
        "instance.png}\n",
        scene.name.c_str(), camera.width, camera.height, renderer->name().c_str(), options.preset.c_str(),
        seconds, out_dir.string().c_str());
  });
}

}  // namespace simslam::cli
