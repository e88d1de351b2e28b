// Policy options, names and the factory.
#include "simslam/explore/policy.h"

#include <numbers>

#include "policies.h"
#include "simslam/core/error.h"

namespace simslam {

const char* ActionModeName(ActionMode mode) {
  return mode == ActionMode::kDiscrete ? "discrete" : "continuous";
}

const char* ExploreActionName(ExploreAction::Kind kind) {
  switch (kind) {
    case ExploreAction::kStop:
      return "stop";
    case ExploreAction::kForward:
      return "forward";
    case ExploreAction::kTurnLeft:
      return "left";
    case ExploreAction::kTurnRight:
      return "right";
    case ExploreAction::kVelocity:
      return "vel";
  }
  return "?";
}

bool PolicyOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (!costmap.IsValid(why) || !planner.IsValid(why) || !frontier.IsValid(why) || !controller.IsValid(why) ||
      !local.IsValid(why)) {
    return false;
  }
  if (replan_interval_steps < 1) return fail("replan_interval_steps: must be >= 1");
  if (!(goal_hysteresis >= 0.0)) return fail("goal_hysteresis: must be >= 0");
  if (progress_timeout_steps < 1) return fail("progress_timeout_steps: must be >= 1");
  if (!(progress_min_m > 0.0)) return fail("progress_min_m: must be > 0");
  if (!(final_min_frontier_size_m >= 0.0)) return fail("final_min_frontier_size_m: must be >= 0");
  if (!(blacklist_radius_m >= 0.0)) return fail("blacklist_radius_m: must be >= 0");
  if (bump_backoff_steps < 0) return fail("bump_backoff_steps: must be >= 0");
  if (!(bump_backoff_mps >= 0.0)) return fail("bump_backoff_mps: must be >= 0");
  if (max_bumps_per_goal < 1) return fail("max_bumps_per_goal: must be >= 1");
  if (lost_wait_steps < 0) return fail("lost_wait_steps: must be >= 0");
  if (pose_history_length < 1) return fail("pose_history_length: must be >= 1");
  if (max_recovery_attempts < 1) return fail("max_recovery_attempts: must be >= 1");
  if (!(random_turn_min_rad >= 0.0 && random_turn_min_rad <= std::numbers::pi)) {
    return fail("random_turn_min_rad: must be in [0, pi]");
  }
  if (!(agent_timeout_s > 0.0)) return fail("agent_timeout_s: must be > 0");
  return true;
}

std::vector<std::string> PolicyNames() { return {"frontier", "random", "external"}; }

std::unique_ptr<ExplorationPolicy> CreatePolicy(const std::string& name, const PolicyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("explore policy options: " + why);
  if (name == "frontier") return MakeFrontierPolicy(options);
  if (name == "random") return MakeRandomPolicy(options);
  if (name == "external") {
    if (options.agent_command.empty())
      throw InputError("explore policy external: no agent command given (--agent CMD)");
    return MakeExternalPolicy(options);
  }
  throw InputError("unknown explore policy '" + name + "' (valid: frontier, random, external)");
}

}  // namespace simslam
