// SLAM tracking speed at 640x480 on a generated hand-held loop through the
// default apartment, local BA on its own thread as in real use. Counters:
// median and p95 per-frame tracking time (features + tracking), local BA
// time, and peak memory. SIMSLAM_BENCH_SLAM_FRAMES sets the sequence length
// (default 600; the README's 3000-frame figure uses 3000). The sequence is
// rendered once and kept in the temp folder between runs. The live-grid
// cases time SlamSystem::LiveGrid's parts on 200 synthetic 320x240 keyframes
// in a 6 x 6 m room: a read, a keyframe's update (it and the 6 keyframes
// local BA moved), and a loop closure that moves every keyframe.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "simslam/core/camera.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/sim/generate.h"
#include "simslam/slam/dense_map.h"
#include "simslam/slam/run_slam.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

int Frames() {
  const char* env = std::getenv("SIMSLAM_BENCH_SLAM_FRAMES");
  return env ? std::max(30, std::atoi(env)) : 600;
}

std::string Sequence(int frames) {
  const fs::path dir = fs::temp_directory_path() / ("simslam_slam_bench_" + std::to_string(frames));
  if (fs::exists(dir / "manifest.json")) return dir.string();
  const std::string config = (fs::temp_directory_path() / "simslam_slam_bench.yaml").string();
  WriteFileAtomic(config,
                  "scene: {type: procedural, layout: apartment, num_rooms: 4, total_area: 60, seed: 1}\n"
                  "trajectory: {type: tour, rate_hz: 30, max_speed: 0.5, camera_height: 1.4,\n"
                  "             motion: {model: handheld}, tour: {close_loop: true}}\n"
                  "camera: {width: 640, height: 480, hfov_deg: 62}\n"
                  "renderer: {preset: fast}\n"
                  "output: {range: false}\n");
  ConfigOverrides overrides;
  overrides.max_frames = frames;
  GenerateOptions options;
  options.out_dir = dir.string();
  options.force = true;
  Generate(LoadGenerateConfig(config, overrides), options);
  return dir.string();
}

void BM_SlamTracking640x480(benchmark::State& state) {
  const int frames = Frames();
  const std::string seq = Sequence(frames);
  const fs::path out = fs::temp_directory_path() / "simslam_slam_bench_run";
  RunSlamResult r;
  for (auto _ : state) {
    RunSlamOptions o;
    o.seq_dir = seq;
    o.out_dir = out.string();
    o.progress = false;
    r = RunSlam(o);
  }
  const nlohmann::json timing = nlohmann::json::parse(ReadFileBytes((out / "timing.json").string()));
  state.counters["frames"] = r.summary.frames;
  state.counters["tracked_frac"] = static_cast<double>(r.summary.tracked_frames) / r.summary.frames;
  state.counters["track_median_ms"] = r.tracking_median_ms;
  state.counters["track_p95_ms"] = r.tracking_p95_ms;
  state.counters["features_median_ms"] = timing["features"].value("median_ms", 0.0);
  state.counters["local_ba_median_ms"] = timing["local_ba"].value("median_ms", 0.0);
  state.counters["keyframes"] = static_cast<double>(r.summary.keyframes.size());
  state.counters["peak_rss_mb"] = timing["peak_rss_mb"].get<double>();
  fs::remove_all(out);
}
BENCHMARK(BM_SlamTracking640x480)->Unit(benchmark::kSecond)->Iterations(1);

// 200 keyframes on a 1.5 m circle in a 6 x 6 x 2.5 m box room, camera 1.4 m
// up, turning 7.2 deg a keyframe; depth_z is exact (ray against the box).
struct LiveGridFixture {
  static constexpr int kKeyframes = 200;
  static constexpr int kBaWindow = 7;  // the new keyframe and the 6 local BA moved
  CameraModel camera = CameraModel::FromHfov(320, 240, 70.0 * std::numbers::pi / 180.0);
  DenseMap map{DenseMapOptions{}};
  std::map<int, SE3d> T_world_keyframe;

  LiveGridFixture() {
    for (int k = 0; k < kKeyframes; ++k) {
      const double yaw = 2.0 * std::numbers::pi * k / 50.0;
      const Eigen::Matrix3d R_world_yawed =
          Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const SE3d T_world_camera(R_world_yawed * R_world_cvcamera_looking_x(),
                                Eigen::Vector3d(1.5 * std::cos(yaw), 1.5 * std::sin(yaw), 1.4));
      ImageF32 depth(camera.width, camera.height, 1);
      for (int y = 0; y < camera.height; ++y) {
        for (int x = 0; x < camera.width; ++x) {
          const Eigen::Vector3d ray = camera.Unproject(Eigen::Vector2d(x, y));
          const Eigen::Vector3d d = T_world_camera.rotation() * (ray / ray.z());
          const Eigen::Vector3d& c = T_world_camera.translation();
          double t = 1e9;
          for (int a = 0; a < 3; ++a) {
            const double lo = a == 2 ? 0.0 : -3.0, hi = a == 2 ? 2.5 : 3.0;
            if (d[a] > 1e-9) t = std::min(t, (hi - c[a]) / d[a]);
            if (d[a] < -1e-9) t = std::min(t, (lo - c[a]) / d[a]);
          }
          depth.at(x, y) = static_cast<float>(t);
        }
      }
      map.AddKeyframe(k, depth, ImageRgb8(camera.width, camera.height, 3), camera);
      T_world_keyframe[k] = T_world_camera;
    }
    map.UpdateLiveGrid(T_world_keyframe, 0.0);
  }

  // Moves keyframes [first, kKeyframes) by a millimetre, back and forth.
  void Nudge(int first, int iteration) {
    const double dx = iteration % 2 ? 1e-3 : -1e-3;
    for (int k = first; k < kKeyframes; ++k) T_world_keyframe[k].translation().x() += dx;
  }
};

LiveGridFixture& LiveGrid() {
  static LiveGridFixture fixture;
  return fixture;
}

void BM_LiveGridRead(benchmark::State& state) {
  LiveGridFixture& f = LiveGrid();
  for (auto _ : state) benchmark::DoNotOptimize(f.map.LiveGrid());
  state.counters["cells"] = static_cast<double>(f.map.LiveGrid()->cells.size());
}
BENCHMARK(BM_LiveGridRead);

void BM_LiveGridKeyframeUpdate(benchmark::State& state) {
  LiveGridFixture& f = LiveGrid();
  int iteration = 0;
  for (auto _ : state) {
    f.Nudge(LiveGridFixture::kKeyframes - LiveGridFixture::kBaWindow, ++iteration);
    benchmark::DoNotOptimize(f.map.UpdateLiveGrid(f.T_world_keyframe, 0.0));
  }
}
BENCHMARK(BM_LiveGridKeyframeUpdate)->Unit(benchmark::kMillisecond);

void BM_LiveGridLoopClosure200Keyframes(benchmark::State& state) {
  LiveGridFixture& f = LiveGrid();
  int iteration = 0;
  for (auto _ : state) {
    f.Nudge(0, ++iteration);
    benchmark::DoNotOptimize(f.map.UpdateLiveGrid(f.T_world_keyframe, 0.0));
  }
}
BENCHMARK(BM_LiveGridLoopClosure200Keyframes)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
