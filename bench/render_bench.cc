// Renderer throughput on the default apartment at 640x480 from inside the
// living room: frames per second for GT-only, `fast` and `quality`, rays per
// second over all ray kinds, and each preset's CPU time per frame as a
// multiple of its backend's GT-only pass in the same run.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <map>
#include <string>

#include "simslam/core/pose.h"
#include "simslam/renderer/renderer.h"
#include "simslam/scenes/scene_config.h"

namespace simslam {
namespace {

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

const Scene& DefaultApartment() {
  static const Scene scene = DefaultScene();
  return scene;
}

// 1.2 m high near one corner of the living room (the first room when none is
// named so), looking across to the far corner.
SE3d LivingRoomView(const Scene& scene) {
  const auto it = std::find_if(scene.rooms.begin(), scene.rooms.end(),
                               [](const Room& room) { return room.name == "living"; });
  const Room& room = it != scene.rooms.end() ? *it : scene.rooms.front();
  const Eigen::Vector2d lo = room.min.cast<double>(), hi = room.max.cast<double>();
  const Eigen::Vector2d from = lo + 0.15 * (hi - lo), to = lo + 0.9 * (hi - lo);
  return LookAt({from.x(), from.y(), 1.2}, {to.x(), to.y(), 0.9});
}

// CPU seconds per GT-only frame of each backend, once its benchmark has run.
std::map<std::string, double>& GtOnlyCpuPerFrame() {
  static std::map<std::string, double> seconds;
  return seconds;
}

void RunRender(benchmark::State& state, RenderOptions options, const std::string& backend = "embree") {
  const Scene& scene = DefaultApartment();
  auto renderer = CreateRenderer(backend, scene, options);
  const CameraModel camera;  // 640x480, TUM fr1 intrinsics
  const SE3d T_world_camera = LivingRoomView(scene);
  uint64_t rays = 0;
  // One frame reused across iterations, as a dataset writer renders a
  // sequence: its images are allocated once, not page-faulted every frame.
  Frame frame;
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    renderer->Render(camera, T_world_camera, &frame);
    rays += frame.rays_traced;
    benchmark::DoNotOptimize(frame.depth_z.data.data());
  }
  const double cpu_per_frame = (ProcessCpuSeconds() - cpu_start) / static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations());  // items/s = frames per second
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["Mrays/s"] =
      benchmark::Counter(static_cast<double>(rays) * 1e-6, benchmark::Counter::kIsRate);
  // CPU time of all threads: on a shared machine wall-clock fps depends on
  // the neighbours, this does not (2 idle cores give ~2 / cpu_s fps).
  state.counters["cpu_ms/frame"] = 1e3 * cpu_per_frame;
  state.counters["rays/px"] = static_cast<double>(rays) / (state.iterations() * camera.width * camera.height);
  if (options.gt_only) {
    GtOnlyCpuPerFrame()[backend] = cpu_per_frame;
  } else if (const auto gt = GtOnlyCpuPerFrame().find(backend); gt != GtOnlyCpuPerFrame().end()) {
    state.counters["cpu_x_gt_only"] = cpu_per_frame / gt->second;
  }
}

void BM_RenderGtOnly(benchmark::State& state) {
  RenderOptions options = RenderOptions::Preset("fast");
  options.gt_only = true;
  RunRender(state, options);
}
void BM_RenderFast(benchmark::State& state) { RunRender(state, RenderOptions::Preset("fast")); }
void BM_RenderQuality(benchmark::State& state) { RunRender(state, RenderOptions::Preset("quality")); }

// The rasterizer (llvmpipe on the CPU cores), same views and presets.
void BM_OsmesaGtOnly(benchmark::State& state) {
  RenderOptions options = RenderOptions::Preset("fast");
  options.gt_only = true;
  RunRender(state, options, "osmesa");
}
void BM_OsmesaFast(benchmark::State& state) { RunRender(state, RenderOptions::Preset("fast"), "osmesa"); }
void BM_OsmesaQuality(benchmark::State& state) {
  RunRender(state, RenderOptions::Preset("quality"), "osmesa");
}

void BM_SceneUpload(benchmark::State& state) {
  const Scene& scene = DefaultApartment();
  for (auto _ : state)
    benchmark::DoNotOptimize(CreateRenderer("embree", scene, RenderOptions::Preset("fast")));
}

BENCHMARK(BM_RenderGtOnly)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderFast)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderQuality)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OsmesaGtOnly)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OsmesaFast)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OsmesaQuality)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SceneUpload)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
