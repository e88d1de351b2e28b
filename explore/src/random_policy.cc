// The bounce walker baseline: straight ahead until a bump, then a seeded
// random turn in place. It ignores the map and the pose, so it works lost too.
#include <cmath>
#include <numbers>

#include "policies.h"
#include "simslam/core/rng.h"

namespace simslam {
namespace {

class RandomPolicy : public ExplorationPolicy {
 public:
  explicit RandomPolicy(const PolicyOptions& options) : options_(options), rng_(options.seed) {}

  ExploreDecision Decide(const ExploreObservation& observation) override {
    if (observation.bumped) {
      const double angle = rng_.Uniform(options_.random_turn_min_rad, std::numbers::pi);
      turn_left_ = rng_.Bernoulli(0.5);
      turns_left_ = options_.mode == ActionMode::kDiscrete
                        ? static_cast<int>(std::lround(angle / options_.controller.turn_step_rad))
                        : 0;
      turn_time_left_s_ = angle / options_.controller.max_omega_radps;
    }
    ExploreDecision decision;
    if (options_.mode == ActionMode::kDiscrete) {
      if (turns_left_ > 0) {
        --turns_left_;
        decision.action.kind = turn_left_ ? ExploreAction::kTurnLeft : ExploreAction::kTurnRight;
      } else {
        decision.action.kind = ExploreAction::kForward;
      }
      return decision;
    }
    // Continuous: turn for the drawn angle's time (the clock gives the step length).
    const double dt_s =
        last_t_ns_ >= 0 && observation.t_ns > last_t_ns_ ? (observation.t_ns - last_t_ns_) * 1e-9 : 0.1;
    last_t_ns_ = observation.t_ns;
    decision.action.kind = ExploreAction::kVelocity;
    if (turn_time_left_s_ > 0.0) {
      turn_time_left_s_ -= dt_s;
      decision.action.omega_radps = (turn_left_ ? 1.0 : -1.0) * options_.controller.max_omega_radps;
    } else {
      decision.action.v_mps = options_.controller.max_v_mps;
    }
    return decision;
  }

 private:
  PolicyOptions options_;
  Rng rng_;
  bool turn_left_ = true;
  int turns_left_ = 0;
  double turn_time_left_s_ = 0.0;
  int64_t last_t_ns_ = -1;
};

}  // namespace

std::unique_ptr<ExplorationPolicy> MakeRandomPolicy(const PolicyOptions& options) {
  return std::make_unique<RandomPolicy>(options);
}

}  // namespace simslam
