// PlanSet (see set_plan.h).
#include "set_plan.h"

#include <cstdio>

#include "simslam/core/rng.h"

namespace simslam::sim_internal {
namespace {

std::string CutNote(const GenerateConfig& config, const std::string& name, const TrajectorySummary& full,
                    const std::vector<StampedPose>& kept, bool closed_tour, bool tour) {
  char text[512];
  std::snprintf(text, sizeof text, "%s: --frames %d keeps %zu of %d frames (%.1f of %.1f m)", name.c_str(),
                config.max_frames, kept.size(), full.frames, PathLength(kept), full.length_m);
  std::string note = text;
  if (closed_tour) {
    note += "; the tour's loop no longer closes (it ends away from its start)";
  } else if (tour) {
    note += "; the tour ends before its last room";
  } else {
    note += "; the path ends before its last waypoint";
  }
  return note;
}

}  // namespace

SetPlan PlanSet(const GenerateConfig& config, uint64_t set_seed, uint64_t scene_seed,
                uint64_t trajectory_seed) {
  SetPlan plan;
  plan.scene = BuildScene(config, scene_seed);
  plan.checker = std::make_unique<CollisionChecker>(plan.scene);
  plan.trajectory = config.trajectory;
  plan.trajectory.seed = trajectory_seed;
  const auto is_tour = [](const TrajectoryOptions& t) { return t.type == TrajectoryType::kTour; };
  const auto closes = [&](const TrajectoryOptions& t) { return is_tour(t) && t.tour.close_loop; };
  if (config.pair.enabled) {
    plan.choice = ChoosePair(config, plan.trajectory, plan.scene, *plan.checker,
                             Rng(set_seed).Fork(kPairStream).NextU64());
    plan.poses = {plan.choice.first, plan.choice.second};
    plan.full = {plan.choice.first_summary, plan.choice.second_summary};
    const TrajectoryOptions& second = config.pair.second ? *config.pair.second : plan.trajectory;
    plan.closed_tour = {closes(plan.trajectory), closes(second)};
  } else {
    TrajectorySummary summary;
    std::vector<StampedPose> p = GenerateTrajectory(plan.trajectory, plan.scene, *plan.checker, &summary);
    if (config.max_frames > 0 && p.size() > static_cast<size_t>(config.max_frames)) {
      p.resize(static_cast<size_t>(config.max_frames));
    }
    plan.poses = {std::move(p)};
    plan.full = {summary};
    plan.closed_tour = {closes(plan.trajectory)};
  }
  for (size_t k = 0; k < plan.poses.size(); ++k) {
    if (plan.poses[k].empty() || static_cast<int>(plan.poses[k].size()) >= plan.full[k].frames) continue;
    const TrajectoryOptions& t = k == 1 && config.pair.second ? *config.pair.second : plan.trajectory;
    const std::string name = config.pair.enabled ? kSequenceNames[k] : "trajectory";
    plan.cut_notes.push_back(
        CutNote(config, name, plan.full[k], plan.poses[k], plan.closed_tour[k] != 0, is_tour(t)));
  }
  if (!plan.poses[0].empty()) {
    const Eigen::Vector3d start = plan.poses[0].front().T_world_camera.translation();
    plan.floor_z = plan.checker->FloorHeight(start).value_or(plan.scene.Bounds().min.z());
  }
  return plan;
}

}  // namespace simslam::sim_internal
