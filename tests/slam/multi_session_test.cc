// Multi-session pieces with known answers: a session map survives its file
// (and the file is a fixed point of a read and write) and a cut file is refused; one session against a copy
// of itself whose frame is moved by a known transform merges back to exactly that transform; trajectories
// move with their keyframes.
#include "simslam/slam/multi_session.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/slam/run_slam.h"
#include "slam_fixture.h"
#include "test_support.h"

namespace simslam {
namespace {

constexpr int kFrames = 60;  // 2 s of the hand-held loop: a few dozen keyframes
// The copy's features are the same, so only the solvers' precision is left.
constexpr double kKnownTransformToleranceM = 2e-3;
constexpr double kKnownTransformToleranceRad = 1e-3;
constexpr double kRoundTripPoseTolerance = 1e-12;

class MultiSessionTest : public test::TempDirTest {
 protected:
  // The session map file a SLAM run on the first kFrames of the loop wrote
  // (its recorder streams it from a spool), and the map read from it.
  struct Recorded {
    std::string file_bytes;
    SessionMap map;
  };
  static const Recorded& Run() {
    static const Recorded recorded = [] {
      RunSlamOptions o;
      o.seq_dir = test::GeneratedSequence(test::HandheldLoopConfig(), kFrames);
      o.out_dir =
          (std::filesystem::temp_directory_path() / ("multi_session_" + std::to_string(::getpid()))).string();
      o.progress = false;
      RunSlam(o);
      const std::string path = o.out_dir + "/session_map.bin";
      Recorded r{ReadFileBytes(path), ReadSessionMap(path)};
      // Nothing but the run's outputs is left in its folder (the spool is gone).
      for (const auto& entry : std::filesystem::directory_iterator(o.out_dir))
        EXPECT_NE(entry.path().filename().string().front(), '.') << entry.path();
      std::filesystem::remove_all(o.out_dir);
      return r;
    }();
    return recorded;
  }
  static const SessionMap& Session() { return Run().map; }
};

TEST_F(MultiSessionTest, SessionMapRoundTripsThroughItsFile) {
  const SessionMap& map = Session();
  ASSERT_GE(map.keyframes.size(), 3u);
  WriteSessionMap(Path("a.bin"), map);
  // The recorder's file, written a keyframe at a time from its spool, has
  // the layout of the whole map written from memory (the bytes may differ
  // only in the last bits of the renormalised quaternions).
  EXPECT_EQ(ReadFileBytes(Path("a.bin")).size(), Run().file_bytes.size());
  const SessionMap back = ReadSessionMap(Path("a.bin"));
  ASSERT_EQ(back.keyframes.size(), map.keyframes.size());
  for (size_t i = 0; i < map.keyframes.size(); ++i) {
    const SessionKeyframe &k = map.keyframes[i], &r = back.keyframes[i];
    EXPECT_EQ(r.id, k.id);
    EXPECT_EQ(r.t_ns, k.t_ns);
    EXPECT_EQ(r.depth, k.depth);
    EXPECT_EQ(r.rgb, k.rgb);
    EXPECT_EQ(r.p_camera, k.p_camera);
    EXPECT_EQ(cv::norm(r.descriptors, k.descriptors, cv::NORM_HAMMING), 0.0);
    // Reading renormalises the quaternion: equal to the last bits of a double.
    EXPECT_LT((r.T_session_camera.Inverse() * k.T_session_camera).Log().norm(), kRoundTripPoseTolerance);
  }
  // From then on the file is a fixed point.
  WriteSessionMap(Path("b.bin"), back);
  WriteSessionMap(Path("c.bin"), ReadSessionMap(Path("b.bin")));
  EXPECT_TRUE(ReadFileBytes(Path("b.bin")) == ReadFileBytes(Path("c.bin")));
}

TEST_F(MultiSessionTest, CutSessionMapIsAnInputError) {
  WriteSessionMap(Path("a.bin"), Session());
  const std::string bytes = ReadFileBytes(Path("a.bin"));
  WriteFileAtomic(Path("cut.bin"), bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(ReadSessionMap(Path("cut.bin")), InputError);
  WriteFileAtomic(Path("junk.bin"), "not a session map at all");
  EXPECT_THROW(ReadSessionMap(Path("junk.bin")), InputError);
}

TEST_F(MultiSessionTest, CopyInAKnownFrameMergesToThatTransform) {
  const SessionMap& first = Session();
  // The second session is the same keyframes seen from a frame moved by
  // T_first_second: T_second_camera = T_first_second^-1 T_first_camera.
  Eigen::Matrix<double, 6, 1> xi;
  xi << 1.5, -0.7, 0.1, 0.02, -0.01, 1.2;
  const SE3d T_first_second = SE3d::Exp(xi);
  SessionMap second = first;
  for (SessionKeyframe& k : second.keyframes)
    k.T_session_camera = T_first_second.Inverse() * k.T_session_camera;
  const MergeResult merge = MergeSessions(first, second, MergeOptions{});
  ASSERT_TRUE(merge.merged) << merge.reason;
  EXPECT_GE(merge.consistent.size(), 3u);
  const SE3d error = T_first_second.Inverse() * merge.T_first_second;
  EXPECT_LT(error.translation().norm(), kKnownTransformToleranceM);
  EXPECT_LT(error.quaternion().angularDistance(Eigen::Quaterniond::Identity()), kKnownTransformToleranceRad);

  // The second trajectory (its keyframes' poses) lands on the first's.
  std::vector<StampedPose> trajectory;
  for (const SessionKeyframe& k : second.keyframes) trajectory.push_back({k.t_ns, k.T_session_camera});
  const std::vector<StampedPose> moved = MoveTrajectory(trajectory, second, merge.T_first_keyframe_second);
  ASSERT_EQ(moved.size(), first.keyframes.size());
  for (size_t i = 0; i < moved.size(); ++i)
    EXPECT_LT(
        (moved[i].T_world_camera.translation() - first.keyframes[i].T_session_camera.translation()).norm(),
        kKnownTransformToleranceM);
}

TEST_F(MultiSessionTest, EmptySessionDoesNotMerge) {
  SessionMap empty;
  empty.camera = Session().camera;
  const MergeResult merge = MergeSessions(Session(), empty, MergeOptions{});
  EXPECT_FALSE(merge.merged);
  EXPECT_EQ(merge.reason, "a session has no keyframes");
}

TEST(MergeOptionsTest, RejectsNonsense) {
  MergeOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.ratio = 1.5;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("ratio"), std::string::npos);
  EXPECT_THROW(MergeSessions(SessionMap{}, SessionMap{}, o), InputError);
}

}  // namespace
}  // namespace simslam
