// Trajectory readers: TUM, KITTI, EuRoC, format detection and bad input.
#include "simslam/eval/trajectory_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>

#include "simslam/core/error.h"

namespace simslam {
namespace {

constexpr double kExact = 1e-12;  // values written with enough digits to round-trip

class TrajectoryIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("simslam_traj_io_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  // The InputError message of reading `text`, or "" if it reads.
  std::string ErrorOf(const std::string& text, TrajectoryFormat format = TrajectoryFormat::kAuto) {
    try {
      ReadTrajectory(Write("bad.txt", text), {format, ""});
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }

  std::filesystem::path dir_;
};

TEST_F(TrajectoryIoTest, TumWithCommentsCommasAndExactStamps) {
  const std::string path = Write("gt.txt",
                                 "# timestamp tx ty tz qx qy qz qw\n"
                                 "1305031102.175304 1 2 3 0 0 0 1\n\n"
                                 "1305031102.211214,1.5,2,3,0,0,0.7071067811865476,0.7071067811865476\n");
  EXPECT_EQ(DetectTrajectoryFormat(path), TrajectoryFormat::kTum);
  const TrajectoryFile file = ReadTrajectory(path);
  ASSERT_EQ(file.poses.size(), 2u);
  EXPECT_TRUE(file.warnings.empty());
  EXPECT_EQ(file.poses[0].t_ns, 1305031102175304000);
  EXPECT_EQ(file.poses[1].t_ns, 1305031102211214000);
  EXPECT_NEAR(file.poses[1].T_world_camera.translation().x(), 1.5, kExact);
  EXPECT_NEAR(RotationAngle(file.poses[1].T_world_camera.rotation()), std::numbers::pi / 2, kExact);
}

TEST_F(TrajectoryIoTest, KittiRowMajorWithAndWithoutTimes) {
  // Pose 1: 90 deg about z, at (4, 5, 6).
  const std::string path = Write("kitti.txt",
                                 "1 0 0 1 0 1 0 2 0 0 1 3\n"
                                 "0 -1 0 4 1 0 0 5 0 0 1 6\n");
  EXPECT_EQ(DetectTrajectoryFormat(path), TrajectoryFormat::kKitti);
  TrajectoryFile file = ReadTrajectory(path);
  EXPECT_FALSE(file.has_timestamps);
  ASSERT_EQ(file.poses.size(), 2u);
  EXPECT_EQ(file.poses[1].t_ns, 1'000'000'000);
  EXPECT_NEAR((file.poses[1].T_world_camera.translation() - Eigen::Vector3d(4, 5, 6)).norm(), 0.0, kExact);
  EXPECT_NEAR((file.poses[1].T_world_camera * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(4, 6, 6)).norm(),
              0.0, kExact);

  file = ReadTrajectory(path, {TrajectoryFormat::kKitti, Write("times.txt", "0.0\n0.1\n")});
  EXPECT_TRUE(file.has_timestamps);
  EXPECT_EQ(file.poses[1].t_ns, 100'000'000);
  EXPECT_THROW(ReadTrajectory(path, {TrajectoryFormat::kKitti, Write("short.txt", "0.0\n")}), InputError);
}

TEST_F(TrajectoryIoTest, EurocGroundTruthColumnsWFirst) {
  const std::string path =
      Write("data.csv",
            "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
            "q_RS_y [], q_RS_z [], v_x, v_y, v_z, bw_x, bw_y, bw_z, ba_x, ba_y, ba_z\n"
            "1403636579758555392,4.688,-1.786,0.783,0.0,0.0,0.0,1.0,0,0,0,0,0,0,0,0,0\n");
  EXPECT_EQ(DetectTrajectoryFormat(path), TrajectoryFormat::kEuroc);
  const TrajectoryFile file = ReadTrajectory(path);
  ASSERT_EQ(file.poses.size(), 1u);
  EXPECT_EQ(file.poses[0].t_ns, 1403636579758555392);
  // w = 0, z = 1: a half turn about z, which an x-first reading would put about x.
  EXPECT_NEAR(std::abs(file.poses[0].T_world_camera.quaternion().z()), 1.0, kExact);
  EXPECT_NEAR(file.poses[0].T_world_camera.translation().y(), -1.786, kExact);
}

// Regression (issue 16): a TUM file in ROS nanoseconds, or a stamp >= 9.22e9 s,
// aborted `eval traj` in an internal check (exit 134).
TEST_F(TrajectoryIoTest, TumInNanosecondsIsReadExactlyWithANote) {
  const TrajectoryFile file = ReadTrajectory(
      Write("ns.txt", "1403636579763555584 0 0 0 0 0 0 1\n1403636579813555457 1 0 0 0 0 0 1\n"));
  EXPECT_EQ(file.format, TrajectoryFormat::kTum);
  ASSERT_EQ(file.poses.size(), 2u);
  EXPECT_EQ(file.poses[1].t_ns, 1403636579813555457);
  ASSERT_EQ(file.warnings.size(), 1u);
  EXPECT_NE(file.warnings[0].find("integer nanoseconds"), std::string::npos);
  EXPECT_NE(
      ErrorOf("9300000000.5 0 0 0 0 0 0 1\n").find("bad.txt:1: timestamp '9300000000.5' is not a number"),
      std::string::npos);
  EXPECT_NE(ErrorOf("1e300 0 0 0 0 0 0 1\n").find("bad.txt:1: timestamp '1e300'"), std::string::npos);
  EXPECT_NE(ErrorOf("1.0, 0, 0, 0, 1, 0, 0, 0\n9.9e18, 0, 0, 0, 1, 0, 0, 0\n", TrajectoryFormat::kEuroc)
                .find("bad.txt:2: timestamp '9.9e18' is outside int64 nanoseconds"),
            std::string::npos);
  // KITTI times.txt past 2262 in seconds.
  const std::string kitti = Write("kitti.txt", "1 0 0 1 0 1 0 2 0 0 1 3\n");
  EXPECT_THROW(ReadTrajectory(kitti, {TrajectoryFormat::kKitti, Write("t.txt", "1e19\n")}), InputError);
}

TEST_F(TrajectoryIoTest, EurocStampsKeepEveryDigit) {
  // 1403636579758555393 is odd: a double would round it to ...392 or ...400.
  const TrajectoryFile file = ReadTrajectory(Write("data.csv",
                                                   "#timestamp, x, y, z, qw, qx, qy, qz\n"
                                                   "1403636579758555393,0,0,0,1,0,0,0\n"));
  ASSERT_EQ(file.poses.size(), 1u);
  EXPECT_EQ(file.poses[0].t_ns, 1403636579758555393);
}

TEST_F(TrajectoryIoTest, UnsortedStampsAreSortedWithAWarning) {
  const TrajectoryFile file =
      ReadTrajectory(Write("u.txt", "2 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n3 2 0 0 0 0 0 1\n"));
  ASSERT_EQ(file.poses.size(), 3u);
  EXPECT_EQ(file.poses[0].t_ns, 1'000'000'000);
  EXPECT_NEAR(file.poses[0].T_world_camera.translation().x(), 1.0, kExact);
  ASSERT_EQ(file.warnings.size(), 1u);
  EXPECT_NE(file.warnings[0].find("not in increasing order"), std::string::npos);
}

TEST_F(TrajectoryIoTest, BadValuesNameTheLine) {
  const std::string good = "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1\n";
  EXPECT_NE(ErrorOf(good + "3 nan 0 0 0 0 0 1\n").find("bad.txt:3: non-finite value 'nan'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(good + "3 inf 0 0 0 0 0 1\n").find(":3: non-finite"), std::string::npos);
  EXPECT_NE(ErrorOf("# header\n1 0 0 0 0 0 0 0\n").find(":2: zero quaternion"), std::string::npos);
  EXPECT_NE(ErrorOf(good + "3 0 0 0 0 0 1\n", TrajectoryFormat::kTum).find(":3: expected 8 values"),
            std::string::npos);
  EXPECT_NE(ErrorOf(good + "3 0 0 x 0 0 0 1\n").find(":3: 'x' is not a number"), std::string::npos);
  EXPECT_NE(ErrorOf("1 2 3 4 5\n").find("pass --format"), std::string::npos);
  EXPECT_NE(ErrorOf("2 0 0 1 0 1 0 2 0 0 1 3\n").find(":1: the 3x3 block is not a rotation"),
            std::string::npos);
  EXPECT_NE(ErrorOf("# only a comment\n").find("no poses"), std::string::npos);
  EXPECT_THROW(ReadTrajectory((dir_ / "missing.txt").string()), InputError);
}

TEST(TrajectoryFormatTest, NamesRoundTrip) {
  for (const TrajectoryFormat f : {TrajectoryFormat::kAuto, TrajectoryFormat::kTum, TrajectoryFormat::kKitti,
                                   TrajectoryFormat::kEuroc}) {
    EXPECT_EQ(ParseTrajectoryFormat(TrajectoryFormatName(f)), f);
  }
  EXPECT_FALSE(ParseTrajectoryFormat("evo").has_value());
}

}  // namespace
}  // namespace simslam
