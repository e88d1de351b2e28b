// The closed exploration loop, its robot motion and its run folder (see
// explore_loop.h). Only here do ground truth (scene, renderer, collision
// checker) and the systems under test (SLAM, policy) meet.
#include "simslam/sim/explore_loop.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>

#include "dataset_io.h"
#include "explore_output.h"
#include "explore_record.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/renderer/renderer.h"
#include "simslam/renderer/sensor.h"
#include "simslam/sim/explore_score.h"
#include "simslam/sim/generate_config.h"
#include "simslam/slam/run_slam.h"
#include "simslam/slam/slam.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;
using sim_internal::CoverageRow;

// Rng streams of the run seed, one per consumer, so adding one changes no other.
constexpr uint64_t kActuationStream = 1;
constexpr uint64_t kStartStream = 2;
constexpr uint64_t kRenderStream = 3;
constexpr uint64_t kDepthSensorStream = 4;
// Continuous moves are integrated in this many chords per control period.
constexpr int kSubsteps = 10;
constexpr int kBisections = 12;
constexpr int kStartCandidates = 16;          // sampled starts compared by explorable area
constexpr int64_t kStartTimeNs = 1000000000;  // first stamp 1 s: TUM tools dislike t = 0
constexpr const char* kIncomplete = ".incomplete";

std::string Join(const std::string& dir, const std::string& name) { return (fs::path(dir) / name).string(); }
double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

double WrapAngle(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

// What the run folder holds that explore writes (cleaned before a new run).
const char* const kRunFiles[] = {"metrics.json", "coverage.csv", "coverage.png", "topdown.png", "report.html",
                                 "timing.json",  "sequence",     "agent",        kIncomplete};

void PrepareRunFolder(const ExploreRunOptions& options) {
  const std::string& dir = options.out_dir;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(dir + ": exists and is not a folder");
  const bool ours = fs::exists(Join(dir, "metrics.json"), ec) || fs::exists(Join(dir, kIncomplete), ec);
  if (fs::exists(dir, ec) && !fs::is_empty(dir, ec) && !ours && !options.force) {
    throw InputError(dir + ": exists and is not an explore run (use --force to write into it)");
  }
  for (const char* name : kRunFiles) fs::remove_all(Join(dir, name), ec);
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create: " + ec.message());
  WriteFileAtomic(Join(dir, kIncomplete), "running\n");
}

// The run failed: metrics.json says so and why, the marker stays.
void MarkIncomplete(const std::string& dir, const std::string& reason, int steps) {
  Json json;
  json["format"] = "simslam-explore-run";
  json["complete"] = false;
  json["reason"] = reason;
  json["steps"] = steps;
  try {
    WriteFileAtomic(Join(dir, kIncomplete), reason + "\n");
    WriteFileAtomic(Join(dir, "metrics.json"), json.dump(1) + "\n");
  } catch (const InputError&) {
    // The folder is gone or full: nothing more to record.
  }
}

Scene BuildExploreScene(const ExploreConfig& config) {
  // BuildScene reads only the config's path, text and scene kind.
  GenerateConfig scene_config;
  scene_config.path = config.path;
  scene_config.text = config.text;
  scene_config.scene_procedural = config.scene_procedural;
  return BuildScene(scene_config, config.scene_seed);
}

// Median of a copy.
double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

Json Nullable(bool present, double value) { return present ? Json(value) : Json(nullptr); }

std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

class ProgressLine {
 public:
  ProgressLine(bool enabled, int total)
      : enabled_(enabled), tty_(isatty(2)), total_(total), start_(Clock::now()) {}
  void Update(int step, double coverage, int collisions, bool final_line = false) {
    if (!enabled_) return;
    const Clock::time_point now = Clock::now();
    const bool decile = step * 10 / std::max(1, total_) != last_decile_;
    if (final_line ? step == last_step_ : (tty_ ? Seconds(now - last_) < 0.5 : !decile)) return;
    last_ = now;
    last_step_ = step;
    last_decile_ = step * 10 / std::max(1, total_);
    const double elapsed = Seconds(now - start_);
    std::fprintf(stderr, "%sexplore: step %d/%d, %.1f steps/s, coverage %.1f %%, collisions %d%s",
                 tty_ ? "\r" : "", step, total_, elapsed > 0.0 ? step / elapsed : 0.0, 100.0 * coverage,
                 collisions, tty_ && !final_line ? "" : "\n");
  }

 private:
  bool enabled_, tty_;
  int total_;
  int last_decile_ = 0;
  int last_step_ = -1;
  Clock::time_point start_, last_{};
};

struct StartChoice {
  BodyPose pose;
  ExplorableArea area;
};

StartChoice ChooseStart(const ExploreConfig& config, const OccupancyGrid& gt, const RobotMotion& motion) {
  const RobotOptions& robot = config.robot;
  StartChoice choice;
  if (robot.start) {
    choice.pose.xy = robot.start->head<2>();
    choice.pose.yaw = (*robot.start)[2];
    choice.area = FindExplorableArea(gt, choice.pose.xy, robot.radius);
    char where[96];
    std::snprintf(where, sizeof where, "(%.3f, %.3f)", choice.pose.xy.x(), choice.pose.xy.y());
    if (!motion.Clear(choice.pose.xy)) {
      throw InputError(config.path + ": robot.start: " + where +
                       " is inside an obstacle or wall (the robot's " + Fixed(robot.radius, 2) +
                       " m radius touches the mesh)");
    }
    if (!choice.area.start_ok) {
      throw InputError(config.path + ": robot.start: " + where +
                       " is not a free spot of the GT grid with the robot's radius around it");
    }
    return choice;
  }
  std::vector<int> free_cells;
  for (size_t i = 0; i < gt.cells.size(); ++i) {
    if (gt.cells[i] == OccupancyGrid::kFree) free_cells.push_back(static_cast<int>(i));
  }
  if (free_cells.empty()) throw InputError(config.path + ": scene: no free floor in the robot's height band");
  Rng rng = Rng(config.seed).Fork(kStartStream);
  int candidates = 0;
  // Random free cells until kStartCandidates fit the robot; the one that
  // reaches the most area wins (not a closet behind the sofa).
  for (int attempt = 0; attempt < 100 * kStartCandidates && candidates < kStartCandidates; ++attempt) {
    const int index =
        free_cells[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(free_cells.size()) - 1))];
    const double yaw = rng.Uniform(-std::numbers::pi, std::numbers::pi);
    const Eigen::Vector2d xy = gt.CellCenter(index % gt.width, index / gt.width);
    if (!motion.Clear(xy)) continue;
    ExplorableArea area = FindExplorableArea(gt, xy, robot.radius);
    if (!area.start_ok) continue;
    ++candidates;
    if (area.cells > choice.area.cells) {
      choice.pose = {xy, yaw};
      choice.area = std::move(area);
    }
  }
  if (candidates == 0) throw InputError(config.path + ": scene: no free spot where the robot fits");
  return choice;
}

// The path of the policy's frame in the GT world: fixed by the first pose
// the SLAM gave, whose world frame hangs under that camera.
std::optional<SE3d> MapLink(const std::vector<std::optional<SE3d>>& T_map_camera,
                            const std::vector<SE3d>& T_world_camera) {
  for (size_t i = 0; i < T_map_camera.size(); ++i) {
    if (T_map_camera[i]) return T_world_camera[i] * T_map_camera[i]->Inverse();
  }
  return std::nullopt;
}

}  // namespace

SE3d CameraPoseOf(const BodyPose& T_world_body, double camera_z) {
  const Eigen::Matrix3d R_world_body =
      Eigen::AngleAxisd(T_world_body.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return SE3d(R_world_body * R_world_cvcamera_looking_x(),
              Eigen::Vector3d(T_world_body.xy.x(), T_world_body.xy.y(), camera_z));
}

RobotMotion::RobotMotion(const CollisionChecker& checker, const RobotOptions& options, double floor_z,
                         uint64_t noise_seed)
    : checker_(checker), options_(options), rng_(noise_seed) {
  // Sphere centres from the band's bottom + radius to its top - radius, at
  // most a radius apart (IsValid keeps the band at least two radii tall).
  const double bottom = floor_z + options.obstacle_min_height + options.radius;
  const double top = floor_z + options.height - options.radius;
  const int count = std::max(1, static_cast<int>(std::ceil((top - bottom) / options.radius)) + 1);
  for (int k = 0; k < count; ++k)
    sphere_heights_.push_back(count == 1 ? bottom : bottom + (top - bottom) * k / (count - 1));
}

bool RobotMotion::Clear(const Eigen::Vector2d& xy) const {
  for (const double z : sphere_heights_) {
    if (checker_.Clearance(Eigen::Vector3d(xy.x(), xy.y(), z), options_.radius) < options_.radius)
      return false;
  }
  return true;
}

MotionResult RobotMotion::MoveStraight(const BodyPose& from, double distance) const {
  MotionResult result;
  result.pose = from;
  const Eigen::Vector2d direction(std::cos(from.yaw), std::sin(from.yaw));
  const auto clear_to = [&](double u) {
    const Eigen::Vector2d end = from.xy + u * distance * direction;
    for (const double z : sphere_heights_) {
      if (!checker_
               .CheckSegment(Eigen::Vector3d(from.xy.x(), from.xy.y(), z),
                             Eigen::Vector3d(end.x(), end.y(), z), options_.radius)
               .clear) {
        return false;
      }
    }
    return true;
  };
  double reached = 1.0;
  if (!clear_to(1.0)) {
    result.collided = true;
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < kBisections && (hi - lo) * std::abs(distance) > kContactTolerance; ++i) {
      const double mid = 0.5 * (lo + hi);
      (clear_to(mid) ? lo : hi) = mid;
    }
    reached = lo;
  }
  result.pose.xy = from.xy + reached * distance * direction;
  result.distance_m = reached * std::abs(distance);
  return result;
}

MotionResult RobotMotion::Apply(const BodyPose& from, const ExploreAction& action) {
  const DiffDriveOptions& drive = options_.drive;
  const double period = 1.0 / options_.control_rate_hz;
  // Two normals per action whatever it is, so the noise of step k does not
  // depend on the actions before it.
  const double n_distance = rng_.Normal(), n_angle = rng_.Normal();
  MotionResult result;
  result.pose = from;
  switch (action.kind) {
    case ExploreAction::kStop:
      v_ = omega_ = 0.0;
      result.duration_s = period;
      return result;
    case ExploreAction::kTurnLeft:
    case ExploreAction::kTurnRight: {
      v_ = omega_ = 0.0;
      const double sign = action.kind == ExploreAction::kTurnLeft ? 1.0 : -1.0;
      result.pose.yaw = WrapAngle(from.yaw + sign * options_.turn_step + options_.turn_sigma * n_angle);
      result.duration_s = options_.turn_step / drive.max_angular_speed;
      return result;
    }
    case ExploreAction::kForward: {
      v_ = omega_ = 0.0;
      BodyPose heading = from;
      heading.yaw = WrapAngle(from.yaw + options_.turn_sigma * n_angle);
      result = MoveStraight(heading, options_.forward_step + options_.forward_sigma * n_distance);
      result.duration_s = options_.forward_step / drive.max_speed;
      return result;
    }
    case ExploreAction::kVelocity:
      break;
  }
  // v/omega for one period within the speed limits and the acceleration
  // limits against the last executed command.
  const double v_cmd = std::clamp(action.v_mps, -drive.max_speed, drive.max_speed);
  const double w_cmd = std::clamp(action.omega_radps, -drive.max_angular_speed, drive.max_angular_speed);
  v_ = std::clamp(v_cmd, v_ - drive.max_acceleration * period, v_ + drive.max_acceleration * period);
  omega_ = std::clamp(w_cmd, omega_ - drive.max_angular_acceleration * period,
                      omega_ + drive.max_angular_acceleration * period);
  // Noise as a random walk: per forward_step of distance and per turn_step
  // of rotation it has the discrete actions' spread.
  const double distance = v_ * period, turn = omega_ * period;
  const double d =
      distance + options_.forward_sigma * std::sqrt(std::abs(distance) / options_.forward_step) * n_distance;
  const double a =
      turn + options_.turn_sigma *
                 std::sqrt(std::abs(turn) / options_.turn_step + std::abs(distance) / options_.forward_step) *
                 n_angle;
  result.duration_s = period;
  BodyPose pose = from;
  for (int k = 0; k < kSubsteps; ++k) {
    BodyPose chord = pose;
    chord.yaw = WrapAngle(from.yaw + a * (k + 0.5) / kSubsteps);
    const MotionResult piece = MoveStraight(chord, d / kSubsteps);
    pose.xy = piece.pose.xy;
    pose.yaw = WrapAngle(from.yaw + a * (k + 1.0) / kSubsteps);
    result.distance_m += piece.distance_m;
    if (piece.collided) {
      result.collided = true;
      v_ = omega_ = 0.0;
      break;
    }
  }
  result.pose = pose;
  return result;
}

bool ExploreRunOptions::IsValid(std::string* why) const {
  if (out_dir.empty()) {
    if (why) *why = "--out: required";
    return false;
  }
  return true;
}

ExploreSummary RunExplore(const ExploreConfig& config, const ExploreRunOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (!config.IsValid(&why)) throw InputError(config.path + ": " + why);
  PrepareRunFolder(options);
  const std::string& dir = options.out_dir;
  ExploreSummary summary;
  try {
    const Clock::time_point start_wall = Clock::now();
    const Scene scene = BuildExploreScene(config);
    const CollisionChecker checker(scene);
    const RobotOptions& robot = config.robot;
    // The floor under the start (or the first room's centre, or the scene's).
    Eigen::Vector2d probe =
        checker.bounds().Empty()
            ? Eigen::Vector2d::Zero()
            : Eigen::Vector2d(0.5 * (checker.bounds().min + checker.bounds().max).head<2>().cast<double>());
    if (!scene.rooms.empty()) probe = (0.5 * (scene.rooms[0].min + scene.rooms[0].max)).cast<double>();
    if (robot.start) probe = robot.start->head<2>();
    const double floor_z = FloorUnder(checker, probe, robot.camera_height);
    const double camera_z = floor_z + robot.camera_height;

    const OccupancyGrid gt_grid = BuildSceneGrid(checker, floor_z, robot, config.scoring);
    RobotMotion motion(checker, robot, floor_z, Rng(config.seed).Fork(kActuationStream).NextU64());
    StartChoice start = ChooseStart(config, gt_grid, motion);
    summary.explorable_m2 = start.area.area_m2;
    CoverageTracker coverage(gt_grid, start.area.explorable, floor_z, robot, config.scoring);

    RenderOptions render = config.render;
    render.seed = Rng(config.seed).Fork(kRenderStream).NextU64();
    const std::unique_ptr<Renderer> renderer = CreateRenderer(config.backend, scene, render);
    const RayTable rays = RayTable::Build(config.camera);
    SensorModelOptions depth_sensor = config.depth_sensor;
    depth_sensor.seed = Rng(config.seed).Fork(kDepthSensorStream).NextU64();
    const bool use_sensor = depth_sensor.model != "none";

    const std::unique_ptr<DepthProvider> depth_provider =
        CreateDepthProvider(config.depth_source, config.camera, config.depth_provider);
    const bool slam_pose = config.pose == PoseSource::kSlam;
    std::unique_ptr<SlamSystem> slam;
    if (slam_pose) {
      slam = std::make_unique<SlamSystem>(
          config.camera,
          WithProviderDepthNoise(config.slam, *depth_provider, /*config_given=*/!config.slam_config.empty()),
          robot.camera_height);
    }
    const std::unique_ptr<ExplorationPolicy> policy = CreatePolicy(config.policy, config.policy_options);
    std::optional<sim_internal::SequenceRecorder> recorder;
    if (options.record) recorder.emplace(Join(dir, "sequence"), config, depth_sensor.seed);
    const bool external = config.policy == "external";
    const std::string agent_dir = Join(dir, "agent");
    if (external) fs::create_directories(agent_dir);

    BodyPose body = start.pose;
    int64_t t_ns = kStartTimeNs;
    bool bumped = false;
    Frame frame;
    std::vector<CoverageRow> rows;
    std::vector<SE3d> T_world_camera_true;
    std::vector<std::optional<SE3d>> T_map_camera;  // what the policy was given
    std::vector<int64_t> stamps;
    std::vector<double> render_ms, coverage_ms, slam_ms, policy_ms;
    std::shared_ptr<const OccupancyGrid> live_grid;
    summary.reason = "step budget";
    ProgressLine progress(options.progress, config.steps);
    const Clock::time_point loop_start = Clock::now();
    for (int step = 0; step < config.steps; ++step) {
      const SE3d T_world_camera = CameraPoseOf(body, camera_z);
      const Clock::time_point render_start = Clock::now();
      renderer->Render(config.camera, T_world_camera, &frame);
      render_ms.push_back(1e3 * Seconds(Clock::now() - render_start));
      const Clock::time_point coverage_start = Clock::now();
      coverage.Integrate(frame.range, rays, T_world_camera);
      coverage_ms.push_back(1e3 * Seconds(Clock::now() - coverage_start));
      const ImageF32 depth_seen =
          use_sensor
              ? ApplyDepthSensorModel(depth_sensor, frame, rays, T_world_camera, static_cast<uint64_t>(step))
              : ImageF32();
      const ImageF32 depth_m =
          depth_provider->Depth(frame.rgb, !depth_provider->UsesSequenceDepth() ? ImageF32()
                                           : config.depth_source == "sensor"    ? depth_seen
                                                                                : frame.depth_z);

      ExploreObservation observation;
      observation.step = step;
      observation.t_ns = t_ns;
      observation.bumped = bumped;
      // The live sensor, as the SLAM got it: the policy's local obstacle layer.
      observation.depth_z = &depth_m;
      observation.camera = &config.camera;
      if (recorder)
        std::tie(observation.rgb_path, observation.depth_path) =
            recorder->Add(t_ns, frame, depth_seen, T_world_camera);
      if (slam_pose) {
        const Clock::time_point slam_start = Clock::now();
        const TrackResult track = slam->Track(t_ns, frame.rgb, depth_m);
        slam_ms.push_back(1e3 * Seconds(Clock::now() - slam_start));
        observation.T_world_camera = track.T_world_camera;
        observation.tracking = track.state;
        observation.features = track.features;
        observation.inliers = track.inliers;
        live_grid = slam->LiveGrid();
        observation.grid = live_grid.get();
      } else {
        observation.T_world_camera = T_world_camera;
        observation.grid = &coverage.observed();
      }
      if (external) {
        if (!recorder) {
          observation.rgb_path = Join(agent_dir, "rgb.png");
          observation.depth_path = Join(agent_dir, "depth.png");
          WriteImage(observation.rgb_path, frame.rgb);
          WriteImage(observation.depth_path, EncodeDepth(depth_m));
        }
        if (observation.grid && observation.grid->width > 0) {
          observation.grid_path = Join(agent_dir, "grid.yaml");
          WriteMapServerGrid(observation.grid_path, *observation.grid);
        }
      }
      T_world_camera_true.push_back(T_world_camera);
      T_map_camera.push_back(observation.T_world_camera);
      stamps.push_back(t_ns);
      if (observation.T_world_camera) ++summary.tracked_steps;

      CoverageRow row;
      row.step = step;
      row.t_s = NsToSeconds(t_ns - kStartTimeNs);
      row.coverage_m2 = coverage.covered_m2();
      row.coverage =
          start.area.cells > 0 ? static_cast<double>(coverage.covered_cells()) / start.area.cells : 0.0;
      row.collisions = summary.collisions;
      row.path_m = summary.path_length_m;
      rows.push_back(row);
      if (summary.steps_to_50 < 0 && row.coverage >= 0.5) summary.steps_to_50 = step;
      if (summary.steps_to_90 < 0 && row.coverage >= 0.9) summary.steps_to_90 = step;
      summary.steps = step + 1;
      progress.Update(step + 1, row.coverage, summary.collisions);

      const Clock::time_point decide_start = Clock::now();
      const ExploreDecision decision = policy->Decide(observation);
      policy_ms.push_back(1e3 * Seconds(Clock::now() - decide_start));
      if (decision.done) {
        summary.reason = "done: " + decision.reason;
        break;
      }
      const MotionResult moved = motion.Apply(body, decision.action);
      body = moved.pose;
      bumped = moved.collided;
      summary.collisions += moved.collided;
      summary.path_length_m += moved.distance_m;
      t_ns += std::max<int64_t>(1000, static_cast<int64_t>(std::llround(moved.duration_s * 1e9)));
    }
    summary.loop_s = Seconds(Clock::now() - loop_start);
    progress.Update(summary.steps, rows.empty() ? 0.0 : rows.back().coverage, summary.collisions, true);
    summary.sim_time_s = rows.empty() ? 0.0 : rows.back().t_s;
    summary.coverage_m2 = rows.empty() ? 0.0 : rows.back().coverage_m2;
    summary.coverage = rows.empty() ? 0.0 : rows.back().coverage;

    // SLAM accuracy: the online poses the policy used, and the final
    // trajectory, each SE3-aligned to the truth.
    std::vector<Eigen::Vector3d> est, truth;
    for (size_t i = 0; i < T_map_camera.size(); ++i) {
      if (!T_map_camera[i]) continue;
      est.push_back(T_map_camera[i]->translation());
      truth.push_back(T_world_camera_true[i].translation());
    }
    const OccupancyGrid* final_grid = &coverage.observed();
    OccupancyGrid slam_grid;
    SE3d T_world_map;
    bool have_ate = false;
    if (slam_pose) {
      summary.ate_rmse_m = AlignedAteRmse(est, truth);
      const SlamSummary slam_summary = slam->Finish();
      std::map<int64_t, size_t> index_of;
      for (size_t i = 0; i < stamps.size(); ++i) index_of[stamps[i]] = i;
      std::vector<Eigen::Vector3d> est_final, truth_final;
      for (const StampedPose& p : slam_summary.trajectory) {
        const auto it = index_of.find(p.t_ns);
        if (it == index_of.end()) continue;
        est_final.push_back(p.T_world_camera.translation());
        truth_final.push_back(T_world_camera_true[it->second].translation());
      }
      summary.ate_final_rmse_m = AlignedAteRmse(est_final, truth_final);
      have_ate = est.size() >= 3;
      const std::shared_ptr<const OccupancyGrid> grid = slam->LiveGrid();
      slam_grid = grid && grid->width > 0 ? *grid : slam->BuildGrid(0.0);
      final_grid = &slam_grid;
      T_world_map = MapLink(T_map_camera, T_world_camera_true).value_or(SE3d());
    }
    const GridIoU iou = CompareGrids(gt_grid, *final_grid, T_world_map, coverage.seen());
    summary.grid_iou = iou.mean;
    summary.complete = true;
    summary.wall_s = Seconds(Clock::now() - start_wall);
    summary.steps_per_s = summary.loop_s > 0.0 ? summary.steps / summary.loop_s : 0.0;
    summary.render_median_ms = Median(render_ms);
    summary.coverage_median_ms = Median(coverage_ms);
    summary.slam_median_ms = Median(slam_ms);
    summary.policy_median_ms = Median(policy_ms);

    // Outputs: images and tables first, the recorded sequence, metrics.json
    // last (with the marker removed after it, the run is complete).
    WriteFileAtomic(Join(dir, "coverage.csv"), sim_internal::CoverageCsv(rows));
    sim_internal::WriteCoveragePlot(Join(dir, "coverage.png"), rows);
    sim_internal::TopDownLayers layers;
    layers.gt = &gt_grid;
    layers.explorable = &start.area.explorable;
    layers.seen = &coverage.seen();
    for (const SE3d& T : T_world_camera_true) layers.true_path.push_back(T.translation().head<2>());
    if (slam_pose) {
      for (const auto& T : T_map_camera) {
        if (T) layers.estimated_path.push_back((T_world_map * T->translation()).head<2>());
      }
    }
    // The frontiers are cells of the last grid the policy was given.
    const OccupancyGrid* policy_grid = slam_pose ? live_grid.get() : &coverage.observed();
    for (const Frontier& frontier : policy_grid ? policy->Frontiers() : std::vector<Frontier>()) {
      std::vector<Eigen::Vector2d> cells;
      for (const Eigen::Vector2i& c : frontier.cells) {
        const Eigen::Vector2d p_map = policy_grid->CellCenter(c.x(), c.y());
        cells.push_back((T_world_map * Eigen::Vector3d(p_map.x(), p_map.y(), 0.0)).head<2>());
      }
      layers.frontiers.push_back(std::move(cells));
    }
    sim_internal::WriteTopDown(Join(dir, "topdown.png"), layers);
    if (recorder) recorder->Finish(scene, checker, floor_z, config.scene_seed);

    Json metrics;
    metrics["format"] = "simslam-explore-run";
    metrics["complete"] = true;
    metrics["reason"] = summary.reason;
    metrics["config"] = {{"file", fs::path(config.path).filename().string()},
                         {"policy", config.policy},
                         {"pose", PoseSourceName(config.pose)},
                         {"depth", config.depth_source},
                         {"actions", ActionModeName(config.actions)},
                         {"seed", config.seed},
                         {"scene_seed", config.scene_seed},
                         {"steps_budget", config.steps},
                         {"version", SIMSLAM_VERSION}};
    metrics["start"] = {{"x", start.pose.xy.x()},
                        {"y", start.pose.xy.y()},
                        {"yaw_deg", start.pose.yaw * 180.0 / std::numbers::pi}};
    metrics["steps"] = summary.steps;
    metrics["sim_time_s"] = summary.sim_time_s;
    metrics["explorable_m2"] = summary.explorable_m2;
    metrics["coverage_m2"] = summary.coverage_m2;
    metrics["coverage"] = summary.coverage;
    metrics["coverage_per_s_m2"] = summary.sim_time_s > 0.0 ? summary.coverage_m2 / summary.sim_time_s : 0.0;
    metrics["steps_to_50"] = summary.steps_to_50 >= 0 ? Json(summary.steps_to_50) : Json(nullptr);
    metrics["steps_to_90"] = summary.steps_to_90 >= 0 ? Json(summary.steps_to_90) : Json(nullptr);
    metrics["time_to_50_s"] =
        summary.steps_to_50 >= 0 ? Json(rows[static_cast<size_t>(summary.steps_to_50)].t_s) : Json(nullptr);
    metrics["time_to_90_s"] =
        summary.steps_to_90 >= 0 ? Json(rows[static_cast<size_t>(summary.steps_to_90)].t_s) : Json(nullptr);
    metrics["collisions"] = summary.collisions;
    metrics["path_length_m"] = summary.path_length_m;
    metrics["tracked_steps"] = summary.tracked_steps;
    metrics["ate_rmse_m"] = Nullable(have_ate, summary.ate_rmse_m);
    metrics["ate_final_rmse_m"] = Nullable(have_ate, summary.ate_final_rmse_m);
    metrics["grid_iou"] = iou.mean;
    metrics["grid_iou_free"] = iou.free;
    metrics["grid_iou_occupied"] = iou.occupied;
    metrics["grid_iou_cells"] = iou.cells;
    metrics["recorded"] = options.record ? Json("sequence") : Json(nullptr);

    std::vector<std::pair<std::string, std::string>> table = {
        {"policy / pose / actions / depth", config.policy + " / " + PoseSourceName(config.pose) + " / " +
                                                ActionModeName(config.actions) + " / " + config.depth_source},
        {"steps", std::to_string(summary.steps) + " (" + summary.reason + ")"},
        {"explorable area", Fixed(summary.explorable_m2, 2) + " m2"},
        {"coverage", Fixed(100.0 * summary.coverage, 1) + " % (" + Fixed(summary.coverage_m2, 2) + " m2)"},
        {"steps to 50 % / 90 %", (summary.steps_to_50 >= 0 ? std::to_string(summary.steps_to_50) : "-") +
                                     " / " +
                                     (summary.steps_to_90 >= 0 ? std::to_string(summary.steps_to_90) : "-")},
        {"collisions", std::to_string(summary.collisions)},
        {"path length", Fixed(summary.path_length_m, 2) + " m"},
        {"SLAM ATE (online / final, SE3-aligned)",
         have_ate ? Fixed(summary.ate_rmse_m, 4) + " / " + Fixed(summary.ate_final_rmse_m, 4) + " m" : "-"},
        {"grid IoU (mean of free, occupied)",
         Fixed(iou.mean, 3) + " (" + Fixed(iou.free, 3) + ", " + Fixed(iou.occupied, 3) + ")"},
    };
    sim_internal::WriteReport(Join(dir, "report.html"),
                              "simslam explore: " + fs::path(config.path).filename().string(), table,
                              {Join(dir, "coverage.png"), Join(dir, "topdown.png")});
    Json timing;
    timing["wall_s"] = summary.wall_s;
    timing["loop_s"] = summary.loop_s;
    timing["steps_per_s"] = summary.steps_per_s;
    timing["render_median_ms"] = summary.render_median_ms;
    timing["coverage_median_ms"] = summary.coverage_median_ms;
    timing["slam_median_ms"] = summary.slam_median_ms;
    timing["policy_median_ms"] = summary.policy_median_ms;
    WriteFileAtomic(Join(dir, "timing.json"), timing.dump(1) + "\n");
    WriteFileAtomic(Join(dir, "metrics.json"), metrics.dump(1) + "\n");
    std::error_code ec;
    fs::remove(Join(dir, kIncomplete), ec);
  } catch (const std::exception& e) {
    MarkIncomplete(dir, e.what(), summary.steps);
    throw;
  }
  return summary;
}

}  // namespace simslam
