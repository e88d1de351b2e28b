// End-to-end `generate` throughput: a tour through the default apartment at
// 640x480 and 320x240, fast preset, every per-frame file written (rgb,
// depth, range), then the GT cloud, grid and manifest; 60 frames, and 600 so
// that the fixed start-up (scene, upload, tour: about 0.4 s) weighs as in a
// real sequence. Counters: frames
// per second of the render -> write pipeline and of the whole run, where the
// thread time goes (render / sensor / encode+write) and the finalize step, and
// the dataset's size per frame. And the dry run of the shipped MAOMaps-like
// config.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "simslam/core/fs.h"
#include "simslam/sim/dry_run.h"
#include "simslam/sim/generate.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

std::string ConfigText(int width, int height) {
  return "scene: {type: procedural, layout: apartment, num_rooms: 4, total_area: 60, seed: 1}\n"
         "trajectory: {type: tour, rate_hz: 30, max_speed: 0.5, camera_height: 1.2}\n"
         "camera: {width: " +
         std::to_string(width) + ", height: " + std::to_string(height) +
         ", hfov_deg: 62}\n"
         "renderer: {preset: fast}\n";
}

void BM_Generate(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int height = static_cast<int>(state.range(1));
  const int frames_wanted = static_cast<int>(state.range(2));
  const fs::path dir = fs::temp_directory_path() / ("simslam_generate_bench_" + std::to_string(::getpid()));
  WriteFileAtomic((dir / "bench.yaml").string(), ConfigText(width, height));
  ConfigOverrides overrides;
  overrides.max_frames = frames_wanted;
  const GenerateConfig config = LoadGenerateConfig((dir / "bench.yaml").string(), overrides);
  GenerateSummary total;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(dir / "out");
    state.ResumeTiming();
    GenerateOptions options;
    options.out_dir = (dir / "out").string();
    options.progress = false;
    const GenerateSummary s = Generate(config, options);
    total.frames_rendered += s.frames_rendered;
    total.render_s += s.render_s;
    total.sensor_s += s.sensor_s;
    total.write_s += s.write_s;
    total.pipeline_s += s.pipeline_s;
    total.finalize_s += s.finalize_s;
    total.wall_s += s.wall_s;
  }
  const double frames = total.frames_rendered;
  state.counters["pipeline_fps"] = frames / total.pipeline_s;
  state.counters["overall_fps"] = frames / total.wall_s;
  state.counters["render_ms"] = 1e3 * total.render_s / frames;
  state.counters["sensor_ms"] = 1e3 * total.sensor_s / frames;
  state.counters["encode_write_ms"] = 1e3 * total.write_s / frames;
  state.counters["finalize_ms"] = 1e3 * total.finalize_s / frames;
  state.counters["setup_ms"] = 1e3 * (total.wall_s - total.pipeline_s - total.finalize_s) / frames;
  // What the speed costs on disk: encoder settings trade one for the other.
  uintmax_t bytes = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir / "out")) {
    if (entry.is_regular_file()) bytes += entry.file_size();
  }
  state.counters["kb_per_frame"] = static_cast<double>(bytes) / 1024.0 / frames_wanted;
  fs::remove_all(dir);
}
BENCHMARK(BM_Generate)
    ->ArgNames({"width", "height", "frames"})
    ->Args({640, 480, 60})
    ->Args({320, 240, 60})
    ->Args({640, 480, 600})
    ->Args({320, 240, 600})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

// `generate configs/maomaps_like.yaml --dry-run`: 20 scenes, the pair search
// over their tours (IoU estimates by ray casting), the plan images and the
// sample renders behind the cost estimates. Target: < 10 s on 2 cores.
void BM_DryRunMaomapsLike(benchmark::State& state) {
  const GenerateConfig config = LoadGenerateConfig(SIMSLAM_SOURCE_DIR "/configs/maomaps_like.yaml", {});
  const fs::path dir = fs::temp_directory_path() / ("simslam_dry_run_bench_" + std::to_string(::getpid()));
  DryRunOptions options;
  options.plan_dir = dir.string();
  int sets = 0;
  for (auto _ : state) sets = static_cast<int>(DryRun(config, options).sets.size());
  state.counters["sets"] = sets;
  fs::remove_all(dir);
}
BENCHMARK(BM_DryRunMaomapsLike)->Unit(benchmark::kSecond)->Iterations(3)->UseRealTime();

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
