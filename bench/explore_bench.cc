// Planning cost of the frontier policy per step on a realistic half-explored
// 20 m x 20 m grid at 5 cm (400 x 400): Decide() as the closed loop calls it
// (the map changing every few steps, like keyframes), and one full rebuild.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "simslam/core/rng.h"
#include "simslam/explore/policy.h"

namespace simslam {
namespace {

// A procedural apartment: outer walls, a 4 m room lattice with 1 m doors,
// furniture blocks; the left half (x < 10 m) and a strip seen through the
// doors are known, the rest unknown, as after a few hundred steps.
OccupancyGrid HalfExploredApartment() {
  OccupancyGrid grid(400, 400, 0.05, Eigen::Vector2d::Zero());
  Rng rng(5);
  std::vector<int8_t> truth(grid.cells.size(), OccupancyGrid::kFree);
  auto set = [&](int x, int y, int8_t v) {
    if (x >= 0 && y >= 0 && x < 400 && y < 400) truth[static_cast<size_t>(y) * 400 + x] = v;
  };
  for (int i = 0; i < 400; ++i) {
    for (int t = 0; t < 2; ++t) {
      set(i, t, OccupancyGrid::kOccupied);
      set(i, 399 - t, OccupancyGrid::kOccupied);
      set(t, i, OccupancyGrid::kOccupied);
      set(399 - t, i, OccupancyGrid::kOccupied);
    }
  }
  for (int k = 80; k < 400; k += 80) {
    for (int i = 0; i < 400; ++i) {
      if (i % 80 >= 30 && i % 80 < 50) continue;  // a door in every room wall
      set(k, i, OccupancyGrid::kOccupied);
      set(k + 1, i, OccupancyGrid::kOccupied);
      set(i, k, OccupancyGrid::kOccupied);
      set(i, k + 1, OccupancyGrid::kOccupied);
    }
  }
  for (int block = 0; block < 30; ++block) {
    const int x0 = static_cast<int>(rng.UniformInt(5, 380)), y0 = static_cast<int>(rng.UniformInt(5, 380));
    if (std::abs(x0 % 80 - 40) < 25 || std::abs(y0 % 80 - 40) < 25) continue;  // keep the doors' ways clear
    for (int y = y0; y < y0 + 12; ++y) {
      for (int x = x0; x < x0 + 12; ++x) set(x, y, OccupancyGrid::kOccupied);
    }
  }
  for (int y = 0; y < 400; ++y) {
    for (int x = 0; x < 200 + (y % 80 < 50 && y % 80 >= 30 ? 30 : 0); ++x)
      grid.at(x, y) = truth[static_cast<size_t>(y) * 400 + x];
  }
  return grid;
}

SE3d CameraAt(double x, double y, double yaw) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_world_cvcamera_looking_x();
  return SE3d(R, Eigen::Vector3d(x, y, 0.5));
}

// Decide() per step while the robot drives and the map grows every
// `keyframe_every` steps; the per-call median and 90th percentile are counters.
void BM_DecideHalfExplored(benchmark::State& state) {
  const int keyframe_every = static_cast<int>(state.range(0));
  OccupancyGrid grid = HalfExploredApartment();
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("frontier", PolicyOptions());
  std::vector<double> ms;
  int step = 0;
  int reveal_x = 200;
  for (auto _ : state) {
    if (step % keyframe_every == 0 && reveal_x < 399) {  // a keyframe reveals a column of cells
      for (int y = 2; y < 398; ++y) grid.at(reveal_x, y) = OccupancyGrid::kFree;
      ++reveal_x;
    }
    ExploreObservation observation;
    observation.step = step;
    observation.t_ns = step * 100'000'000LL;
    observation.T_world_camera = CameraAt(5.0 + 0.01 * (step % 100), 3.0, 0.2);
    observation.grid = &grid;
    observation.inliers = 200;
    const auto start = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(policy->Decide(observation));
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    ++step;
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p90_ms"] = ms[ms.size() * 9 / 10];
  state.counters["max_ms"] = ms.back();
}
BENCHMARK(BM_DecideHalfExplored)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

// One rebuild from scratch: costmap (distance transform), Dijkstra field, frontiers.
void BM_FullRebuild(benchmark::State& state) {
  const OccupancyGrid grid = HalfExploredApartment();
  int x = 0, y = 0;
  grid.WorldToCell({5.0, 3.0}, &x, &y);
  for (auto _ : state) {
    const Costmap costmap = BuildCostmap(grid, CostmapOptions());
    const std::optional<DistanceField> field = ComputeDistanceField(costmap, {x, y}, PlannerOptions());
    benchmark::DoNotOptimize(FindFrontiers(grid, {x, y}, FrontierOptions(), &*field));
  }
}
BENCHMARK(BM_FullRebuild)->Unit(benchmark::kMillisecond);

void BM_Costmap(benchmark::State& state) {
  const OccupancyGrid grid = HalfExploredApartment();
  for (auto _ : state) benchmark::DoNotOptimize(BuildCostmap(grid, CostmapOptions()));
}
BENCHMARK(BM_Costmap)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
