// One set's plan, shared by generate and --dry-run so that both see the
// same scene, trajectories and pair choice: the scene and its collision
// checker, the poses of each sequence (cut to --frames), and what the cut
// took away.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pair.h"
#include "simslam/sim/generate_config.h"

namespace simslam::sim_internal {

// Rng stream of a set's seed the pair attempts draw from.
inline constexpr uint64_t kPairStream = 3;
// Sequence folder names of a pair.
inline constexpr const char* kSequenceNames[] = {"first", "second"};

struct SetPlan {
  Scene scene;
  std::unique_ptr<CollisionChecker> checker;
  double floor_z = 0.0;                         // floor height under the first pose
  std::vector<std::vector<StampedPose>> poses;  // one sequence, or a pair's two
  std::vector<TrajectorySummary> full;          // each sequence before --frames cut it
  std::vector<uint8_t> closed_tour;             // each sequence: planned as a tour back to its start
  TrajectoryOptions trajectory;                 // the config's, with the set's seed
  PairChoice choice;                            // pairs: iou_estimate, attempt
  // One line per sequence that --frames shortened: how much is left and
  // what is lost (a closed tour no longer closes).
  std::vector<std::string> cut_notes;
};

SetPlan PlanSet(const GenerateConfig& config, uint64_t set_seed, uint64_t scene_seed,
                uint64_t trajectory_seed);

}  // namespace simslam::sim_internal
