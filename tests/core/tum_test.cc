// TUM trajectory reading and writing, and exact second <-> nanosecond stamps.
#include "simslam/core/tum.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "test_support.h"

namespace simslam {
namespace {

using test::InputErrorMessage;

using ::testing::HasSubstr;

// "%.9g" keeps 9 significant digits: relative error <= 5e-9.
constexpr double kValueRelativeTolerance = 1e-8;
constexpr double kQuaternionTolerance = 1e-9;

class TumTest : public test::TempDirTest {};

TEST(SecondsToNsTest, KnownAnswers) {
  // The double nearest 1305031102.175304 is ...175303936 ns; the stamp a TUM
  // file means is the decimal, and that is what comes back.
  EXPECT_EQ(SecondsToNs(1305031102.175304), 1305031102175304000);
  EXPECT_EQ(SecondsToNs(0.1), 100000000);
  EXPECT_EQ(SecondsToNs(-1.5), -1500000000);
  EXPECT_EQ(SecondsToNs(0.0), 0);
  EXPECT_EQ(SecondsToNs(4e-10), 0);
  EXPECT_EQ(SecondsToNs(6e-10), 1);
  EXPECT_EQ(NsToSeconds(1500000000), 1.5);
  EXPECT_EQ(NsToSeconds(-250000000), -0.25);
  EXPECT_EQ(NsToSeconds(1305031102175304000), 1305031102.175304);
}

TEST_F(TumTest, FileStampsAreParsedExactly) {
  const std::string path = Write("t.txt",
                                 "1305031102.175304 0 0 0 0 0 0 1\n"
                                 "1.305031102175304e9 0 0 0 0 0 0 1\n"
                                 "1305031102.1753045 0 0 0 0 0 0 1\n"
                                 "1305031102.1753040004 0 0 0 0 0 0 1\n"
                                 "0.0000000005 0 0 0 0 0 0 1\n"
                                 "+17 0 0 0 0 0 0 1\n");
  const std::vector<StampedPose> poses = ReadTumTrajectory(path);
  ASSERT_EQ(poses.size(), 6u);
  EXPECT_EQ(poses[0].t_ns, 1305031102175304000);
  EXPECT_EQ(poses[1].t_ns, 1305031102175304000);
  EXPECT_EQ(poses[2].t_ns, 1305031102175304500);
  EXPECT_EQ(poses[3].t_ns, 1305031102175304000);
  EXPECT_EQ(poses[4].t_ns, 1);  // a tie rounds away from zero
  EXPECT_EQ(poses[5].t_ns, 17000000000);
}

TEST_F(TumTest, RoundTripKeepsStampsExactlyAndValuesToNineDigits) {
  std::vector<StampedPose> poses(3);
  poses[0].t_ns = 1305031102175304000;
  poses[0].T_world_camera =
      SE3d(Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5), Eigen::Vector3d(1.25, -2.5, 1234.56789));
  poses[1].t_ns = 1305031102175304001;  // needs nine decimals
  poses[1].T_world_camera =
      SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
           Eigen::Vector3d(0, 0, 0));
  poses[2].t_ns = -42000;
  const std::string path = (dir_ / "out" / "gt.txt").string();
  WriteTumTrajectory(path, poses, "ground truth\nT_world_camera");

  const std::string text = ReadFileBytes(path);
  EXPECT_EQ(text.substr(0, text.find("1305")),
            "# ground truth\n# T_world_camera\n# timestamp tx ty tz qx qy qz qw\n");
  EXPECT_THAT(text, HasSubstr("\n1305031102.175304 1.25 -2.5 1234.56789 0.5 -0.5 0.5 0.5\n"));
  EXPECT_THAT(text, HasSubstr("\n1305031102.175304001 "));
  EXPECT_THAT(text, HasSubstr("\n-0.000042 "));

  const std::vector<StampedPose> read = ReadTumTrajectory(path);
  ASSERT_EQ(read.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(read[i].t_ns, poses[i].t_ns);
    const Eigen::Vector3d& t = poses[i].T_world_camera.translation();
    EXPECT_LE((read[i].T_world_camera.translation() - t).norm(),
              kValueRelativeTolerance * std::max(1.0, t.norm()));
    EXPECT_LE(
        (read[i].T_world_camera.quaternion().coeffs() - poses[i].T_world_camera.quaternion().coeffs()).norm(),
        kValueRelativeTolerance);
  }
}

TEST_F(TumTest, CommasCommentsAndBlankLines) {
  const std::string path = Write("t.txt",
                                 "# timestamp tx ty tz qx qy qz qw\n"
                                 "\n"
                                 "1.5, 1, 2, 3, 0, 0, 0, 1\r\n"
                                 "   \n"
                                 "2.5\t4 5 6 0 0 0 1  # trailing comment\n"
                                 "3.5,7,8,9,0,0,0,1");
  const std::vector<StampedPose> poses = ReadTumTrajectory(path);
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[0].t_ns, 1500000000);
  EXPECT_EQ(poses[1].t_ns, 2500000000);
  EXPECT_EQ(poses[2].t_ns, 3500000000);
  EXPECT_EQ(poses[1].T_world_camera.translation(), Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(poses[2].T_world_camera.translation(), Eigen::Vector3d(7, 8, 9));
}

TEST_F(TumTest, QuaternionIsNormalised) {
  const std::string path = Write("t.txt", "0 0 0 0 0 0 2 2\n");
  const Eigen::Quaterniond q = ReadTumTrajectory(path)[0].T_world_camera.quaternion();
  EXPECT_NEAR(q.z(), std::sqrt(0.5), kQuaternionTolerance);
  EXPECT_NEAR(q.w(), std::sqrt(0.5), kQuaternionTolerance);
  EXPECT_NEAR(q.x(), 0.0, kQuaternionTolerance);
  EXPECT_NEAR(q.y(), 0.0, kQuaternionTolerance);
}

TEST_F(TumTest, BadLinesNameFileAndLine) {
  const std::string good = "1 0 0 0 0 0 0 1\n";
  std::string path = Write("short.txt", "# header\n" + good + "2 0 0 0 0 0 1\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadTumTrajectory(path); }),
            path + ":3: expected 8 values (timestamp tx ty tz qx qy qz qw), got 7");
  path = Write("long.txt", good + "2 0 0 0 0 0 0 1 9\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadTumTrajectory(path); }), HasSubstr(path + ":2: expected 8 values"));
  path = Write("word.txt", "1 0 abc 0 0 0 0 1\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadTumTrajectory(path); }),
            path + ":1: ty 'abc' is not a finite number");
  path = Write("nan.txt", good + good + "3 0 0 nan 0 0 0 1\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadTumTrajectory(path); }),
            path + ":3: tz 'nan' is not a finite number");
  path = Write("inf.txt", "1 0 0 0 0 0 0 inf\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadTumTrajectory(path); }), HasSubstr(path + ":1: qw 'inf'"));
  path = Write("stamp.txt", "1.2.3 0 0 0 0 0 0 1\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadTumTrajectory(path); }), HasSubstr(path + ":1: timestamp '1.2.3'"));
  path = Write("huge.txt", "1e12 0 0 0 0 0 0 1\n");  // beyond int64 nanoseconds
  EXPECT_THAT(InputErrorMessage([&] { ReadTumTrajectory(path); }), HasSubstr(path + ":1: timestamp '1e12'"));
  path = Write("zero.txt", good + "2 0 0 0 0 0 0 0\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadTumTrajectory(path); }),
            path + ":2: zero quaternion (qx qy qz qw all ~0)");
}

// Regression (issue 16): ROS/EuRoC nanosecond stamps and any stamp >= 9.22e9 s
// aborted `slam` and `eval traj` in an internal check (exit 134).
TEST_F(TumTest, NanosecondIntegerStampsAreReadExactly) {
  const std::string path = Write("ns.txt",
                                 "1403636579763555584 1 2 3 0 0 0 1\n"
                                 "1403636579813555456 1 2 3 0 0 0 1\n");
  StampUnit unit = StampUnit::kSeconds;
  const std::vector<StampedPose> poses = ReadTumTrajectory(path, &unit);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(unit, StampUnit::kNanoseconds);
  EXPECT_EQ(poses[0].t_ns, 1403636579763555584);  // every digit: no double on the way
  EXPECT_EQ(poses[1].t_ns, 1403636579813555456);

  const std::string seconds = Write("s.txt", "1305031102.175304 0 0 0 0 0 0 1\n17 0 0 0 0 0 0 1\n");
  ReadTumTrajectory(seconds, &unit);
  EXPECT_EQ(unit, StampUnit::kSeconds);
}

TEST_F(TumTest, StampsBeyondInt64NanosecondsAreOneLineErrors) {
  // Decimal seconds past 2262 (9223372036 s): not nanoseconds, since not an integer.
  std::string path = Write("far.txt", "9300000000.5 0 0 0 0 0 0 1\n");
  std::string message = InputErrorMessage([&] { ReadTumTrajectory(path); });
  EXPECT_THAT(message, HasSubstr(path + ":1: timestamp '9300000000.5' is not a number of seconds in"));
  EXPECT_THAT(message, HasSubstr("nanosecond stamps (ROS, EuRoC)"));
  EXPECT_EQ(message.find('\n'), std::string::npos);
  // A file in nanoseconds whose later stamp is in seconds, or past int64.
  path = Write("mixed.txt", "1403636579763555584 0 0 0 0 0 0 1\n1403636579.81 0 0 0 0 0 0 1\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadTumTrajectory(path); }),
              HasSubstr(path + ":2: timestamp '1403636579.81' is not an integer number of nanoseconds"));
  path = Write("overflow.txt", "1403636579763555584 0 0 0 0 0 0 1\n99999999999999999999 0 0 0 0 0 0 1\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadTumTrajectory(path); }), HasSubstr(path + ":2: timestamp"));
  // A 50 kB garbage stamp is shown cut, so the message stays one short line.
  path = Write("long.txt", std::string(50000, '7') + "x 0 0 0 0 0 0 1\n");
  message = InputErrorMessage([&] { ReadTumTrajectory(path); });
  EXPECT_LT(message.size(), 400u);
}

TEST(FormatStampTest, SixDecimalsUnlessNanosecondsNeedNine) {
  EXPECT_EQ(FormatStamp(1305031102175304000), "1305031102.175304");
  EXPECT_EQ(FormatStamp(33333333), "0.033333333");
  EXPECT_EQ(FormatStamp(0), "0.000000");
  EXPECT_EQ(FormatStamp(-42000), "-0.000042");
  EXPECT_EQ(FormatStamp(1403636579763555584), "1403636579.763555584");
}

TEST_F(TumTest, MissingFileIsInputError) {
  const std::string path = (dir_ / "none.txt").string();
  EXPECT_THAT(InputErrorMessage([&] { ReadTumTrajectory(path); }), HasSubstr(path + ": cannot read"));
}

}  // namespace
}  // namespace simslam
