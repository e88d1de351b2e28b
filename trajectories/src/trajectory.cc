// Trajectory generation: path, motion model, sampling, collision check and
// summary (see trajectory.h).
#include "simslam/trajectories/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>

#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/trajectories/spline.h"

namespace simslam {
namespace {

// Waypoints closer than this are one point: a spline segment needs a length.
constexpr double kSamePointM = 1e-6;
// Spline chords checked against the mesh are at most this long; their sagitta
// (kappa h^2 / 8) is far below any clearance.
constexpr double kCheckStepM = 0.05;
// A tour whose camera poses come too close is planned again with this much
// more margin within kTourKeepOutRadiusM of every spot where they did, at
// most kTourAttempts times in all.
constexpr double kTourMarginStepM = 0.05;
constexpr double kTourKeepOutRadiusM = 0.75;
constexpr int kTourAttempts = 6;

// Truncated, not rounded: 0.299 m must not read as a clearance of 0.30 m.
std::string FormatMetres(double d) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.2f", std::floor(d * 100.0) / 100.0);
  return buffer;
}

std::string FormatPoint(const Eigen::Vector3d& p) {
  char buffer[96];
  std::snprintf(buffer, sizeof(buffer), "(%.2f, %.2f, %.2f)", p.x(), p.y(), p.z());
  return buffer;
}

[[noreturn]] void Fail(const std::string& location, const std::string& key, const std::string& message) {
  throw InputError((location.empty() ? "" : location + ": ") + key + ": " + message);
}

std::string ClearanceMessage(const std::string& what, double distance, double clearance,
                             const Eigen::Vector3d& at) {
  return what + " passes " + FormatMetres(distance) + " m from the scene mesh (clearance " +
         FormatMetres(clearance) + " m) at " + FormatPoint(at);
}

// Names waypoint segment i for messages, with the file:line of waypoint i.
[[noreturn]] void FailSegment(const TrajectoryOptions& options, size_t i, const std::string& message) {
  const std::string location =
      i < options.waypoint_locations.size() ? options.waypoint_locations[i] : options.location;
  Fail(location, options.key + ".waypoints[" + std::to_string(i) + "]->[" + std::to_string(i + 1) + "]",
       message);
}

// The first spline segment that comes closer than the clearance to the
// mesh, with its closest approach (where it goes through a wall, 0).
struct PathViolation {
  size_t segment;
  SegmentClearance clearance;
};
std::optional<PathViolation> CheckPath(const CatmullRomPath& path, const CollisionChecker& checker,
                                       double clearance) {
  for (size_t seg = 0; seg < path.num_segments(); ++seg) {
    const double s0 = path.WaypointArcLength(seg), s1 = path.WaypointArcLength(seg + 1);
    const int steps = std::max(1, static_cast<int>(std::ceil((s1 - s0) / kCheckStepM)));
    SegmentClearance worst;
    for (int k = 0; k < steps; ++k) {
      const SegmentClearance c =
          checker.CheckSegment(path.Position(s0 + (s1 - s0) * k / steps),
                               path.Position(s0 + (s1 - s0) * (k + 1) / steps), clearance);
      if (c.min_clearance_m < worst.min_clearance_m) worst = c;
    }
    if (!worst.clear) return PathViolation{seg, worst};
  }
  return std::nullopt;
}

// Where a free or hand-held camera looks at arc length s.
class Orienter {
 public:
  Orienter(const TrajectoryOptions& options, const CatmullRomPath& path) : options_(options), path_(path) {}

  // `dt` is the time since the previous call (0 for the first), for the
  // look-ahead yaw-rate limit.
  Eigen::Quaterniond At(double s, double dt) {
    const Eigen::Vector3d p = path_.Position(s);
    double fraction = 0.0;
    const size_t seg = path_.SegmentAt(s, &fraction);
    switch (options_.orientation) {
      case OrientationMode::kKeyed:
        return Slerp(options_.keyed_rotations[seg], options_.keyed_rotations[seg + 1], fraction);
      case OrientationMode::kLookAt: {
        const Eigen::Vector3d target = options_.look_at.size() == 1
                                           ? options_.look_at[0]
                                           : Eigen::Vector3d((1.0 - fraction) * options_.look_at[seg] +
                                                             fraction * options_.look_at[seg + 1]);
        if ((target - p).norm() < kSamePointM) {
          FailSegment(options_, seg, "the look_at target " + FormatPoint(target) + " is on the path");
        }
        return LookAt(p, target).quaternion();
      }
      case OrientationMode::kLookAhead:
        break;
    }
    // Past the end the look-ahead point runs on along the end tangent, so
    // the view does not swing round while the camera stops.
    const double ahead = s + options_.look_ahead, length = path_.length();
    const Eigen::Vector3d target =
        ahead <= length ? path_.Position(ahead)
                        : Eigen::Vector3d(path_.Position(length) + (ahead - length) * path_.Tangent(length));
    const Eigen::Vector3d d = target - p;
    const double horizontal = d.head<2>().norm();
    // Straight up or down has no heading of its own: keep the last one.
    if (horizontal > kSamePointM) {
      const double target = std::atan2(d.y(), d.x());
      if (!has_yaw_) {
        yaw_ = target;
        has_yaw_ = true;
      } else {
        const double limit = options_.max_yaw_rate * dt;
        yaw_ += std::clamp(std::remainder(target - yaw_, 2.0 * std::numbers::pi), -limit, limit);
      }
    }
    return CameraRotationFromYawPitchRoll(yaw_, std::atan2(d.z(), horizontal), 0.0);
  }

 private:
  const TrajectoryOptions& options_;
  const CatmullRomPath& path_;
  double yaw_ = 0.0;
  bool has_yaw_ = false;
};

int64_t FrameTime(const TrajectoryOptions& options, int64_t frame) {
  return std::llround(options.start_time_s * 1e9) +
         std::llround(static_cast<double>(frame) * 1e9 / options.rate_hz);
}

// Free and hand-held: the speed profile along the spline.
std::vector<StampedPose> FollowFree(const TrajectoryOptions& options, const CatmullRomPath& path) {
  const SpeedProfile profile(path.length(), options.max_speed, options.max_acceleration);
  const int64_t frames = static_cast<int64_t>(std::ceil(profile.duration() * options.rate_hz - 1e-9)) + 1;
  Orienter orienter(options, path);
  const HandShake shake(options.shake, options.seed);
  std::vector<StampedPose> poses;
  poses.reserve(static_cast<size_t>(frames));
  for (int64_t i = 0; i < frames; ++i) {
    const double t = static_cast<double>(i) / options.rate_hz;
    const double s = profile.ArcLengthAt(t);
    SE3d T_world_camera(orienter.At(s, i == 0 ? 0.0 : 1.0 / options.rate_hz), path.Position(s));
    if (options.motion == MotionModel::kHandheld) T_world_camera = T_world_camera * shake.Offset(t);
    poses.push_back({FrameTime(options, i), T_world_camera});
  }
  return poses;
}

// The robot: a unicycle on the floor, camera_height above it.
std::vector<StampedPose> FollowRobot(const TrajectoryOptions& options, const CatmullRomPath& path,
                                     double camera_z) {
  DiffDriveOptions robot = options.robot;
  robot.max_speed = options.max_speed;
  robot.max_acceleration = options.max_acceleration;
  const DiffDriveResult drive = SimulateDiffDrive(path, robot, options.rate_hz);
  if (!drive.reached_goal) {
    Fail(options.location, options.key + ".motion",
         "the robot cannot follow the path to its end (it turns too sharply for max_angular_speed)");
  }
  const Wobble wobble(options.wobble_amplitude, options.wobble_frequency_hz, options.seed);
  std::vector<StampedPose> poses;
  poses.reserve(drive.states.size());
  for (size_t i = 0; i < drive.states.size(); ++i) {
    const PlanarState& state = drive.states[i];
    const Eigen::Quaterniond q_world_camera =
        CameraRotationFromYawPitchRoll(state.yaw, wobble.Pitch(state.t_s), wobble.Roll(state.t_s));
    poses.push_back(
        {FrameTime(options, static_cast<int64_t>(i)),
         SE3d(q_world_camera, Eigen::Vector3d(state.position.x(), state.position.y(), camera_z))});
  }
  return poses;
}

// The motion model moves the camera off the checked spline (shake, robot
// tracking), so the poses themselves and the sweep between them are checked.
struct PoseViolation {
  size_t pose;
  SegmentClearance clearance;
};
// The first violation, and when `spots` is given the x-y of every one, at
// most one per keep-out radius, for local re-planning.
std::optional<PoseViolation> CheckPoses(const std::vector<StampedPose>& poses,
                                        const CollisionChecker& checker, double clearance,
                                        std::vector<Eigen::Vector2d>* spots = nullptr) {
  std::optional<PoseViolation> first;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector3d& p = poses[i].T_world_camera.translation();
    const Eigen::Vector3d& next = poses[std::min(i + 1, poses.size() - 1)].T_world_camera.translation();
    const SegmentClearance c = checker.CheckSegment(p, next, clearance);
    if (c.clear) continue;
    if (!first) first = PoseViolation{i, c};
    if (!spots) break;
    const Eigen::Vector2d where = c.where.head<2>();
    const bool seen = std::any_of(spots->begin(), spots->end(), [&](const Eigen::Vector2d& s) {
      return (s - where).norm() < kTourKeepOutRadiusM;
    });
    if (!seen) spots->push_back(where);
  }
  return first;
}

// The arc length of the path point nearest to p (for naming a segment).
double NearestArcLength(const CatmullRomPath& path, const Eigen::Vector3d& p) {
  double best_s = 0.0, best_d = std::numeric_limits<double>::infinity();
  const int steps = std::max(1, static_cast<int>(std::ceil(path.length() / 0.01)));
  for (int k = 0; k <= steps; ++k) {
    const double s = path.length() * k / steps;
    const double d = (path.Position(s) - p).squaredNorm();
    if (d < best_d) best_d = d, best_s = s;
  }
  return best_s;
}

void Summarise(const std::vector<StampedPose>& poses, const CollisionChecker& checker,
               TrajectorySummary* summary) {
  summary->frames = static_cast<int>(poses.size());
  summary->min_clearance_m = std::numeric_limits<double>::infinity();
  for (const StampedPose& pose : poses) {
    summary->min_clearance_m =
        std::min(summary->min_clearance_m, checker.Clearance(pose.T_world_camera.translation()));
  }
  if (poses.empty()) return;
  summary->duration_s = NsToSeconds(poses.back().t_ns - poses.front().t_ns);
  summary->length_m = PathLength(poses);
  double previous_speed = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i + 1 < poses.size(); ++i) {
    const double step =
        (poses[i + 1].T_world_camera.translation() - poses[i].T_world_camera.translation()).norm();
    const double dt = NsToSeconds(poses[i + 1].t_ns - poses[i].t_ns);
    if (dt <= 0.0) continue;  // duplicate stamps in a TUM file
    const double speed = step / dt;
    summary->max_speed = std::max(summary->max_speed, speed);
    summary->max_angular_speed = std::max(
        summary->max_angular_speed,
        AngleBetween(poses[i].T_world_camera.quaternion(), poses[i + 1].T_world_camera.quaternion()) / dt);
    if (!std::isnan(previous_speed)) {
      summary->max_acceleration = std::max(summary->max_acceleration, std::abs(speed - previous_speed) / dt);
    }
    previous_speed = speed;
  }
}

}  // namespace

bool TrajectoryOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!(rate_hz > 0.0 && std::isfinite(rate_hz))) return fail("rate_hz must be > 0");
  if (!(start_time_s >= 0.0)) return fail("start_time must be >= 0");
  if (!(clearance >= 0.0)) return fail("clearance must be >= 0");
  if (!(max_speed > 0.0)) return fail("max_speed must be > 0");
  if (!(max_acceleration > 0.0)) return fail("max_acceleration must be > 0");
  if (!(camera_height > 0.0)) return fail("camera_height must be > 0");
  if (!(look_ahead > 0.0)) return fail("look_ahead must be > 0");
  if (!(max_yaw_rate > 0.0)) return fail("max_yaw_rate must be > 0");
  if (type == TrajectoryType::kWaypoints) {
    if (waypoints.size() < 2) return fail("waypoints: need at least 2 waypoints");
    for (size_t i = 0; i + 1 < waypoints.size(); ++i) {
      const Eigen::Vector3d step = waypoints[i + 1] - waypoints[i];
      const double length = motion == MotionModel::kRobot ? step.head<2>().norm() : step.norm();
      if (length < kSamePointM) {
        return fail("waypoints[" + std::to_string(i + 1) + "]: same " +
                    (motion == MotionModel::kRobot ? "floor position" : "point") + " as waypoints[" +
                    std::to_string(i) + "]");
      }
    }
    if (orientation == OrientationMode::kKeyed && keyed_rotations.size() != waypoints.size()) {
      return fail("keyed rotations: need one per waypoint (" + std::to_string(waypoints.size()) + "), got " +
                  std::to_string(keyed_rotations.size()));
    }
  } else if (orientation == OrientationMode::kKeyed) {
    return fail("orientation: keyed rotations need type: waypoints");
  }
  if (orientation == OrientationMode::kLookAt &&
      !(look_at.size() == 1 || (type == TrajectoryType::kWaypoints && look_at.size() == waypoints.size()))) {
    return fail("look_at: need one target, or one per waypoint");
  }
  if (type == TrajectoryType::kTum && tum_path.empty())
    return fail("path: a TUM file is required for type: tum");
  if (type == TrajectoryType::kTour) {
    TourOptions tour_options = tour;
    tour_options.clearance = clearance, tour_options.camera_height = camera_height;
    std::string tour_why;
    if (!tour_options.IsValid(&tour_why)) return fail("tour: " + tour_why);
  }
  if (motion == MotionModel::kRobot) {
    if (orientation != OrientationMode::kLookAhead) {
      return fail("orientation: a robot's camera looks where it drives (look_ahead only)");
    }
    DiffDriveOptions robot_options = robot;
    robot_options.max_speed = max_speed, robot_options.max_acceleration = max_acceleration;
    std::string robot_why;
    if (!robot_options.IsValid(&robot_why)) return fail("motion: " + robot_why);
    if (!(wobble_amplitude >= 0.0)) return fail("motion: wobble_amplitude must be >= 0");
    if (!(wobble_frequency_hz > 0.0)) return fail("motion: wobble_frequency must be > 0");
  }
  if (motion == MotionModel::kHandheld) {
    std::string shake_why;
    if (!shake.IsValid(&shake_why)) return fail("motion: " + shake_why);
  }
  return true;
}

std::vector<StampedPose> GenerateTrajectory(const TrajectoryOptions& options, const Scene& scene,
                                            TrajectorySummary* summary) {
  const CollisionChecker checker(scene);
  return GenerateTrajectory(options, scene, checker, summary);
}

std::vector<StampedPose> GenerateTrajectory(const TrajectoryOptions& options, const Scene& scene,
                                            const CollisionChecker& checker, TrajectorySummary* summary,
                                            TourGridCache* tour_grids) {
  std::string why;
  if (!options.IsValid(&why)) Fail(options.location, options.key, why);
  const bool check = options.clearance > 0.0;
  std::vector<StampedPose> poses;
  std::vector<std::string> rooms_visited;
  std::optional<CatmullRomPath> path;

  std::optional<PoseViolation> violation;
  if (options.type == TrajectoryType::kTum) {
    poses = ReadTumTrajectory(options.tum_path);
    if (poses.empty()) Fail(options.location, options.key + ".path", options.tum_path + " holds no poses");
    for (size_t i = 0; i < poses.size(); ++i) {
      const Eigen::Vector3d& p = poses[i].T_world_camera.translation();
      if (p.cwiseAbs().maxCoeff() > kMaxWorldCoordinate) {
        Fail(options.location, options.key + ".path",
             options.tum_path + ": pose " + std::to_string(i + 1) +
                 " has a coordinate outside [-1e+05, 1e+05] m (a camera that far cannot be rendered)");
      }
    }
    if (check) violation = CheckPoses(poses, checker, options.clearance);
  } else if (options.type == TrajectoryType::kTour) {
    // The motion model can cut a corner the planner left room for; the tour
    // is then planned again further from the mesh around each spot where it
    // did (deterministically). Only there: a margin grown everywhere closes
    // the narrowest door of the flat before it moves the route off one
    // corner (1 in 36 robot tours failed that way by a few millimetres).
    TourOptions tour = options.tour;
    tour.clearance = options.clearance, tour.camera_height = options.camera_height, tour.seed = options.seed;
    std::vector<TourKeepOut> keep_out;
    size_t newest = 0;  // keep_out[newest..] came from the last plan's poses
    for (int attempt = 0; attempt < kTourAttempts; ++attempt) {
      const TourPlan plan = PlanTour(scene, checker, tour, keep_out, tour_grids);
      if (!plan.ok) {
        if (attempt == 0) Fail(options.location, options.key + ".tour", plan.message);
        // The wider grid closed the way (a spot by a door): hold only the
        // spline further there.
        bool relaxed = false;
        for (size_t k = newest; k < keep_out.size(); ++k) {
          relaxed = relaxed || keep_out[k].grid;
          keep_out[k].grid = false;
        }
        if (!relaxed) break;  // report the previous plan's pose
        continue;
      }
      path.emplace(plan.waypoints);
      poses = options.motion == MotionModel::kRobot ? FollowRobot(options, *path, plan.waypoints.front().z())
                                                    : FollowFree(options, *path);
      std::vector<Eigen::Vector2d> spots;
      violation = check ? CheckPoses(poses, checker, options.clearance, &spots) : std::nullopt;
      rooms_visited.clear();
      for (int room : plan.rooms_visited) rooms_visited.push_back(scene.rooms[room].name);
      if (!violation) break;
      newest = keep_out.size();
      for (const Eigen::Vector2d& spot : spots)
        keep_out.push_back({spot, kTourKeepOutRadiusM, kTourMarginStepM});
    }
  } else {
    std::vector<Eigen::Vector3d> waypoints = options.waypoints;
    double camera_z = 0.0;
    if (options.motion == MotionModel::kRobot) {
      const std::optional<double> floor_z = checker.FloorHeight(waypoints.front());
      camera_z = floor_z.value_or(0.0) + options.camera_height;
      for (Eigen::Vector3d& w : waypoints) w.z() = camera_z;
    }
    path.emplace(waypoints);
    if (check) {
      if (const std::optional<PathViolation> v = CheckPath(*path, checker, options.clearance)) {
        FailSegment(
            options, v->segment,
            ClearanceMessage("path", v->clearance.min_clearance_m, options.clearance, v->clearance.where));
      }
    }
    poses = options.motion == MotionModel::kRobot ? FollowRobot(options, *path, camera_z)
                                                  : FollowFree(options, *path);
    if (check) violation = CheckPoses(poses, checker, options.clearance);
  }

  if (violation) {
    const SegmentClearance& c = violation->clearance;
    if (options.type == TrajectoryType::kWaypoints) {
      FailSegment(options, path->SegmentAt(NearestArcLength(*path, c.where)),
                  ClearanceMessage("the camera's motion", c.min_clearance_m, options.clearance, c.where));
    }
    char when[64];
    std::snprintf(when, sizeof(when), "pose %zu (t = %.3f s)", violation->pose,
                  NsToSeconds(poses[violation->pose].t_ns));
    Fail(options.location, options.key + (options.type == TrajectoryType::kTum ? ".path" : ".tour"),
         ClearanceMessage(when, c.min_clearance_m, options.clearance, c.where));
  }
  if (summary) {
    *summary = TrajectorySummary{};
    Summarise(poses, checker, summary);
    summary->rooms_visited = std::move(rooms_visited);
  }
  return poses;
}

double PathLength(const std::vector<StampedPose>& poses) {
  double length = 0.0;
  for (size_t i = 1; i < poses.size(); ++i) {
    length += (poses[i].T_world_camera.translation() - poses[i - 1].T_world_camera.translation()).norm();
  }
  return length;
}

SE3d TrajectoryPoseAt(const std::vector<StampedPose>& poses, int64_t t_ns) {
  SIMSLAM_CHECK(!poses.empty());
  if (poses.size() == 1) return poses.front().T_world_camera;
  // The segment [i - 1, i] with t_ns < t_i, clamped to the first and last
  // segments so times outside the trajectory extrapolate.
  const auto after = std::upper_bound(poses.begin(), poses.end(), t_ns,
                                      [](int64_t t, const StampedPose& p) { return t < p.t_ns; });
  const size_t i = std::clamp<size_t>(static_cast<size_t>(after - poses.begin()), 1, poses.size() - 1);
  const StampedPose& a = poses[i - 1];
  const StampedPose& b = poses[i];
  // Exact samples stay bit for bit (slerp at u = 0 or 1 only rounds to them).
  if (t_ns == a.t_ns) return a.T_world_camera;
  if (t_ns == b.t_ns) return b.T_world_camera;
  SIMSLAM_CHECK(b.t_ns > a.t_ns);
  const double u = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return Interpolate(a.T_world_camera, b.T_world_camera, u);
}

}  // namespace simslam
