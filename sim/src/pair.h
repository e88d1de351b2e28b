// MAOMaps-like pairs: two trajectories in one scene whose observed floor
// areas overlap by a requested IoU, chosen by cheap ray-cast estimates.
#pragma once

#include <cstdint>
#include <vector>

#include "simslam/sim/generate_config.h"

namespace simslam::sim_internal {

// Cells (x-y at `resolution`) hit by rays every `stride` pixels from the
// poses, taking a pose only once the camera has moved 10 cm or turned 5
// degrees from the last one taken (a robot at 15 Hz moves ~3 cm a frame, a
// cell is 25 cm): the area a sequence would observe, at a fraction of a
// render's cost.
std::vector<uint64_t> EstimateObservedCells(const std::vector<StampedPose>& poses, const CameraModel& camera,
                                            const CollisionChecker& checker, int stride, double resolution);

struct PairChoice {
  std::vector<StampedPose> first, second;
  TrajectorySummary first_summary, second_summary;
  std::vector<uint64_t> first_cells, second_cells;  // the estimate's observed cells
  double iou_estimate = 0.0;
  int attempt = 0;
};

// Attempt k varies the tours (start room, rooms visited, seeds) from
// Rng(seed).Fork(k); the first whose trajectories both lie in the length
// range and whose estimate lies inside the IoU range (with a small margin
// for the difference to the rendered clouds) wins. Poses are
// cut to config.max_frames. InputError when no attempt qualifies.
PairChoice ChoosePair(const GenerateConfig& config, const TrajectoryOptions& trajectory, const Scene& scene,
                      const CollisionChecker& checker, uint64_t seed);

}  // namespace simslam::sim_internal
