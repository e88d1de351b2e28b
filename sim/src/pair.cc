// Pair selection by observed-area IoU (see pair.h).
#include "pair.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "simslam/core/error.h"
#include "simslam/core/rng.h"
#include "simslam/sim/ground_truth.h"

namespace simslam::sim_internal {
namespace {

// The estimate samples rays, the clouds every pixel: accept estimates this
// far inside the range so the rendered pair lands in it too.
constexpr double kIouMargin = 0.02;
// A pose adds to the estimate once the camera has moved or turned this much
// from the last pose that did: nearer views see the same cells.
constexpr double kEstimateStep = 0.1;                           // m
constexpr double kEstimateTurn = 5.0 * std::numbers::pi / 180;  // rad

std::vector<StampedPose> Cut(std::vector<StampedPose> poses, int max_frames) {
  if (max_frames > 0 && poses.size() > static_cast<size_t>(max_frames))
    poses.resize(static_cast<size_t>(max_frames));
  return poses;
}

std::string Format(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f", value);
  return buffer;
}

}  // namespace

std::vector<uint64_t> EstimateObservedCells(const std::vector<StampedPose>& poses, const CameraModel& camera,
                                            const CollisionChecker& checker, int stride, double resolution) {
  const RayTable rays = RayTable::Build(camera);
  std::vector<size_t> pixels;
  for (int y = stride / 2; y < camera.height; y += stride) {
    for (int x = stride / 2; x < camera.width; x += stride)
      pixels.push_back(static_cast<size_t>(y) * camera.width + x);
  }
  std::vector<const SE3d*> views;
  for (const StampedPose& pose : poses) {
    const SE3d& T_world_camera = pose.T_world_camera;
    if (!views.empty()) {
      const SE3d T_last_camera = views.back()->Inverse() * T_world_camera;
      if (T_last_camera.translation().norm() < kEstimateStep &&
          Eigen::AngleAxisd(T_last_camera.quaternion()).angle() < kEstimateTurn)
        continue;
    }
    views.push_back(&T_world_camera);
  }
  // Cells per view (a few hundred), merged at the end: the same set as the
  // cells of all hit points, without holding every hit.
  std::vector<std::vector<uint64_t>> frame_cells(views.size());
  tbb::parallel_for(size_t{0}, views.size(), [&](size_t i) {
    const SE3d& T_world_camera = *views[i];
    const Eigen::Quaternionf q_world_camera = T_world_camera.quaternion().cast<float>();
    std::vector<Eigen::Vector3f> directions;
    directions.reserve(pixels.size());
    for (size_t pixel : pixels) directions.push_back((q_world_camera * rays.directions[pixel]).normalized());
    std::vector<float> distances;
    checker.CastRays(T_world_camera.translation(), directions, &distances);
    const Eigen::Vector3f origin = T_world_camera.translation().cast<float>();
    std::vector<Eigen::Vector3f> hits;
    hits.reserve(pixels.size());
    for (size_t k = 0; k < directions.size(); ++k) {
      if (std::isfinite(distances[k])) hits.push_back(origin + distances[k] * directions[k]);
    }
    frame_cells[i] = ObservedCells(hits, resolution);
  });
  std::vector<uint64_t> cells;
  for (const auto& c : frame_cells) cells.insert(cells.end(), c.begin(), c.end());
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  return cells;
}

PairChoice ChoosePair(const GenerateConfig& config, const TrajectoryOptions& trajectory, const Scene& scene,
                      const CollisionChecker& checker, uint64_t seed) {
  const PairOptions& pair = config.pair;
  const double margin = std::min(kIouMargin, 0.25 * (pair.iou_max - pair.iou_min));
  const auto estimate = [&](PairChoice* choice) {
    choice->first_cells =
        EstimateObservedCells(choice->first, config.camera, checker, pair.ray_stride, pair.iou_resolution);
    choice->second_cells =
        EstimateObservedCells(choice->second, config.camera, checker, pair.ray_stride, pair.iou_resolution);
    choice->iou_estimate = CellIoU(choice->first_cells, choice->second_cells);
  };
  if (pair.second) {
    PairChoice choice;
    choice.first =
        Cut(GenerateTrajectory(trajectory, scene, checker, &choice.first_summary), config.max_frames);
    choice.second =
        Cut(GenerateTrajectory(*pair.second, scene, checker, &choice.second_summary), config.max_frames);
    estimate(&choice);
    if (choice.iou_estimate < pair.iou_min || choice.iou_estimate > pair.iou_max) {
      throw InputError(config.path + ": pair: trajectory and pair.second overlap with IoU " +
                       Format(choice.iou_estimate) + ", outside [" + Format(pair.iou_min) + ", " +
                       Format(pair.iou_max) + "]");
    }
    return choice;
  }
  const int rooms = static_cast<int>(scene.rooms.size());
  if (rooms == 0) throw InputError(config.path + ": pair: tours need a procedural scene (it has no rooms)");
  const auto room_name = [&](int64_t i) { return scene.rooms[static_cast<size_t>(i)].name; };
  TourGridCache tour_grids;  // every attempt tours the same flat
  std::string closest = "none succeeded";
  double closest_gap = 2.0;
  std::string last_error;
  for (int attempt = 0; attempt < pair.attempts; ++attempt) {
    Rng rng = Rng(seed).Fork(static_cast<uint64_t>(attempt));
    TrajectoryOptions a = trajectory, b = trajectory;
    a.seed = attempt == 0 ? trajectory.seed : rng.NextU64();
    b.seed = rng.NextU64();
    if (trajectory.tour.start_room.empty()) a.tour.start_room = room_name(rng.UniformInt(0, rooms - 1));
    b.tour.start_room = room_name(rng.UniformInt(0, rooms - 1));
    if (rooms > 1) {
      while (b.tour.start_room == a.tour.start_room)
        b.tour.start_room = room_name(rng.UniformInt(0, rooms - 1));
    }
    if (trajectory.tour.max_rooms == 0) {
      a.tour.max_rooms = static_cast<int>(rng.UniformInt(1, rooms));
      b.tour.max_rooms = static_cast<int>(rng.UniformInt(1, rooms));
    }
    PairChoice choice;
    choice.attempt = attempt;
    try {
      choice.first =
          Cut(GenerateTrajectory(a, scene, checker, &choice.first_summary, &tour_grids), config.max_frames);
      choice.second =
          Cut(GenerateTrajectory(b, scene, checker, &choice.second_summary, &tour_grids), config.max_frames);
    } catch (const InputError& e) {
      last_error = e.what();  // this pair of tours cannot be driven; the next attempt varies them
      continue;
    }
    const auto out_of_range = [&](const std::vector<StampedPose>& poses) {
      const double length = PathLength(poses);
      return length < pair.min_length || (pair.max_length > 0.0 && length > pair.max_length);
    };
    if (out_of_range(choice.first) || out_of_range(choice.second)) {
      last_error = "trajectory lengths " + Format(PathLength(choice.first)) + " and " +
                   Format(PathLength(choice.second)) + " m at attempt " + std::to_string(attempt) +
                   ", outside pair.min_length/max_length";
      continue;
    }
    estimate(&choice);
    if (choice.iou_estimate >= pair.iou_min + margin && choice.iou_estimate <= pair.iou_max - margin)
      return choice;
    const double gap = std::max(pair.iou_min - choice.iou_estimate, choice.iou_estimate - pair.iou_max);
    if (gap < closest_gap)
      closest_gap = gap, closest = Format(choice.iou_estimate) + " at attempt " + std::to_string(attempt);
  }
  throw InputError(config.path + ": pair: no attempt of " + std::to_string(pair.attempts) +
                   " overlapped with IoU in [" + Format(pair.iou_min) + ", " + Format(pair.iou_max) +
                   "] (closest: " + closest + ")" +
                   (last_error.empty() ? "" : "; last failure: " + last_error));
}

}  // namespace simslam::sim_internal
