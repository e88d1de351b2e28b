// Evaluation cost at dataset scale: ATE + RPE (and the rest of eval traj)
// over 100k poses, AME_nn of 1M estimated against 1M GT points, and the
// view-based metric for 500k points over up to 1000 frames.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "simslam/eval/map_metric.h"
#include "simslam/eval/trajectory.h"
#include "simslam/eval/view_metric.h"

namespace simslam {
namespace {

// 100k poses at 30 Hz on a winding path, and an estimate with drift and noise.
void MakeTrajectories(size_t n, std::vector<StampedPose>* gt, std::vector<StampedPose>* est) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 0.01);
  gt->resize(n);
  est->resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double s = 0.01 * static_cast<double>(i);
    const Eigen::Vector3d p(5 * std::cos(0.1 * s), 4 * std::sin(0.13 * s), 1 + 0.2 * std::sin(s));
    const Eigen::Quaterniond q(Eigen::AngleAxisd(s, Eigen::Vector3d::UnitZ()));
    (*gt)[i] = {static_cast<int64_t>(i) * 33'333'333, SE3d(q, p)};
    const Eigen::Vector3d drift(1e-6 * static_cast<double>(i), noise(rng), noise(rng));
    (*est)[i] = {
        (*gt)[i].t_ns + 1'000'000,
        SE3d(q * Eigen::Quaterniond(Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitX())), p + drift)};
  }
}

void BM_TrajectoryEval100k(benchmark::State& state) {
  std::vector<StampedPose> gt;
  std::vector<StampedPose> est;
  MakeTrajectories(100'000, &gt, &est);
  for (auto _ : state) {
    const TrajectoryEvalResult result = EvaluateTrajectory(gt, est, TrajectoryEvalOptions{});
    benchmark::DoNotOptimize(result.ate.rmse);
  }
  state.counters["poses"] = 100'000;
}
BENCHMARK(BM_TrajectoryEval100k)->Unit(benchmark::kMillisecond);

// n points on the six faces of a 6 x 5 x 2.5 m room, 1 cm noise off the surface.
std::vector<Eigen::Vector3f> RoomSurface(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  const Eigen::Vector3f size(6.0f, 5.0f, 2.5f);
  std::vector<Eigen::Vector3f> points(n);
  for (Eigen::Vector3f& p : points) {
    const int face = static_cast<int>(u(rng) * 6.0f) % 6;
    const int axis = face / 2;
    p = Eigen::Vector3f(u(rng), u(rng), u(rng)).cwiseProduct(size);
    p[axis] = (face % 2 ? size[axis] : 0.0f) + noise(rng);
  }
  return points;
}

void BM_AmeNn1Mvs1M(benchmark::State& state) {
  const std::vector<Eigen::Vector3f> gt = RoomSurface(1'000'000, 2);
  const std::vector<Eigen::Vector3f> est = RoomSurface(1'000'000, 3);
  MapEvalOptions options;
  options.without_floor = state.range(0) != 0;
  for (auto _ : state) {
    const MapEvalResult result = EvaluateMap(gt, est, options);
    benchmark::DoNotOptimize(result.ame_nn.rmse);
  }
  state.SetLabel(options.without_floor ? "with and without floor" : "AME_nn only");
}
BENCHMARK(BM_AmeNn1Mvs1M)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The 6 x 5 x 2.5 m room's six faces as 12 triangles.
PlyData RoomMesh() {
  PlyData mesh;
  for (int i = 0; i < 8; ++i)
    mesh.positions.emplace_back(i & 1 ? 6.0f : 0.0f, i & 2 ? 5.0f : 0.0f, i & 4 ? 2.5f : 0.0f);
  const int quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

void BM_ViewMetric500k(benchmark::State& state) {
  const std::vector<Eigen::Vector3f> map = RoomSurface(500'000, 4);
  const auto gt = CreateMeshRaycaster(RoomMesh());
  const size_t frames = static_cast<size_t>(state.range(0));
  std::vector<SE3d> truth;
  std::vector<SE3d> est;
  for (size_t t = 0; t < frames; ++t) {
    // A slow turn about the room's centre, the estimate 2 cm off.
    const double yaw = 2.0 * 3.14159265358979 * static_cast<double>(t) / static_cast<double>(frames);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * R_world_cvcamera_looking_x();
    truth.emplace_back(R, Eigen::Vector3d(3.0, 2.5, 1.2));
    est.emplace_back(R, Eigen::Vector3d(3.02, 2.5, 1.2));
  }
  size_t correspondences = 0;
  for (auto _ : state) {
    const ViewMetricResult result = EvaluateViewMetric(map, est, truth, CameraModel{}, *gt);
    correspondences += result.correspondences;
    benchmark::DoNotOptimize(result.all.ame);
  }
  state.counters["corr_per_s"] =
      benchmark::Counter(static_cast<double>(correspondences), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ViewMetric500k)
    ->Arg(100)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
