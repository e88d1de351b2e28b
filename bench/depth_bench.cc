// The monocular depth network's speed on 2 threads (issue 14's target: 30
// fps at the network's input size): the bare forward pass, and the whole
// provider at both shipped cameras' resolutions (resize, network, upsample,
// guided filter).
#include <benchmark/benchmark.h>

#include "simslam/depth/depth_provider.h"
#include "simslam/depth/mono_depth_model.h"

namespace simslam {
namespace {

const std::string kModel = std::string(SIMSLAM_SOURCE_DIR) + "/depth/models/fastdepth_sim.onnx";
constexpr int kThreads = 2;  // the target machine's cores

ImageRgb8 Gradient(int w, int h) {
  ImageRgb8 rgb(w, h, 3);
  for (size_t i = 0; i < rgb.data.size(); ++i) rgb.data[i] = static_cast<uint8_t>((i * 37) % 251);
  return rgb;
}

void BM_NetworkForward(benchmark::State& state) {
  MonoDepthModel model(kModel, kThreads);
  const ImageRgb8 rgb = Gradient(model.input_width(), model.input_height());
  for (auto _ : state) benchmark::DoNotOptimize(model.Forward(rgb));
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(std::to_string(model.input_width()) + "x" + std::to_string(model.input_height()));
}
BENCHMARK(BM_NetworkForward)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MonoProvider(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  CameraModel camera;
  camera.width = w;
  camera.height = h;
  camera.fx = camera.fy = w / 2.0;  // hfov 90
  camera.cx = (w - 1) / 2.0;
  camera.cy = (h - 1) / 2.0;
  DepthProviderOptions options;
  options.model_path = kModel;
  options.threads = kThreads;
  options.refine = state.range(1) != 0;
  const auto provider = CreateDepthProvider("mono", camera, options);
  const ImageRgb8 rgb = Gradient(w, h);
  for (auto _ : state) benchmark::DoNotOptimize(provider->Depth(rgb, {}));
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(std::to_string(w) + "x" + std::to_string(h) + (options.refine ? " refined" : " raw"));
}
BENCHMARK(BM_MonoProvider)
    ->Args({320, 0})
    ->Args({320, 1})
    ->Args({640, 0})
    ->Args({640, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
