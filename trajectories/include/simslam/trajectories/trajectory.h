// Camera trajectories for a scene: scripted waypoint paths, TUM files and
// automatic tours, moved along by a motion model (free, differential-drive
// robot, hand-held), sampled at a fixed rate, every pose collision-checked.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "simslam/core/config.h"
#include "simslam/core/tum.h"
#include "simslam/scenes/scene.h"
#include "simslam/trajectories/collision.h"
#include "simslam/trajectories/motion.h"
#include "simslam/trajectories/tour.h"

namespace simslam {

enum class TrajectoryType { kWaypoints, kTum, kTour };
// Where a free or hand-held camera looks (a robot's camera looks where it drives).
enum class OrientationMode {
  kLookAhead,  // at the path point look_ahead metres further on, level horizon
  kLookAt,     // at a fixed target, or at targets keyed per waypoint
  kKeyed,      // rotations keyed per waypoint, slerped along each segment
};
enum class MotionModel { kFree, kRobot, kHandheld };

struct TrajectoryOptions {
  TrajectoryType type = TrajectoryType::kWaypoints;
  double rate_hz = 30.0;          // frames per second (a typical RGB-D camera)
  double start_time_s = 1.0;      // first timestamp; TUM tools dislike t = 0
  uint64_t seed = 1;              // shake, wobble and tour choices; same seed, same poses bit for bit
  double clearance = 0.3;         // m every pose keeps from the mesh; 0 turns the check off
  double max_speed = 0.5;         // m/s cruise speed along the path (walking pace is ~1.2)
  double max_acceleration = 0.5;  // m/s^2 of the start and stop ramps
  double camera_height = 1.0;     // m above the floor, for tours and the robot

  // kWaypoints: the path, joined by a centripetal Catmull-Rom spline.
  std::vector<Eigen::Vector3d> waypoints;
  OrientationMode orientation = OrientationMode::kLookAhead;
  double look_ahead = 0.5;  // m ahead on the path (kLookAhead)
  // kLookAhead, free and hand-held: the heading turns at most this fast
  // (rad/s). Where a tour turns back on itself the look-ahead point jumps
  // behind the camera; a person turns round in a second or two, not in one
  // frame (which no tracker could follow). 120 deg/s.
  double max_yaw_rate = 2.0943951023931953;
  std::vector<Eigen::Vector3d> look_at;             // one target, or one per waypoint (kLookAt)
  std::vector<Eigen::Quaterniond> keyed_rotations;  // q_world_camera per waypoint (kKeyed)

  std::string tum_path;  // kTum: a TUM file, used as is (its own timestamps)
  TourOptions tour;      // kTour; its clearance, camera_height and seed are taken from above

  MotionModel motion = MotionModel::kFree;
  DiffDriveOptions robot;         // kRobot; its max_speed and max_acceleration are taken from above
  double wobble_amplitude = 0.0;  // rad, robot camera pitch/roll rocking; 0 = none
  double wobble_frequency_hz = 1.5;
  ShakeOptions shake;  // kHandheld

  // Where the options came from, for messages: "file:line" of the trajectory
  // map and of each waypoint; empty when built in code.
  std::string location;
  std::vector<std::string> waypoint_locations;
  std::string key = "trajectory";  // the key path messages name

  bool IsValid(std::string* why) const;
};

// Parses the `trajectory:` map; unknown keys and bad values are InputErrors
// carrying file:line. Paths (tum `path`) resolve relative to the YAML file.
TrajectoryOptions ParseTrajectoryOptions(const ConfigNode& node);

struct TrajectorySummary {
  double length_m = 0.0;           // path length of the camera positions
  double duration_s = 0.0;         // last timestamp minus first
  double min_clearance_m = 0.0;    // over all poses (+inf for an empty scene)
  double max_speed = 0.0;          // m/s, largest finite-difference speed between frames
  double max_acceleration = 0.0;   // m/s^2, largest change of that speed per frame interval
  double max_angular_speed = 0.0;  // rad/s between frames
  int frames = 0;
  std::vector<std::string> rooms_visited;  // tours: room names in order
};

// The camera trajectory (T_world_camera, int64 ns timestamps from
// start_time_s at rate_hz) and, if summary is given, its statistics. Throws
// InputError for invalid options or a path that cannot keep the clearance,
// e.g. "x.yaml:7: trajectory.waypoints[2]->[3]: path passes 0.04 m from the
// scene mesh (clearance 0.30 m) at (1.20, 0.40, 1.00)".
std::vector<StampedPose> GenerateTrajectory(const TrajectoryOptions& options, const Scene& scene,
                                            TrajectorySummary* summary = nullptr);
// The same with a checker built once for several trajectories in one scene
// (and, for tours, a cache of its floor grids: see PlanTour).
std::vector<StampedPose> GenerateTrajectory(const TrajectoryOptions& options, const Scene& scene,
                                            const CollisionChecker& checker,
                                            TrajectorySummary* summary = nullptr,
                                            TourGridCache* tour_grids = nullptr);

// T_world_camera at any time t_ns of a sampled trajectory (timestamps
// increasing): a sample's own pose at its timestamp, Interpolate between the
// two samples around t_ns, and the first or last segment's motion continued
// (constant velocity) before the start and after the end. For sensor
// effects that need poses between frames: exposure and readout intervals.
SE3d TrajectoryPoseAt(const std::vector<StampedPose>& poses, int64_t t_ns);

// Path length of the camera positions, in metres.
double PathLength(const std::vector<StampedPose>& poses);

}  // namespace simslam
