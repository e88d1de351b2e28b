// Trajectory generation cost on the default procedural apartment: the
// collision checker's BVH, a closed-loop tour (free camera and robot), and
// clearance queries.
#include <benchmark/benchmark.h>

#include "simslam/scenes/procedural.h"
#include "simslam/trajectories/collision.h"
#include "simslam/trajectories/trajectory.h"

namespace simslam {
namespace {

const Scene& Apartment() {
  static const Scene scene = GenerateProceduralScene(ProceduralOptions{});
  return scene;
}

void BM_BuildCollisionChecker(benchmark::State& state) {
  for (auto _ : state) {
    CollisionChecker checker(Apartment());
    benchmark::DoNotOptimize(checker);
  }
  state.counters["triangles"] = static_cast<double>(Apartment().TriangleCount());
}
BENCHMARK(BM_BuildCollisionChecker)->Unit(benchmark::kMillisecond);

void BM_ApartmentTour(benchmark::State& state) {
  const CollisionChecker checker(Apartment());
  TrajectoryOptions options;
  options.type = TrajectoryType::kTour;
  options.tour.close_loop = true;
  options.motion = state.range(0) ? MotionModel::kRobot : MotionModel::kFree;
  TrajectorySummary summary;
  for (auto _ : state) {
    benchmark::DoNotOptimize(GenerateTrajectory(options, Apartment(), checker, &summary));
  }
  state.SetLabel(state.range(0) ? "robot" : "free");
  state.counters["frames"] = summary.frames;
  state.counters["length_m"] = summary.length_m;
  state.counters["rooms"] = static_cast<double>(summary.rooms_visited.size());
  state.counters["min_clearance_m"] = summary.min_clearance_m;
}
BENCHMARK(BM_ApartmentTour)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Clearance(benchmark::State& state) {
  const CollisionChecker checker(Apartment());
  const Box3 bounds = checker.bounds();
  const Eigen::Vector3d lo = bounds.min.cast<double>(), size = bounds.Size().cast<double>();
  int64_t i = 0;
  for (auto _ : state) {
    // A low-discrepancy walk through the bounds (golden-ratio steps).
    const double k = static_cast<double>(i++);
    const Eigen::Vector3d p = lo + size.cwiseProduct(Eigen::Vector3d(std::fmod(k * 0.6180339887, 1.0),
                                                                     std::fmod(k * 0.7548776662, 1.0),
                                                                     std::fmod(k * 0.5698402910, 1.0)));
    benchmark::DoNotOptimize(checker.Clearance(p));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Clearance);

}  // namespace
}  // namespace simslam

BENCHMARK_MAIN();
