// The depth check of a relocalisation (slam/src/dense_odometry.h): known
// answers on planes seen from known poses, the noise-aware tolerance, and a
// subsampled keyframe depth against the full one.
#include <gtest/gtest.h>

#include <cmath>

#include "src/dense_odometry.h"  // slam/src: not a public header

namespace simslam {
namespace {
using slam_internal::DepthAgreement;
using slam_internal::SampleDepth;

constexpr int kWidth = 320, kHeight = 240;
constexpr int kSampledPixels = (kWidth / 4) * (kHeight / 4);  // the frame is sampled every 4th pixel
constexpr double kMinDepth = 0.1, kMaxDepth = 6.0;
// Depth noise of a monocular network, as `slam --depth mono` states it.
constexpr double kMonoSigmaM = 0.05, kMonoSigmaGrowth = 0.03;

CameraModel Camera() {
  CameraModel c;
  c.width = kWidth;
  c.height = kHeight;
  c.fx = c.fy = 250.0;
  c.cx = 159.5;
  c.cy = 119.5;
  return c;
}

// A fronto-parallel wall at depth z_top in rows [0, split) and z_bottom below.
ImageF32 Wall(float z_top, float z_bottom = -1.0f, int split = kHeight) {
  ImageF32 depth(kWidth, kHeight, 1, z_top);
  for (int v = split; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) depth.data[static_cast<size_t>(v) * kWidth + u] = z_bottom;
  }
  return depth;
}

// The agreement of a full-resolution frame with a keyframe sampled every
// `stride`-th pixel (frame_stride > 1: the frame sampled too, as a loop
// closure's keyframe is).
double Agreement(const ImageF32& frame, const ImageF32& keyframe, const SE3d& T_keyframe_camera,
                 int stride = 4, double sigma_m = 0.0, double sigma_growth = 0.0, int* compared = nullptr,
                 int frame_stride = 1) {
  const slam_internal::DenseAlignment a =
      DepthAgreement(Camera(), SampleDepth(frame, frame_stride), frame_stride, SampleDepth(keyframe, stride),
                     stride, T_keyframe_camera, kMinDepth, kMaxDepth, sigma_m, sigma_growth);
  if (compared) *compared = a.compared;
  return a.agreement;
}

TEST(DepthAgreementTest, TheSameWallFromTheSamePoseAgreesEverywhere) {
  int compared = 0;
  EXPECT_DOUBLE_EQ(Agreement(Wall(2.0f), Wall(2.0f), SE3d(), 4, 0.0, 0.0, &compared), 1.0);
  EXPECT_EQ(compared, kSampledPixels);
}

TEST(DepthAgreementTest, ACameraThatMovedTowardsTheWallAgreesUnderItsPose) {
  // 0.3 m closer: the frame sees the wall at 1.7 m; in the keyframe it is at 2 m.
  const SE3d T_keyframe_camera(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.3));
  EXPECT_DOUBLE_EQ(Agreement(Wall(1.7f), Wall(2.0f), T_keyframe_camera), 1.0);
  // Under the wrong pose (it stayed) the same depth is 30 cm off everywhere.
  EXPECT_DOUBLE_EQ(Agreement(Wall(1.7f), Wall(2.0f), SE3d()), 0.0);
}

TEST(DepthAgreementTest, AnotherShapeDisagreesWhereItDiffers) {
  // The upper half is 50 cm deeper than the keyframe's wall: half the samples agree.
  EXPECT_DOUBLE_EQ(Agreement(Wall(2.5f, 2.0f, kHeight / 2), Wall(2.0f), SE3d()), 0.5);
  // Within 3 % + 1 cm agrees (2 m + 6 cm), beyond does not (2 m + 8 cm).
  EXPECT_DOUBLE_EQ(Agreement(Wall(2.06f), Wall(2.0f), SE3d()), 1.0);
  EXPECT_DOUBLE_EQ(Agreement(Wall(2.08f), Wall(2.0f), SE3d()), 0.0);
}

TEST(DepthAgreementTest, ANetworksDepthIsJudgedByItsOwnNoise) {
  // 20 cm off at 2 m: a sensor's tolerance (7 cm) refuses it; a network's
  // 3 sigma (3 x (0.05 + 0.03 x 1.6^2) = 0.38 m) takes it.
  EXPECT_DOUBLE_EQ(Agreement(Wall(2.2f), Wall(2.0f), SE3d()), 0.0);
  EXPECT_DOUBLE_EQ(Agreement(Wall(2.2f), Wall(2.0f), SE3d(), 4, kMonoSigmaM, kMonoSigmaGrowth), 1.0);
  EXPECT_DOUBLE_EQ(Agreement(Wall(2.5f), Wall(2.0f), SE3d(), 4, kMonoSigmaM, kMonoSigmaGrowth), 0.0);
}

TEST(DepthAgreementTest, ASubsampledKeyframeDepthGivesTheFullOnesAnswer) {
  const ImageF32 frame = Wall(2.5f, 2.0f, 100), keyframe = Wall(2.0f);
  const SE3d T_keyframe_camera(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, -0.02, 0.0));
  int compared_full = 0, compared_sampled = 0;
  const double full = Agreement(frame, keyframe, T_keyframe_camera, 1, 0.0, 0.0, &compared_full);
  const double sampled = Agreement(frame, keyframe, T_keyframe_camera, 4, 0.0, 0.0, &compared_sampled);
  EXPECT_NEAR(full, (kHeight - 100.0) / kHeight, 0.02);  // the rows below 100 agree
  EXPECT_NEAR(sampled, full, 0.02);
  EXPECT_NEAR(compared_sampled, compared_full, 0.02 * compared_full);
  // Both sampled (a loop closure's two keyframes): the same pixels, the same answer.
  int compared_both = 0;
  const double both = Agreement(frame, keyframe, T_keyframe_camera, 4, 0.0, 0.0, &compared_both, 4);
  EXPECT_DOUBLE_EQ(both, sampled);
  EXPECT_EQ(compared_both, compared_sampled);
}

TEST(DepthAgreementTest, NothingToCompareWithoutDepth) {
  int compared = -1;
  EXPECT_DOUBLE_EQ(Agreement(Wall(0.0f), Wall(2.0f), SE3d(), 4, 0.0, 0.0, &compared), 0.0);
  EXPECT_EQ(compared, 0);
}

}  // namespace
}  // namespace simslam
