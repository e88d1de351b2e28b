// End-to-end speed of the closed exploration loop at 320x240 on the small
// apartment (configs/explore/small_apartment.yaml): render + sensor + SLAM
// (mapping inline, as deterministic runs do) + frontier policy + motion +
// coverage scoring, per step (and with local BA threaded). Counters: steps/s of the step loop (target
// >= 20), and median milliseconds per step of render, SLAM, policy and
// coverage. Scene building and outputs are outside the loop's time.
// SIMSLAM_BENCH_EXPLORE_STEPS sets the steps per run (default 300).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "simslam/sim/explore_loop.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

int Steps() {
  const char* env = std::getenv("SIMSLAM_BENCH_EXPLORE_STEPS");
  return env ? std::max(10, std::atoi(env)) : 300;
}

void RunLoop(benchmark::State& state, const char* pose, bool deterministic = true) {
  ExploreOverrides overrides;
  overrides.steps = Steps();
  overrides.pose = pose;
  // This file's folder's parent is the source tree (CMake compiles by absolute path).
  const fs::path config_path =
      fs::path(__FILE__).parent_path().parent_path() / "configs/explore/small_apartment.yaml";
  ExploreConfig config = LoadExploreConfig(config_path.string(), overrides);
  config.deterministic = deterministic;
  config.slam.local_ba.threaded = !deterministic;
  ExploreRunOptions options;
  options.out_dir = (fs::temp_directory_path() / ("simslam_explore_bench_" + std::string(pose))).string();
  options.progress = false;
  options.force = true;
  ExploreSummary s;
  for (auto _ : state) s = RunExplore(config, options);
  state.counters["steps_per_s"] = s.steps_per_s;
  state.counters["render_ms"] = s.render_median_ms;
  state.counters["slam_ms"] = s.slam_median_ms;
  state.counters["policy_ms"] = s.policy_median_ms;
  state.counters["coverage_ms"] = s.coverage_median_ms;
  state.counters["coverage"] = s.coverage;
  state.counters["steps"] = s.steps;
  fs::remove_all(options.out_dir);
}

void BM_ExploreLoopSlam320x240(benchmark::State& state) { RunLoop(state, "slam"); }
// Local BA on its own thread (deterministic: false): the second core maps
// while the first renders and tracks, as a robot would run it.
void BM_ExploreLoopSlamThreaded320x240(benchmark::State& state) { RunLoop(state, "slam", false); }
void BM_ExploreLoopOracle320x240(benchmark::State& state) { RunLoop(state, "oracle"); }

BENCHMARK(BM_ExploreLoopSlam320x240)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_ExploreLoopSlamThreaded320x240)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_ExploreLoopOracle320x240)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
