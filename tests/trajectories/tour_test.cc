// Automatic tours: every room entered, clearance kept, loops closed, same
// seed same poses; on a hand-built two-room scene and the default apartment.
#include "simslam/trajectories/tour.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "box_scenes.h"
#include "simslam/core/error.h"
#include "simslam/scenes/procedural.h"
#include "simslam/trajectories/spline.h"
#include "simslam/trajectories/trajectory.h"

namespace simslam {
namespace {

constexpr double kRoomInset = 0.2;        // m: "entered" means this far inside the room's rectangle
constexpr double kLoopClosureTol = 0.05;  // m between the first and the last camera position

bool Visits(const std::vector<StampedPose>& poses, const Room& room) {
  for (const StampedPose& pose : poses) {
    const Eigen::Vector3d& p = pose.T_world_camera.translation();
    if (p.x() > room.min.x() + kRoomInset && p.x() < room.max.x() - kRoomInset &&
        p.y() > room.min.y() + kRoomInset && p.y() < room.max.y() - kRoomInset) {
      return true;
    }
  }
  return false;
}

double MinClearance(const std::vector<StampedPose>& poses, const CollisionChecker& checker) {
  double d = std::numeric_limits<double>::infinity();
  for (const StampedPose& pose : poses) d = std::min(d, checker.Clearance(pose.T_world_camera.translation()));
  return d;
}

TrajectoryOptions TourOptionsFor(bool close_loop) {
  TrajectoryOptions options;
  options.type = TrajectoryType::kTour;
  options.tour.close_loop = close_loop;
  return options;
}

TEST(TourTest, TwoRoomsThroughTheDoorAndBack) {
  const Scene scene = testing::TwoRooms();
  const CollisionChecker checker(scene);
  TrajectorySummary summary;
  const std::vector<StampedPose> poses = GenerateTrajectory(TourOptionsFor(true), scene, checker, &summary);
  EXPECT_THAT(summary.rooms_visited, ::testing::ElementsAre("west", "east"));
  for (const Room& room : scene.rooms) EXPECT_TRUE(Visits(poses, room)) << room.name;
  EXPECT_GE(MinClearance(poses, checker), 0.3);
  EXPECT_LT((poses.front().T_world_camera.translation() - poses.back().T_world_camera.translation()).norm(),
            kLoopClosureTol);
  // Camera height above the floor found by an Embree (float) ray.
  constexpr double kFloatRayTol = 1e-5;
  for (const StampedPose& pose : poses) EXPECT_NEAR(pose.T_world_camera.translation().z(), 1.0, kFloatRayTol);
}

TEST(TourTest, MaxRoomsAndStartRoom) {
  const Scene scene = testing::TwoRooms();
  TrajectoryOptions options = TourOptionsFor(false);
  options.tour.start_room = "east";
  options.tour.max_rooms = 1;
  TrajectorySummary summary;
  const std::vector<StampedPose> poses = GenerateTrajectory(options, scene, &summary);
  EXPECT_THAT(summary.rooms_visited, ::testing::ElementsAre("east"));
  EXPECT_FALSE(Visits(poses, scene.rooms[0]));
  options.tour.start_room = "attic";
  try {
    GenerateTrajectory(options, scene);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("trajectory.tour: no room named 'attic' (rooms: west, east)"));
  }
}

TEST(TourTest, ADoorNarrowerThanTheClearanceIsAnError) {
  TrajectoryOptions options = TourOptionsFor(false);
  options.clearance = 0.55;  // the 1 m door leaves 0.5 m either side of its centre
  options.camera_height = 1.2;
  try {
    GenerateTrajectory(options, testing::TwoRooms());
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(),
                ::testing::HasSubstr("trajectory.tour: room 'east' cannot be reached keeping 0.55 m"));
  }
}

class ApartmentTourTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(GenerateProceduralScene(ProceduralOptions{}));
    checker_ = new CollisionChecker(*scene_);
  }
  static void TearDownTestSuite() {
    delete checker_;
    delete scene_;
  }
  static Scene* scene_;
  static CollisionChecker* checker_;
};
Scene* ApartmentTourTest::scene_ = nullptr;
CollisionChecker* ApartmentTourTest::checker_ = nullptr;

TEST_F(ApartmentTourTest, VisitsEveryRoomKeepingClearanceAndClosesTheLoop) {
  TrajectorySummary summary;
  const TrajectoryOptions options = TourOptionsFor(true);
  const std::vector<StampedPose> poses = GenerateTrajectory(options, *scene_, *checker_, &summary);
  EXPECT_EQ(summary.rooms_visited.size(), scene_->rooms.size());
  for (const Room& room : scene_->rooms) EXPECT_TRUE(Visits(poses, room)) << room.name;
  EXPECT_GE(MinClearance(poses, *checker_), options.clearance);
  EXPECT_EQ(summary.min_clearance_m, MinClearance(poses, *checker_));
  EXPECT_LT((poses.front().T_world_camera.translation() - poses.back().T_world_camera.translation()).norm(),
            kLoopClosureTol);
}

TEST_F(ApartmentTourTest, RobotTourKeepsClearanceAndSameSeedSamePoses) {
  TrajectoryOptions options = TourOptionsFor(false);
  options.motion = MotionModel::kRobot;
  options.camera_height = 0.6;
  options.wobble_amplitude = 0.01;
  options.seed = 5;
  const std::vector<StampedPose> a = GenerateTrajectory(options, *scene_, *checker_);
  const std::vector<StampedPose> b = GenerateTrajectory(options, *scene_, *checker_);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].t_ns, b[i].t_ns);
    ASSERT_EQ(a[i].T_world_camera.Matrix(), b[i].T_world_camera.Matrix()) << "pose " << i;  // bit for bit
  }
  EXPECT_GE(MinClearance(a, *checker_), options.clearance);
}

TEST_F(ApartmentTourTest, ReusedFloorGridsGiveTheSamePlans) {
  // Tours from every room with new seeds, planned once each way: the cache
  // may only save work, never change a waypoint.
  TourGridCache grids;
  for (const Room& room : scene_->rooms) {
    TourOptions options;
    options.start_room = room.name;
    options.seed = 11 + room.name.size();
    const TourPlan cached = PlanTour(*scene_, *checker_, options, {}, &grids);
    const TourPlan fresh = PlanTour(*scene_, *checker_, options);
    ASSERT_EQ(cached.ok, fresh.ok) << room.name;
    EXPECT_EQ(cached.waypoints, fresh.waypoints) << room.name;  // bit for bit
    EXPECT_EQ(cached.rooms_visited, fresh.rooms_visited) << room.name;
  }
  // A keep-out spot or another clearance is another grid, not the cached one.
  TourOptions options;
  const std::vector<Eigen::Vector3d> plain = PlanTour(*scene_, *checker_, options, {}, &grids).waypoints;
  const Room& first = scene_->rooms[0];
  const std::vector<TourKeepOut> keep_out = {
      {.center = 0.5 * (first.min + first.max).cast<double>(), .radius = 1.0, .extra_margin = 0.1}};
  const std::vector<Eigen::Vector3d> kept = PlanTour(*scene_, *checker_, options, keep_out, &grids).waypoints;
  EXPECT_NE(kept, plain);
  EXPECT_EQ(kept, PlanTour(*scene_, *checker_, options, keep_out).waypoints);
  options.clearance = 0.25;
  const std::vector<Eigen::Vector3d> closer = PlanTour(*scene_, *checker_, options, {}, &grids).waypoints;
  EXPECT_NE(closer, plain);
  EXPECT_EQ(closer, PlanTour(*scene_, *checker_, options).waypoints);
}

TEST_F(ApartmentTourTest, ExampleConfigsGenerateCollisionFree) {
  for (const char* name : {"apartment_waypoints", "handheld_loop", "robot_tour"}) {
    const std::string path = std::string(SIMSLAM_SOURCE_DIR) + "/configs/trajectories/" + name + ".yaml";
    const TrajectoryOptions options = ParseTrajectoryOptions(ConfigNode::LoadFile(path)["trajectory"]);
    TrajectorySummary summary;
    const std::vector<StampedPose> poses = GenerateTrajectory(options, *scene_, *checker_, &summary);
    EXPECT_GT(summary.frames, 100) << name;
    EXPECT_GE(MinClearance(poses, *checker_), options.clearance) << name;
  }
}

// Closest approach to the mesh of the plan's spline within `radius` of
// `spot` (x-y), sampled every centimetre.
double SplineClearanceNear(const TourPlan& plan, const CollisionChecker& checker, const Eigen::Vector2d& spot,
                           double radius) {
  const CatmullRomPath path(plan.waypoints);
  double d = std::numeric_limits<double>::infinity();
  for (double s = 0.0; s <= path.length(); s += 0.01) {
    const Eigen::Vector3d p = path.Position(s);
    if ((p.head<2>() - spot).norm() <= radius) d = std::min(d, checker.Clearance(p));
  }
  return d;
}

TEST(TourTest, AKeepOutSpotWidensTheMarginAroundIt) {
  // A pillar beside the west room's loop: the plain route passes it at 0.42 m.
  Scene scene = testing::TwoRooms();
  testing::AddBox(&scene, {1.8f, 1.1f, 0.f}, {2.2f, 1.4f, 2.5f}, "pillar");
  const CollisionChecker checker(scene);
  TourOptions options;
  options.close_loop = true;
  const TourPlan plain = PlanTour(scene, checker, options);
  ASSERT_TRUE(plain.ok) << plain.message;
  const Eigen::Vector2d spot(2.0, 1.25);  // the pillar's centre
  const TourKeepOut keep_out{spot, 1.0, 0.2};
  // Verified like the rest of the spline: clearance plus half the margin.
  const double widened = options.clearance + 0.5 * (options.margin + keep_out.extra_margin);
  const double before = SplineClearanceNear(plain, checker, spot, keep_out.radius);
  const TourPlan replanned = PlanTour(scene, checker, options, {keep_out});
  ASSERT_TRUE(replanned.ok) << replanned.message;
  const double after = SplineClearanceNear(replanned, checker, spot, keep_out.radius);
  EXPECT_LT(before, widened);
  EXPECT_GE(after, widened);
}

// The bug: a robot tour that came 3 mm inside the 0.3 m clearance at one
// corner was planned again with 5 cm more margin everywhere, which closed
// the study's door, so the tour failed (about 1 in 36 scene/seed pairs of
// configs/trajectories/robot_tour.yaml in 5-room flats). The margin now
// grows only around the spot.
TEST(TourRegressionTest, RobotTourShortOfTheClearanceAtOneCornerIsReplannedThereNotEverywhere) {
  ProceduralOptions flat;
  flat.num_rooms = 5;
  flat.total_area = 80.0;
  flat.seed = 4;
  const Scene scene = GenerateProceduralScene(flat);
  const CollisionChecker checker(scene);
  const std::string config = std::string(SIMSLAM_SOURCE_DIR) + "/configs/trajectories/robot_tour.yaml";
  TrajectoryOptions options = ParseTrajectoryOptions(ConfigNode::LoadFile(config)["trajectory"]);
  options.seed = 2;

  // What the old retry did: the wider margin everywhere closes a door.
  TourOptions wider = options.tour;
  wider.clearance = options.clearance, wider.camera_height = options.camera_height, wider.seed = options.seed;
  wider.margin += 0.05;
  EXPECT_THAT(PlanTour(scene, checker, wider).message, ::testing::HasSubstr("cannot be reached"));

  TrajectorySummary summary;
  const std::vector<StampedPose> poses = GenerateTrajectory(options, scene, checker, &summary);
  EXPECT_EQ(summary.rooms_visited.size(), static_cast<size_t>(options.tour.max_rooms));
  EXPECT_GE(MinClearance(poses, checker), options.clearance);
}

// The bug: goals were picked from a free-space component labelled with
// diagonal steps between two blocked cells, which A* (rightly) refuses, so a
// leg between two goals of one "component" had no path and generate aborted
// on an internal check (office seed 1085 of tools/train_depth.py's data).
// Components and A* now take the same steps.
TEST(TourRegressionTest, GoalsOfOneComponentAreJoinedByAPathInACrowdedOffice) {
  ProceduralOptions office;
  office.layout = "office";
  office.num_rooms = 6;
  office.total_area = 100.0;
  office.furniture_density = 0.8;
  office.texture_set = "rich";
  office.seed = 1085;
  const Scene scene = GenerateProceduralScene(office);
  const CollisionChecker checker(scene);
  TrajectoryOptions options = ParseTrajectoryOptions(ConfigNode::LoadString(
      "{type: tour, rate_hz: 2, max_speed: 0.5, camera_height: 1.1, motion: {model: handheld}, "
      "tour: {max_rooms: 3}}",
      "office tour"));
  options.seed = 1085;

  TrajectorySummary summary;
  const std::vector<StampedPose> poses = GenerateTrajectory(options, scene, checker, &summary);
  EXPECT_EQ(summary.rooms_visited.size(), 3u);
  EXPECT_GE(MinClearance(poses, checker), options.clearance);
}

}  // namespace
}  // namespace simslam
