// SLAM tracking speed at 640x480 on a generated hand-held loop through the
// default apartment, local BA on its own thread as in real use. Counters:
// median and p95 per-frame tracking time (features + tracking), local BA
// time, and peak memory. SIMSLAM_BENCH_SLAM_FRAMES sets the sequence length
// (default 600; the README's 3000-frame figure uses 3000). The sequence is
// rendered once and kept in the temp folder between runs.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "simslam/core/fs.h"
#include "simslam/sim/generate.h"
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

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
