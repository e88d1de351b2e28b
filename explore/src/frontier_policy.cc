// Frontier exploration: the best frontier by utility, A*/Dijkstra on the
// inflated costmap, pure pursuit or discrete steps along the path; progress
// timeout and blacklist, bump handling, lost-tracking recovery and an
// optional return to the start.
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

#include "policies.h"

namespace simslam {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Step length assumed before two observations give one (the 10 Hz loop).
constexpr double kDefaultStepS = 0.1;
// Spacing of the obstacle points a bump adds, 7 of them: +-45 degrees.
constexpr double kBumpArcStepRad = 15.0 * std::numbers::pi / 180.0;

double WrapAngle(double a) {
  a = std::remainder(a, kTwoPi);
  return a <= -std::numbers::pi ? a + kTwoPi : a;
}

class FrontierPolicy : public ExplorationPolicy {
 public:
  explicit FrontierPolicy(const PolicyOptions& options) : options_(options), local_(options.local) {}

  ExploreDecision Decide(const ExploreObservation& observation) override {
    const double dt_s =
        last_t_ns_ >= 0 && observation.t_ns > last_t_ns_ ? (observation.t_ns - last_t_ns_) * 1e-9 : step_s_;
    step_s_ = dt_s;
    last_t_ns_ = observation.t_ns;
    UpdateLocalLayer(observation);
    ExploreDecision decision = DecideAt(observation);
    last_action_ = decision.action;
    if (decision.done) done_reason_ = decision.reason;
    return decision;
  }

  std::vector<Frontier> Frontiers() const override { return frontiers_; }
  std::vector<Eigen::Vector2d> CurrentPath() const override { return path_.points_world; }

 private:
  enum class Phase { kExplore, kReturn };
  enum class Recovery { kWait, kTurnToBest, kWaitAfterTurn, kSweep };

  ExploreDecision DecideAt(const ExploreObservation& observation) {
    if (!done_reason_.empty()) return Done(done_reason_);
    if (!observation.T_world_camera || observation.tracking == TrackingState::kLost) return Recover();
    if (lost_) {
      lost_ = false;
      force_rebuild_ = true;  // the pose may have jumped on relocalisation
    }
    const PlanarPose pose = ToPlanarPose(*observation.T_world_camera);
    history_.emplace_back(pose, observation.inliers);
    if (static_cast<int>(history_.size()) > options_.pose_history_length) history_.pop_front();
    if (!start_pose_) start_pose_ = pose;
    UpdateMap(observation.grid, pose);
    if (observation.bumped) OnBump(pose);
    if (backoff_left_ > 0) {
      --backoff_left_;
      return Velocity({-options_.bump_backoff_mps, 0.0});
    }
    if (phase_ == Phase::kReturn) return ReturnStep(pose);

    if (NeedsRebuild(pose)) Rebuild(pose);
    // A goal reached or given up on is blacklisted (if its frontier is still
    // there, it cannot be revealed from where the robot can stand); the bound
    // keeps a cluster of nearby goals from costing many rebuilds in one step.
    for (int tries = 0; goal_ && tries < 8; ++tries) {
      const double distance = (pose.position - goal_->goal_world).norm();
      if (distance < best_goal_distance_ - options_.progress_min_m) {
        best_goal_distance_ = distance;
        steps_without_progress_ = 0;
      }
      const bool reached = distance <= options_.controller.goal_tolerance_m;
      const bool timed_out = steps_without_progress_ >= options_.progress_timeout_steps;
      if (!reached && !timed_out) break;
      if (reached && !looked_at_goal_) {
        // The camera looks forward: face the frontier's unknown side once
        // before giving the goal up (it may lie behind or beside the robot).
        const double error = WrapAngle(UnknownSideYaw(pose) - pose.yaw);
        if (std::abs(error) > 0.5 * TurnPerStep()) return Turn(error > 0.0 ? 1.0 : -1.0);
        looked_at_goal_ = true;
        force_rebuild_ = true;
        return Stop();
      }
      Blacklist(goal_->goal_world);
      Rebuild(pose);
    }
    if (!goal_) return NoFrontierStep(pose);
    ++steps_without_progress_;
    spun_rad_ = 0.0;
    return Follow(pose);
  }

  // Moves the local layer by the robot's motion since the last step (the
  // SLAM's relative motion when it is believable, else the commanded one)
  // and adds this frame's depth.
  void UpdateLocalLayer(const ExploreObservation& observation) {
    if (!options_.local.enabled) return;
    const bool has_pose = observation.T_world_camera && observation.tracking != TrackingState::kLost;
    const std::optional<PlanarPose> pose =
        has_pose ? std::optional<PlanarPose>(ToPlanarPose(*observation.T_world_camera)) : std::nullopt;
    PlanarMotion motion = CommandedMotion(observation.bumped);
    const bool jumped = observation.tracking == TrackingState::kRelocalized ||
                        observation.tracking == TrackingState::kNewSegment;
    if (pose && local_pose_ && !jumped) {
      const PlanarMotion slam_motion = RelativeMotion(*local_pose_, *pose);
      if (std::hypot(slam_motion.forward_m, slam_motion.left_m) <= options_.local.max_step_motion_m &&
          std::abs(slam_motion.yaw_rad) <= options_.local.max_step_turn_rad) {
        motion = slam_motion;
      }
    }
    local_pose_ = pose;
    local_.Update(motion, observation.depth_z, observation.camera);
  }

  // What the last command should have done (odometry from the commands).
  PlanarMotion CommandedMotion(bool bumped) const {
    PlanarMotion motion;
    switch (last_action_.kind) {
      case ExploreAction::kForward:
        motion.forward_m = bumped ? 0.0 : options_.controller.forward_step_m;
        break;
      case ExploreAction::kTurnLeft:
        motion.yaw_rad = options_.controller.turn_step_rad;
        break;
      case ExploreAction::kTurnRight:
        motion.yaw_rad = -options_.controller.turn_step_rad;
        break;
      case ExploreAction::kVelocity:
        motion.forward_m = bumped ? 0.0 : last_action_.v_mps * step_s_;
        motion.yaw_rad = last_action_.omega_radps * step_s_;
        break;
      case ExploreAction::kStop:
        break;
    }
    return motion;
  }

  // Copies the grid when it changed, overlays the bump obstacles and the
  // local layer's obstacles (at the current pose estimate, dilated by the
  // layer's margin), notes the change.
  void UpdateMap(const OccupancyGrid* grid, const PlanarPose& pose) {
    bool grid_changed = false;
    if (grid != nullptr &&
        !(grid->width == seen_.width && grid->height == seen_.height && grid->origin == seen_.origin &&
          grid->resolution == seen_.resolution && grid->cells == seen_.cells)) {
      seen_ = *grid;
      grid_changed = true;
    }
    if (seen_.width <= 0) return;
    std::vector<size_t> marks;
    if (options_.local.enabled) {
      const int r = static_cast<int>(std::floor(options_.local.margin_m / seen_.resolution + 0.5));
      for (const Eigen::Vector2d& p_world : local_.PointsWorld(pose, options_.local.mark_range_m)) {
        int x = 0, y = 0;
        if (!seen_.WorldToCell(p_world, &x, &y)) continue;
        for (int dy = -r; dy <= r; ++dy) {
          for (int dx = -r; dx <= r; ++dx) {
            const int cx = x + dx, cy = y + dy;
            if (dx * dx + dy * dy > r * r || cx < 0 || cy < 0 || cx >= seen_.width || cy >= seen_.height)
              continue;
            marks.push_back(static_cast<size_t>(cy) * seen_.width + cx);
          }
        }
      }
      std::sort(marks.begin(), marks.end());
      marks.erase(std::unique(marks.begin(), marks.end()), marks.end());
    }
    if (!grid_changed && marks == local_marks_) return;
    local_marks_ = std::move(marks);
    map_ = seen_;
    ApplyBumps();
    if (grid_changed || frontier_map_.width != map_.width) frontier_map_ = map_;
    for (const size_t i : local_marks_) map_.cells[i] = OccupancyGrid::kOccupied;
    map_changed_ = true;
  }

  void ApplyBumps() {
    for (const Eigen::Vector2d& p_world : bumps_) {
      int x = 0, y = 0;
      if (map_.WorldToCell(p_world, &x, &y)) map_.at(x, y) = OccupancyGrid::kOccupied;
      if (frontier_map_.WorldToCell(p_world, &x, &y)) frontier_map_.at(x, y) = OccupancyGrid::kOccupied;
    }
  }

  bool NeedsRebuild(const PlanarPose& pose) {
    ++steps_since_rebuild_;
    if (force_rebuild_ || !built_) return true;
    if (!map_changed_) return false;
    if (steps_since_rebuild_ >= options_.replan_interval_steps) return true;
    // Between rebuilds, a changed map only matters where the path runs.
    return PathBlocked(pose);
  }

  // True when an occupied cell of the current map lies within the robot
  // radius of the path ahead of the robot (a wall seen since planning).
  bool PathBlocked(const PlanarPose& pose) const {
    if (path_.cells.empty()) return false;
    size_t closest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < path_.points_world.size(); ++i) {
      const double d2 = (path_.points_world[i] - pose.position).squaredNorm();
      if (d2 < best) {
        best = d2;
        closest = i;
      }
    }
    const int r = static_cast<int>(std::floor(options_.costmap.robot_radius_m / map_.resolution));
    for (size_t i = closest; i < path_.cells.size(); ++i) {
      const Eigen::Vector2i& c = path_.cells[i];
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int x = c.x() + dx, y = c.y() + dy;
          if (dx * dx + dy * dy > r * r || x < 0 || y < 0 || x >= map_.width || y >= map_.height) continue;
          if (map_.at(x, y) == OccupancyGrid::kOccupied) return true;
        }
      }
    }
    return false;
  }

  void Rebuild(const PlanarPose& pose) {
    built_ = true;
    force_rebuild_ = false;
    map_changed_ = false;
    steps_since_rebuild_ = 0;
    frontiers_.clear();
    path_ = Path();
    const std::optional<Frontier> previous = goal_;
    goal_.reset();
    int x = 0, y = 0;
    if (map_.width <= 0 || !map_.WorldToCell(pose.position, &x, &y)) return;
    costmap_ = BuildCostmap(map_, options_.costmap);
    field_ = ComputeDistanceField(costmap_, Eigen::Vector2i(x, y), options_.planner);
    if (!field_) return;
    FrontierOptions search = options_.frontier;
    search.min_frontier_size_m = std::min(search.min_frontier_size_m, options_.final_min_frontier_size_m);
    std::vector<Frontier> small;
    // Frontiers from the map without the local layer's marks: those follow
    // the robot around, and a frontier they hid while near would come back
    // when it leaves, and the goal would flip between the two.
    for (Frontier& frontier : FindFrontiers(frontier_map_, Eigen::Vector2i(x, y), search, &*field_)) {
      if (!RetargetAroundBlacklist(&frontier)) continue;
      (frontier.size_m >= options_.frontier.min_frontier_size_m - 1e-9 ? frontiers_ : small)
          .push_back(std::move(frontier));
    }
    if (frontiers_.empty()) frontiers_ = std::move(small);
    if (frontiers_.empty()) return;
    std::stable_sort(frontiers_.begin(), frontiers_.end(),
                     [](const Frontier& a, const Frontier& b) { return a.utility > b.utility; });
    // Hysteresis: the frontier that holds the current goal gets a bonus.
    size_t best = 0;
    double best_utility = -std::numeric_limits<double>::infinity();
    bool kept = false;
    for (size_t i = 0; i < frontiers_.size(); ++i) {
      const bool same =
          previous && (frontiers_[i].goal_world - previous->goal_world).norm() <= options_.blacklist_radius_m;
      const double utility = frontiers_[i].utility + (same ? options_.goal_hysteresis : 0.0);
      if (utility > best_utility) {
        best_utility = utility;
        best = i;
        kept = same;
      }
    }
    goal_ = frontiers_[best];
    if (!kept) {
      best_goal_distance_ = (pose.position - goal_->goal_world).norm();
      steps_without_progress_ = 0;
      bumps_on_goal_ = 0;
      looked_at_goal_ = false;
    }
    path_ = *field_->PathTo(costmap_, goal_->goal_cell);
  }

  // Heading from the robot to the mean of the unknown cells next to the
  // goal's frontier cells: where the sensor must look to reveal them.
  double UnknownSideYaw(const PlanarPose& pose) const {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int count = 0;
    for (const Eigen::Vector2i& c : goal_->cells) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = c.x() + dx, y = c.y() + dy;
          if (x < 0 || y < 0 || x >= map_.width || y >= map_.height ||
              map_.at(x, y) != OccupancyGrid::kUnknown)
            continue;
          sum += map_.CellCenter(x, y);
          ++count;
        }
      }
    }
    if (count == 0) return pose.yaw;
    const Eigen::Vector2d d = sum / count - pose.position;
    return d.squaredNorm() > 0.0 ? std::atan2(d.y(), d.x()) : pose.yaw;
  }

  bool Blacklisted(const Eigen::Vector2d& p_world) const {
    for (const Eigen::Vector2d& b : blacklist_) {
      if ((b - p_world).norm() <= options_.blacklist_radius_m) return true;
    }
    return false;
  }
  void Blacklist(const Eigen::Vector2d& p_world) { blacklist_.push_back(p_world); }

  // A frontier whose goal is blacklisted keeps its other cells: the goal
  // moves to the reachable, non-blacklisted cell nearest the centroid (a long
  // frontier is not given up because one spot of it was). False when none.
  bool RetargetAroundBlacklist(Frontier* frontier) const {
    if (!Blacklisted(frontier->goal_world)) return true;
    double best = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2i& c : frontier->cells) {
      const Eigen::Vector2d p_world = map_.CellCenter(c.x(), c.y());
      const double d2 = (p_world - frontier->centroid_world).squaredNorm();
      if (d2 >= best || !field_->Reachable(c.x(), c.y()) || Blacklisted(p_world)) continue;
      best = d2;
      frontier->goal_cell = c;
      frontier->goal_world = p_world;
    }
    if (!std::isfinite(best)) return false;
    frontier->path_cost_m = field_->Cost(frontier->goal_cell.x(), frontier->goal_cell.y());
    frontier->utility = options_.frontier.gain_scale * frontier->size_m -
                        options_.frontier.potential_scale * frontier->path_cost_m;
    return true;
  }

  ExploreDecision Follow(const PlanarPose& pose) {
    const double radius = options_.costmap.robot_radius_m;
    if (options_.mode == ActionMode::kContinuous) {
      VelocityCommand command = PurePursuit(pose, path_.points_world, options_.controller);
      if (options_.local.enabled && command.v_mps > 0.0) {
        // Cap the speed so the robot can still brake before the local
        // layer's margin: v T + v^2 / 2a <= free distance.
        const double free = local_.FreeDistanceAhead(radius);
        const double a = options_.local.brake_mps2, t = step_s_;
        const double v_safe = std::isfinite(free)
                                  ? std::max(0.0, -a * t + std::sqrt(a * a * t * t + 2.0 * a * free))
                                  : command.v_mps;
        if (v_safe < command.v_mps) {
          const double scale = v_safe / command.v_mps;
          command.v_mps = v_safe;
          command.omega_radps *= scale;
        }
        if (command.v_mps < 0.05 * options_.controller.max_v_mps) {
          // Blocked ahead: turn in place (towards the path, or away from the
          // obstacle) and plan again around it.
          force_rebuild_ = true;
          return Turn(BlockedTurnSign(pose));
        }
      }
      return Velocity(command);
    }
    const DiscreteAction action = DiscreteStep(pose, path_.points_world, options_.controller);
    const bool local_blocked = action == DiscreteAction::kForward && options_.local.enabled &&
                               local_.ForwardBlocked(options_.controller.forward_step_m, radius);
    if (local_blocked || (action == DiscreteAction::kForward && ForwardBlocked(pose))) {
      // The path and the heading disagree with the costmap or with what the
      // sensor sees now (the path started off the robot's cell, the map
      // moved, or the map is wrong here): turn and plan again from here.
      force_rebuild_ = true;
      return Discrete(BlockedTurnSign(pose) >= 0.0 ? DiscreteAction::kTurnLeft : DiscreteAction::kTurnRight);
    }
    return Discrete(action == DiscreteAction::kStop ? DiscreteAction::kTurnLeft : action);
  }

  // Which way to turn when forward is refused: towards the path when it
  // bends away, else away from the nearest local obstacle ahead.
  double BlockedTurnSign(const PlanarPose& pose) const {
    const Eigen::Vector2d target =
        LookaheadPoint(pose, path_.points_world,
                       std::max(options_.controller.lookahead_m, options_.controller.forward_step_m));
    const double error = HeadingError(pose, target);
    if (std::abs(error) > 0.5 * TurnPerStep() || !options_.local.enabled) return error >= 0.0 ? 1.0 : -1.0;
    const double away = local_.TurnAwaySign(options_.costmap.robot_radius_m);
    if (away != 0.0) return away;
    return error >= 0.0 ? 1.0 : -1.0;
  }

  // A forward step that moves closer to an obstacle than the robot radius
  // (from a cell that was not already that close).
  bool ForwardBlocked(const PlanarPose& pose) const {
    int x = 0, y = 0;
    if (!costmap_.frame.WorldToCell(pose.position, &x, &y)) return false;
    const double d0 = costmap_.obstacle_distance_m[costmap_.Index(x, y)];
    const Eigen::Vector2d heading(std::cos(pose.yaw), std::sin(pose.yaw));
    const double step = options_.controller.forward_step_m;
    const double res = costmap_.frame.resolution;
    for (double s = 0.5 * res; s <= step + 1e-9; s += 0.5 * res) {
      if (!costmap_.frame.WorldToCell(pose.position + s * heading, &x, &y)) return true;
      const double d = costmap_.obstacle_distance_m[costmap_.Index(x, y)];
      if (d < options_.costmap.robot_radius_m && d < d0 - 0.5 * res) return true;
    }
    return false;
  }

  ExploreDecision NoFrontierStep(const PlanarPose& pose) {
    bool map_known = false;
    for (const int8_t c : map_.cells) {
      if (c != OccupancyGrid::kUnknown) {
        map_known = true;
        break;
      }
    }
    // An empty map (no keyframe mapped yet) is waited for over two turns;
    // a known one is looked around once before it counts as explored.
    const double spin_limit = map_known ? (options_.spin_before_done ? kTwoPi : 0.0) : 2.0 * kTwoPi;
    if (spun_rad_ < spin_limit - 1e-9) {
      force_rebuild_ = map_changed_;
      return Turn(+1.0);
    }
    if (!map_known) return Done("no map: the SLAM's grid stayed empty over two turns in place");
    if (options_.return_to_start && start_pose_) {
      phase_ = Phase::kReturn;
      return ReturnStep(pose);
    }
    return Done("explored: no reachable frontier remains");
  }

  ExploreDecision ReturnStep(const PlanarPose& pose) {
    if ((pose.position - start_pose_->position).norm() <= options_.controller.goal_tolerance_m) {
      return Done("explored: no reachable frontier remains; returned to the start");
    }
    ++steps_since_rebuild_;
    if (path_.cells.empty() || (map_changed_ && steps_since_rebuild_ >= options_.replan_interval_steps) ||
        force_rebuild_) {
      force_rebuild_ = false;
      map_changed_ = false;
      steps_since_rebuild_ = 0;
      if (!PlanToStart(pose))
        return Done("explored: no reachable frontier remains; the start is unreachable");
    }
    return Follow(pose);
  }

  // Known free space first (the way the robot came), unknown only if needed.
  bool PlanToStart(const PlanarPose& pose) {
    int x = 0, y = 0, sx = 0, sy = 0;
    if (!map_.WorldToCell(pose.position, &x, &y) || !map_.WorldToCell(start_pose_->position, &sx, &sy))
      return false;
    CostmapOptions known_only = options_.costmap;
    known_only.unknown_is_lethal = true;
    for (const CostmapOptions& costmap_options : {known_only, options_.costmap}) {
      costmap_ = BuildCostmap(map_, costmap_options);
      const std::optional<Eigen::Vector2i> goal =
          SearchStart(costmap_, Eigen::Vector2i(sx, sy), options_.planner);
      if (!goal) continue;
      std::optional<Path> path = PlanAStar(costmap_, Eigen::Vector2i(x, y), *goal, options_.planner);
      if (path) {
        path_ = std::move(*path);
        return true;
      }
    }
    return false;
  }

  void OnBump(const PlanarPose& pose) {
    const bool backwards = last_action_.kind == ExploreAction::kVelocity && last_action_.v_mps < 0.0;
    // The contact lies somewhere on the front (or back) of the footprint, not
    // necessarily straight ahead: an arc of obstacle points covers an oblique hit.
    const double reach = options_.costmap.robot_radius_m + 0.5 * map_.resolution;
    const double facing = pose.yaw + (backwards ? std::numbers::pi : 0.0);
    for (int k = -3; k <= 3; ++k) {
      const double a = facing + k * kBumpArcStepRad;
      bumps_.push_back(pose.position + reach * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
    ApplyBumps();
    force_rebuild_ = true;
    if (options_.mode == ActionMode::kContinuous && !backwards) backoff_left_ = options_.bump_backoff_steps;
    if (goal_ && ++bumps_on_goal_ >= options_.max_bumps_per_goal) Blacklist(goal_->goal_world);
  }

  ExploreDecision Recover() {
    if (!lost_) {
      lost_ = true;
      recovery_ = Recovery::kWait;
      wait_left_ = options_.lost_wait_steps;
      attempts_ = 0;
      turned_rad_ = 0.0;
      dead_reckoned_ = history_.empty() ? PlanarPose() : history_.back().first;
      int best_inliers = -1;
      for (const auto& [pose, inliers] : history_) {
        if (inliers > best_inliers) {  // the first of equals: the older, settled view
          best_inliers = inliers;
          best_yaw_ = pose.yaw;
        }
      }
    }
    switch (recovery_) {
      case Recovery::kWait:
      case Recovery::kWaitAfterTurn:
        if (wait_left_-- > 0) return Stop();
        recovery_ =
            recovery_ == Recovery::kWait && !history_.empty() ? Recovery::kTurnToBest : Recovery::kSweep;
        turned_rad_ = 0.0;
        return Recover();
      case Recovery::kTurnToBest: {
        const double error = WrapAngle(best_yaw_ - dead_reckoned_.yaw);
        if (std::abs(error) <= 0.5 * TurnPerStep()) {
          recovery_ = Recovery::kWaitAfterTurn;
          wait_left_ = options_.lost_wait_steps;
          return Recover();
        }
        return Turn(error > 0.0 ? 1.0 : -1.0);
      }
      case Recovery::kSweep:
        if (turned_rad_ < kTwoPi - 1e-9) return Turn(+1.0);
        if (++attempts_ >= options_.max_recovery_attempts) {
          return Done("tracking lost: no relocalisation after " + std::to_string(attempts_) +
                      " recovery attempts");
        }
        recovery_ = history_.empty() ? Recovery::kSweep : Recovery::kTurnToBest;
        turned_rad_ = 0.0;
        return Recover();
    }
    return Stop();
  }

  // The angle one turn command covers: a discrete step, or a step's time at full rate.
  double TurnPerStep() const {
    return options_.mode == ActionMode::kDiscrete ? options_.controller.turn_step_rad
                                                  : options_.controller.max_omega_radps * step_s_;
  }

  // Turns in place by one step; the turn is dead-reckoned for the recovery.
  ExploreDecision Turn(double sign) {
    const double angle = TurnPerStep();
    spun_rad_ += angle;
    turned_rad_ += angle;
    dead_reckoned_.yaw = WrapAngle(dead_reckoned_.yaw + sign * angle);
    if (options_.mode == ActionMode::kDiscrete) {
      return Discrete(sign > 0.0 ? DiscreteAction::kTurnLeft : DiscreteAction::kTurnRight);
    }
    return Velocity({0.0, sign * options_.controller.max_omega_radps});
  }

  static ExploreDecision Discrete(DiscreteAction action) {
    ExploreDecision decision;
    switch (action) {
      case DiscreteAction::kStop:
        decision.action.kind = ExploreAction::kStop;
        break;
      case DiscreteAction::kForward:
        decision.action.kind = ExploreAction::kForward;
        break;
      case DiscreteAction::kTurnLeft:
        decision.action.kind = ExploreAction::kTurnLeft;
        break;
      case DiscreteAction::kTurnRight:
        decision.action.kind = ExploreAction::kTurnRight;
        break;
    }
    return decision;
  }
  static ExploreDecision Velocity(const VelocityCommand& command) {
    ExploreDecision decision;
    decision.action.kind = ExploreAction::kVelocity;
    decision.action.v_mps = command.v_mps;
    decision.action.omega_radps = command.omega_radps;
    return decision;
  }
  static ExploreDecision Stop() { return ExploreDecision(); }
  static ExploreDecision Done(const std::string& reason) {
    ExploreDecision decision;
    decision.done = true;
    decision.reason = reason;
    return decision;
  }

  PolicyOptions options_;
  LocalObstacleLayer local_;
  std::optional<PlanarPose> local_pose_;  // the pose the local layer last moved to
  std::vector<size_t> local_marks_;       // map cells its obstacles occupy now
  int64_t last_t_ns_ = -1;
  double step_s_ = kDefaultStepS;
  ExploreAction last_action_;
  std::string done_reason_;
  Phase phase_ = Phase::kExplore;

  // The map: the last grid seen, and the one planned on (with bump obstacles).
  OccupancyGrid seen_, map_;
  OccupancyGrid frontier_map_;  // map_ without the local layer's marks: what frontiers are searched on
  bool map_changed_ = false;
  bool built_ = false;
  bool force_rebuild_ = false;
  int steps_since_rebuild_ = 0;
  Costmap costmap_;
  std::optional<DistanceField> field_;
  std::vector<Frontier> frontiers_;
  std::optional<Frontier> goal_;
  Path path_;
  std::vector<Eigen::Vector2d> blacklist_, bumps_;

  double best_goal_distance_ = 0.0;
  int steps_without_progress_ = 0;
  int bumps_on_goal_ = 0;
  bool looked_at_goal_ = false;
  int backoff_left_ = 0;
  double spun_rad_ = 0.0;
  std::optional<PlanarPose> start_pose_;

  // Lost tracking.
  std::deque<std::pair<PlanarPose, int>> history_;  // (pose, inliers), newest last
  bool lost_ = false;
  Recovery recovery_ = Recovery::kWait;
  int wait_left_ = 0;
  int attempts_ = 0;
  double turned_rad_ = 0.0;
  double best_yaw_ = 0.0;
  PlanarPose dead_reckoned_;
};

}  // namespace

std::unique_ptr<ExplorationPolicy> MakeFrontierPolicy(const PolicyOptions& options) {
  return std::make_unique<FrontierPolicy>(options);
}

}  // namespace simslam
