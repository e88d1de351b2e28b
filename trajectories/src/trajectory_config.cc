// The `trajectory:` YAML map -> TrajectoryOptions (see trajectory.h). Angles
// are degrees in YAML and radians in the options.
#include <cmath>
#include <numbers>

#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/trajectories/trajectory.h"

namespace simslam {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Every number has a range (docs/trajectories.md); the bounds keep a typo
// (rate_hz: 1e5, ms written as s) from running for minutes or overflowing.
double InRange(const ConfigNode& node, const std::string& key, double fallback, NumberRange range,
               const char* unit) {
  return GetNumberInRange(node, key, fallback, range, unit);
}

constexpr NumberRange kRateHz{0.0, 1000.0, true};
constexpr NumberRange kDistanceM{0.0, 100.0, true};
constexpr NumberRange kSmallLengthM{0.0, 10.0};
constexpr NumberRange kAngularRateDeg{0.0, 3600.0, true};
constexpr NumberRange kFrequencyHz{0.0, 100.0, true};
constexpr NumberRange kSmallAngleDeg{0.0, 45.0};
constexpr int kMaxWaypoints = 100000;

Eigen::Vector3d WorldPoint(const ConfigNode& node) {
  const Eigen::Vector3d p = node.As<Eigen::Vector3d>();
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > kMaxWorldCoordinate) {
    node.Fail("coordinates must be finite and in [-1e+05, 1e+05] m");
  }
  return p;
}

// A key that only means something for another type is a mistake worth naming.
void OnlyFor(const ConfigNode& node, const std::string& key, bool allowed, const std::string& what) {
  if (node.Has(key) && !allowed) node[key].Fail("only allowed with " + what);
}

std::vector<Eigen::Vector3d> PointList(const ConfigNode& list) {
  if (!list.IsSequence()) list.Fail("expected a list of [x, y, z] points");
  if (list.size() > static_cast<size_t>(kMaxWaypoints)) {
    list.Fail(std::to_string(list.size()) + " points is more than the " + std::to_string(kMaxWaypoints) +
              " allowed");
  }
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < list.size(); ++i) points.push_back(WorldPoint(list[i]));
  return points;
}

void ParseMotion(const ConfigNode& node, TrajectoryOptions* options) {
  node.ExpectMap();
  const std::string model = node.Get<std::string>("model", "free");
  if (model == "free") {
    options->motion = MotionModel::kFree;
    node.ExpectKeys({"model"});
  } else if (model == "robot") {
    options->motion = MotionModel::kRobot;
    node.ExpectKeys({"model", "max_angular_speed", "max_angular_acceleration", "pursuit_distance",
                     "wobble_amplitude", "wobble_frequency"});
    DiffDriveOptions& robot = options->robot;
    robot.max_angular_speed =
        kDegToRad *
        InRange(node, "max_angular_speed", robot.max_angular_speed / kDegToRad, kAngularRateDeg, "deg/s");
    robot.max_angular_acceleration =
        kDegToRad * InRange(node, "max_angular_acceleration", robot.max_angular_acceleration / kDegToRad,
                            {0.0, 36000.0, true}, "deg/s^2");
    robot.look_ahead = InRange(node, "pursuit_distance", robot.look_ahead, kDistanceM, "m");
    options->wobble_amplitude =
        kDegToRad *
        InRange(node, "wobble_amplitude", options->wobble_amplitude / kDegToRad, kSmallAngleDeg, "deg");
    options->wobble_frequency_hz =
        InRange(node, "wobble_frequency", options->wobble_frequency_hz, kFrequencyHz, "Hz");
  } else if (model == "handheld") {
    options->motion = MotionModel::kHandheld;
    node.ExpectKeys({"model", "shake_translation", "shake_rotation", "shake_cutoff", "shake_components"});
    ShakeOptions& shake = options->shake;
    shake.translation_amplitude =
        InRange(node, "shake_translation", shake.translation_amplitude, {0.0, 1.0}, "m");
    shake.rotation_amplitude =
        kDegToRad *
        InRange(node, "shake_rotation", shake.rotation_amplitude / kDegToRad, kSmallAngleDeg, "deg");
    shake.cutoff_hz = InRange(node, "shake_cutoff", shake.cutoff_hz, kFrequencyHz, "Hz");
    shake.components = static_cast<int>(GetIntegerInRange(node, "shake_components", shake.components, 1, 64));
  } else {
    node["model"].Fail("unknown motion model '" + model + "' (free, robot, handheld)");
  }
}

void ParseTour(const ConfigNode& node, TourOptions* tour) {
  node.ExpectKeys({"start_room", "max_rooms", "close_loop", "margin", "resolution"});
  tour->start_room = node.Get<std::string>("start_room", tour->start_room);
  tour->max_rooms = static_cast<int>(GetIntegerInRange(node, "max_rooms", tour->max_rooms, 0, 1000));
  tour->close_loop = node.Get<bool>("close_loop", tour->close_loop);
  tour->margin = InRange(node, "margin", tour->margin, kSmallLengthM, "m");
  // The planning grid's cell: finer than 1 cm costs memory, coarser than 1 m misses doors.
  tour->resolution = InRange(node, "resolution", tour->resolution, {0.01, 1.0}, "m");
}

}  // namespace

TrajectoryOptions ParseTrajectoryOptions(const ConfigNode& node) {
  node.ExpectKeys({"type", "rate_hz", "start_time", "seed", "clearance", "max_speed", "max_acceleration",
                   "camera_height", "waypoints", "orientation", "look_ahead", "max_yaw_rate", "look_at",
                   "rotations", "quaternions", "path", "tour", "motion"});
  TrajectoryOptions options;
  options.location = node.Location();
  options.key = node.path().empty() ? "trajectory" : node.path();

  const std::string type = node.Require<std::string>("type");
  if (type == "waypoints") {
    options.type = TrajectoryType::kWaypoints;
  } else if (type == "tum") {
    options.type = TrajectoryType::kTum;
  } else if (type == "tour") {
    options.type = TrajectoryType::kTour;
  } else {
    node["type"].Fail("unknown trajectory type '" + type + "' (waypoints, tum, tour)");
  }
  const bool waypoints = options.type == TrajectoryType::kWaypoints;
  OnlyFor(node, "waypoints", waypoints, "type: waypoints");
  OnlyFor(node, "rotations", waypoints, "type: waypoints");
  OnlyFor(node, "quaternions", waypoints, "type: waypoints");
  OnlyFor(node, "path", options.type == TrajectoryType::kTum, "type: tum");
  OnlyFor(node, "tour", options.type == TrajectoryType::kTour, "type: tour");

  options.rate_hz = InRange(node, "rate_hz", options.rate_hz, kRateHz, "Hz");
  // Stamps stay far below int64 nanoseconds' 9.2e9 s with any trajectory length.
  options.start_time_s = InRange(node, "start_time", options.start_time_s, {0.0, 4e9}, "s");
  options.seed = node.Get<uint64_t>("seed", options.seed);
  options.clearance = InRange(node, "clearance", options.clearance, kSmallLengthM, "m");
  options.max_speed = InRange(node, "max_speed", options.max_speed, kDistanceM, "m/s");
  options.max_acceleration =
      InRange(node, "max_acceleration", options.max_acceleration, {0.0, 1000.0, true}, "m/s^2");
  options.camera_height = InRange(node, "camera_height", options.camera_height, kDistanceM, "m");
  options.look_ahead = InRange(node, "look_ahead", options.look_ahead, kDistanceM, "m");
  options.max_yaw_rate =
      kDegToRad * InRange(node, "max_yaw_rate", options.max_yaw_rate / kDegToRad, kAngularRateDeg, "deg/s");
  if (node.Has("motion")) ParseMotion(node["motion"], &options);

  if (waypoints) {
    const ConfigNode list = node["waypoints"];
    if (list.IsNull()) node.Fail("missing required key 'waypoints'");
    options.waypoints = PointList(list);
    if (options.waypoints.size() < 2) list.Fail("need at least 2 waypoints");
    for (size_t i = 0; i < list.size(); ++i) options.waypoint_locations.push_back(list[i].Location());
  }
  if (options.type == TrajectoryType::kTum) {
    options.tum_path = node["path"].ResolvePath(node.Require<std::string>("path"));
  }
  if (options.type == TrajectoryType::kTour) ParseTour(node["tour"], &options.tour);

  // Orientation: named, or implied by the keys that configure it.
  const bool keyed = node.Has("rotations") || node.Has("quaternions");
  if (node.Has("rotations") && node.Has("quaternions"))
    node["quaternions"].Fail("give rotations or quaternions, not both");
  std::string orientation = keyed ? "keyed" : (node.Has("look_at") ? "look_at" : "look_ahead");
  orientation = node.Get<std::string>("orientation", orientation);
  if (orientation == "look_ahead") {
    options.orientation = OrientationMode::kLookAhead;
  } else if (orientation == "look_at") {
    options.orientation = OrientationMode::kLookAt;
    const ConfigNode targets = node["look_at"];
    if (targets.IsNull())
      node["orientation"].Fail("look_at needs the 'look_at' key (a point or one per waypoint)");
    if (targets.IsSequence() && targets.size() > 0 && targets[0].IsSequence()) {
      options.look_at = PointList(targets);
      if (options.look_at.size() != options.waypoints.size()) {
        targets.Fail("need one target per waypoint (" + std::to_string(options.waypoints.size()) + "), got " +
                     std::to_string(options.look_at.size()));
      }
    } else {
      options.look_at = {WorldPoint(targets)};
    }
  } else if (orientation == "keyed") {
    options.orientation = OrientationMode::kKeyed;
    if (!keyed)
      node["orientation"].Fail("keyed needs 'rotations' ([yaw, pitch, roll] degrees) or 'quaternions'");
    const ConfigNode list = node[node.Has("rotations") ? "rotations" : "quaternions"];
    if (!list.IsSequence()) list.Fail("expected one entry per waypoint");
    if (list.size() != options.waypoints.size()) {
      list.Fail("need one entry per waypoint (" + std::to_string(options.waypoints.size()) + "), got " +
                std::to_string(list.size()));
    }
    for (size_t i = 0; i < list.size(); ++i) {
      if (node.Has("rotations")) {
        const Eigen::Vector3d ypr = kDegToRad * list[i].As<Eigen::Vector3d>();
        options.keyed_rotations.push_back(CameraRotationFromYawPitchRoll(ypr[0], ypr[1], ypr[2]));
      } else {
        const Eigen::Vector4d xyzw = list[i].As<Eigen::Vector4d>();
        if (!(xyzw.norm() > 1e-9)) list[i].Fail("quaternion must not be zero");
        options.keyed_rotations.push_back(
            Eigen::Quaterniond(xyzw[3], xyzw[0], xyzw[1], xyzw[2]).normalized());
      }
    }
  } else {
    node["orientation"].Fail("unknown orientation '" + orientation + "' (look_ahead, look_at, keyed)");
  }
  if (keyed && options.orientation != OrientationMode::kKeyed) {
    node["orientation"].Fail("rotations/quaternions need orientation: keyed");
  }

  std::string why;
  if (!options.IsValid(&why)) throw InputError(options.location + ": " + options.key + ": " + why);
  return options;
}

}  // namespace simslam
