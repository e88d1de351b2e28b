// Every export read back the way its consumer reads it: the MAOMaps bag with
// rosbag's C++ API and its text files as MAOMaps' scripts parse them (numpy
// loadtxt-style whitespace columns), KITTI and EuRoC with small independent
// parsers, the ORB-SLAM and RTAB-Map settings with cv::FileStorage (their
// own reader). Poses must come back to 1e-9, depth to the encoding's
// resolution, stamps exactly.
#include "simslam/dataset/export.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <opencv2/core/persistence.hpp>
#include <sstream>

#include "simslam/core/image.h"
#include "test_support.h"
#include "tiny_dataset.h"

#ifdef SIMSLAM_HAVE_ROSBAG
#include "bag_io.h"
#endif

namespace simslam {
namespace {
namespace fs = std::filesystem;

constexpr double kPoseTolerance = 1e-9;  // the target for every export
// 32FC1 depth holds the decoded 16-bit value as a float: exact up to float rounding.
constexpr double kFloatDepthTolerance = 1e-6;

class ExportTest : public test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    seqs_ = test::WriteTinyPair(dir_ / "pair");
  }
  ExportSummary Export(const std::string& format, const std::string& dataset = "pair") {
    ExportOptions options;
    options.format = format;
    options.out = Path(format);
    return ExportDataset(Path(dataset), options);
  }
  std::vector<test::TinySequence> seqs_;
};

std::vector<std::vector<double>> NumberRows(const fs::path& path, char separator = ' ') {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (separator != ' ') std::replace(line.begin(), line.end(), separator, ' ');
    std::istringstream fields(line);
    std::vector<double> row;
    for (double v; fields >> v;) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

void ExpectPoseNear(const SE3d& a, const SE3d& b) {
  EXPECT_LT((a.translation() - b.translation()).norm(), kPoseTolerance);
  EXPECT_LT((a.rotation() - b.rotation()).norm(), kPoseTolerance);
}

TEST_F(ExportTest, KittiPosesAndTimesRoundTrip) {
  Export("kitti");
  for (int s = 0; s < 2; ++s) {
    const std::string id = s == 0 ? "00" : "01";
    const auto poses = NumberRows(dir_ / "kitti/poses" / (id + ".txt"));
    const auto times = NumberRows(dir_ / "kitti/sequences" / id / "times.txt");
    const auto world = NumberRows(dir_ / "kitti/sequences" / id / "simslam_world.txt");
    const auto& truth = seqs_[s].poses;
    ASSERT_EQ(poses.size(), truth.size());
    ASSERT_EQ(times.size(), truth.size());
    auto matrix = [](const std::vector<double>& row) {
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
      for (int k = 0; k < 12; ++k) T(k / 4, k % 4) = row[k];
      return T;
    };
    const Eigen::Matrix4d T_world_first = matrix(world[0]);
    EXPECT_TRUE(matrix(poses[0]).isIdentity(1e-12));  // KITTI starts at identity
    for (size_t i = 0; i < truth.size(); ++i) {
      ASSERT_EQ(poses[i].size(), 12u);
      const Eigen::Matrix4d T = T_world_first * matrix(poses[i]);
      EXPECT_LT((T - truth[i].T_world_camera.Matrix()).norm(), kPoseTolerance);
      EXPECT_NEAR(times[i][0], NsToSeconds(truth[i].t_ns - truth[0].t_ns), 1e-9);
    }
    EXPECT_TRUE(fs::is_regular_file(dir_ / "kitti/sequences" / id / "image_2/000000.png"));
    const auto calib = NumberRows(dir_ / "kitti/sequences" / id / "calib.txt");
    EXPECT_EQ(calib.size(), 5u);  // P0..P3, Tr (the names are not numbers: the rows still parse)
  }
}

TEST_F(ExportTest, EurocGroundTruthStampsAndDepthRoundTrip) {
  Export("euroc");
  for (int s = 0; s < 2; ++s) {
    const fs::path mav = dir_ / "euroc" / (s == 0 ? "first" : "second") / "mav0";
    const auto gt = NumberRows(mav / "state_groundtruth_estimate0/data.csv", ',');
    const auto cam = NumberRows(mav / "cam0/data.csv", ',');
    const auto& truth = seqs_[s].poses;
    ASSERT_EQ(gt.size(), truth.size());
    ASSERT_EQ(cam.size(), truth.size());
    for (size_t i = 0; i < truth.size(); ++i) {
      ASSERT_EQ(gt[i].size(), 17u);
      EXPECT_EQ(static_cast<int64_t>(gt[i][0]), truth[i].t_ns);  // ns as integers, exact in a double here
      const SE3d T(Eigen::Quaterniond(gt[i][4], gt[i][5], gt[i][6], gt[i][7]),
                   Eigen::Vector3d(gt[i][1], gt[i][2], gt[i][3]));
      ExpectPoseNear(T, truth[i].T_world_camera);
      const std::string name = std::to_string(truth[i].t_ns) + ".png";
      const ImageF32 depth = DecodeDepth(ReadImageU16((mav / "depth0/data" / name).string()));
      EXPECT_EQ(depth.data, seqs_[s].depth[i].data);  // the PNG itself: lossless
      EXPECT_TRUE(fs::is_regular_file(mav / "cam0/data" / name));
    }
    cv::FileStorage sensor((mav / "cam0/sensor.yaml").string(),
                           cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
    ASSERT_TRUE(sensor.isOpened());
    std::vector<double> intrinsics;
    sensor["intrinsics"] >> intrinsics;
    EXPECT_EQ(intrinsics, (std::vector<double>{4.000000000000001, 4.5, 3.5, 2.5}));
    EXPECT_NEAR(static_cast<double>(sensor["rate_hz"]), 10.0, 1e-9);
  }
}

TEST_F(ExportTest, OrbSlamSettingsReadByFileStorageAndAssociationsByTheTumRules) {
  Export("orbslam");
  const fs::path dir = dir_ / "orbslam/first";
  cv::FileStorage settings((dir / "orbslam_rgbd.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(settings.isOpened());
  EXPECT_EQ(static_cast<double>(settings["Camera.fx"]), 4.000000000000001);
  EXPECT_EQ(static_cast<double>(settings["Camera.cy"]), 2.5);
  EXPECT_EQ(static_cast<double>(settings["Camera.k1"]), 0.01);
  EXPECT_EQ(static_cast<double>(settings["DepthMapFactor"]), kTumDepthScale);
  EXPECT_EQ(static_cast<double>(settings["ThDepth"]), 40.0);
  EXPECT_EQ(static_cast<int>(settings["ORBextractor.nFeatures"]), 1000);
  EXPECT_EQ(static_cast<int>(settings["Camera.RGB"]), 1);
  EXPECT_NEAR(static_cast<double>(settings["Camera.fps"]), 10.0, 1e-9);
  // rgbd_tum's LoadImages: "t_rgb rgb t_depth depth" per line, paths relative to the sequence.
  std::ifstream in(dir / "associations.txt");
  std::string line;
  int frames = 0;
  while (std::getline(in, line)) {
    if (line[0] == '#') continue;
    std::istringstream fields(line);
    double t_rgb, t_depth;
    std::string rgb, depth;
    ASSERT_TRUE(fields >> t_rgb >> rgb >> t_depth >> depth);
    EXPECT_TRUE(fs::is_regular_file(dir_ / "pair/first" / rgb)) << rgb;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "pair/first" / depth)) << depth;
    EXPECT_NEAR(t_rgb, NsToSeconds(seqs_[0].poses[frames].t_ns), 1e-9);
    ++frames;
  }
  EXPECT_EQ(frames, 4);
  std::ifstream readme(dir_ / "orbslam/README.md");
  std::stringstream text;
  text << readme.rdbuf();
  EXPECT_NE(text.str().find("rgbd_tum Vocabulary/ORBvoc.txt"), std::string::npos);
}

TEST_F(ExportTest, RtabmapCalibrationReadByFileStorage) {
  Export("rtabmap");
  const fs::path dir = dir_ / "rtabmap/second";
  cv::FileStorage calib((dir / "calibration.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(calib.isOpened());
  EXPECT_EQ(static_cast<int>(calib["image_width"]), 8);
  std::vector<double> K;
  calib["camera_matrix"]["data"] >> K;
  EXPECT_EQ(K, (std::vector<double>{4.000000000000001, 0, 3.5, 0, 4.5, 2.5, 0, 0, 1}));
  EXPECT_EQ(static_cast<std::string>(calib["distortion_model"]), "plumb_bob");
  // rgb_sync/ and depth_sync/ pair each frame under one name.
  const std::string name = FormatStamp(seqs_[1].poses[2].t_ns) + ".png";
  EXPECT_TRUE(fs::is_regular_file(dir / "rgb_sync" / name));
  EXPECT_EQ(DecodeDepth(ReadImageU16((dir / "depth_sync" / name).string())).data, seqs_[1].depth[2].data);
  const std::vector<StampedPose> gt = ReadTumTrajectory((dir / "groundtruth.txt").string());
  ASSERT_EQ(gt.size(), 3u);
  ExpectPoseNear(gt[1].T_world_camera, seqs_[1].poses[1].T_world_camera);
}

TEST_F(ExportTest, MaomapsPoseConventionMatchesItsScripts) {
  // MAOMaps' gt_map_creator turns a body-frame point (x forward) by the
  // stored heading + pi; the exported heading must make that land on the
  // camera's forward axis.
  for (const auto& pose : seqs_[0].poses) {
    const SE3d T = MaomapsPoseFromCamera(pose.T_world_camera);
    const Eigen::Vector3d rpy = EulerSxyz(T.rotation());
    ExpectPoseNear(CameraPoseFromMaomaps(T), pose.T_world_camera);
    EXPECT_LT((RotationFromEulerSxyz(rpy) - T.rotation()).norm(), kPoseTolerance);
    const Eigen::Vector3d forward_world = pose.T_world_camera.rotation().col(2);
    const double heading = rpy.z() + M_PI;
    EXPECT_NEAR(std::cos(heading), forward_world.x() / forward_world.head<2>().norm(), 1e-9);
    EXPECT_NEAR(std::sin(heading), forward_world.y() / forward_world.head<2>().norm(), 1e-9);
  }
}

TEST_F(ExportTest, MaomapsTextFilesInItsLayout) {
  if (!ExportFormatAvailable("maomaps")) GTEST_SKIP() << "built without librosbag-dev";
  Export("maomaps");
  const fs::path out = dir_ / "maomaps";
  for (int s = 0; s < 2; ++s) {
    const std::string name = s == 0 ? "first" : "second";
    const auto poses = NumberRows(out / ("gt_poses_" + name + ".txt"));
    const auto stamps = NumberRows(out / ("gt_poses_" + name + "_timestamps.txt"));
    const auto start = NumberRows(out / ("start_pose_" + name + ".txt"));
    ASSERT_EQ(poses.size(), seqs_[s].poses.size());
    ASSERT_EQ(stamps.size(), poses.size());
    for (size_t i = 0; i < poses.size(); ++i) {
      ASSERT_EQ(poses[i].size(), 6u);  // x y z roll pitch yaw
      const SE3d T(RotationFromEulerSxyz({poses[i][3], poses[i][4], poses[i][5]}),
                   Eigen::Vector3d(poses[i][0], poses[i][1], poses[i][2]));
      ExpectPoseNear(CameraPoseFromMaomaps(T), seqs_[s].poses[i].T_world_camera);
      EXPECT_NEAR(stamps[i][0], NsToSeconds(seqs_[s].poses[i].t_ns), 1e-9);
    }
    ASSERT_EQ(start.size(), 2u);  // "x y z", then the heading
    EXPECT_EQ(start[0], (std::vector<double>{poses[0][0], poses[0][1], poses[0][2]}));
    EXPECT_EQ(start[1][0], poses[0][5]);
    const auto points = NumberRows(out / ("gt_points_" + name + ".txt"));
    const auto colors = NumberRows(out / ("gt_colors_" + name + ".txt"));
    ASSERT_EQ(points.size(), 5u);
    ASSERT_EQ(colors.size(), 5u);
    EXPECT_EQ(colors[2], (std::vector<double>{20, 198, 7}));
  }
  EXPECT_EQ(NumberRows(out / "gt_points_merged.txt").size(), 8u);
}

#ifdef SIMSLAM_HAVE_ROSBAG
TEST_F(ExportTest, MaomapsBagReadBackWithRosbag) {
  Export("maomaps");
  for (int s = 0; s < 2; ++s) {
    const std::string name = s == 0 ? "first" : "second";
    const bag::Contents bag = bag::Read((dir_ / "maomaps" / (name + ".bag")).string());
    const size_t n = seqs_[s].poses.size();
    ASSERT_EQ(bag.topics.size(), 4u);
    EXPECT_EQ(bag.topics[0].topic, "/habitat/depth/image");
    EXPECT_EQ(bag.topics[0].type, "sensor_msgs/Image");
    EXPECT_EQ(bag.topics[1].topic, "/habitat/rgb/camera_info");
    EXPECT_EQ(bag.topics[1].type, "sensor_msgs/CameraInfo");
    EXPECT_EQ(bag.topics[2].topic, "/habitat/rgb/image");
    EXPECT_EQ(bag.topics[3].topic, "/true_pose");
    EXPECT_EQ(bag.topics[3].type, "geometry_msgs/PoseStamped");
    for (const auto& topic : bag.topics) EXPECT_EQ(topic.messages, n) << topic.topic;
    ASSERT_EQ(bag.poses.size(), n);
    for (size_t i = 0; i < n; ++i) {
      const bag::Pose& p = bag.poses[i];
      EXPECT_EQ(p.stamp_ns, seqs_[s].poses[i].t_ns);
      EXPECT_EQ(p.frame_id, "map");
      ExpectPoseNear(CameraPoseFromMaomaps(SE3d(Eigen::Quaterniond(p.qw, p.qx, p.qy, p.qz), {p.x, p.y, p.z})),
                     seqs_[s].poses[i].T_world_camera);
      EXPECT_EQ(bag.camera_infos[i].K[0], 4.000000000000001);
      EXPECT_EQ(bag.camera_infos[i].distortion_model, "plumb_bob");
    }
    for (const auto& topic : bag.images) {
      ASSERT_EQ(topic.images.size(), n);
      for (size_t i = 0; i < n; ++i) {
        const bag::Image& image = topic.images[i];
        EXPECT_EQ(image.stamp_ns, seqs_[s].poses[i].t_ns);
        EXPECT_EQ(image.width, 8u);
        EXPECT_EQ(image.height, 6u);
        if (topic.topic == "/habitat/depth/image") {
          EXPECT_EQ(image.encoding, "32FC1");
          ASSERT_EQ(image.data.size(), 8u * 6u * 4u);
          std::vector<float> metres(48);
          std::memcpy(metres.data(), image.data.data(), image.data.size());
          for (size_t k = 0; k < metres.size(); ++k)
            EXPECT_NEAR(metres[k], seqs_[s].depth[i].data[k], kFloatDepthTolerance);
          EXPECT_EQ(metres[0], 0.0f);  // no measurement stays 0
        } else {
          EXPECT_EQ(image.encoding, "rgb8");
          EXPECT_EQ(image.step, 24u);
        }
      }
    }
    // rosbag refuses time 0: the first sequence's t = 0 frame is recorded at 1 ns, its header keeps 0.
    if (s == 0) {
      EXPECT_EQ(bag.record_times_ns.front(), 1);
    }
  }
}
#endif

TEST_F(ExportTest, SensorDepthWhenAsked) {
  ExportOptions options;
  options.format = "euroc";
  options.out = Path("sensor");
  options.depth = DepthSource::kSensor;
  ExportDataset(Path("pair"), options);
  const std::string name = std::to_string(seqs_[1].poses[1].t_ns) + ".png";
  const ImageF32 depth = DecodeDepth(ReadImageU16((dir_ / "sensor/second/mav0/depth0/data" / name).string()));
  EXPECT_EQ(depth.data, seqs_[1].sensor_depth[1].data);
  EXPECT_NE(depth.data, seqs_[1].depth[1].data);
  // A dataset without the sensor model: one line.
  test::WriteTinySequence(dir_ / "plain", 2, 0.0, 0.0, /*with_sensor=*/false);
  options.out = Path("plain_out");
  EXPECT_NE(test::InputErrorMessage([&] {
              ExportDataset(Path("plain"), options);
            }).find("no sensor-model depth (depth_sensor/) in this dataset"),
            std::string::npos);
}

TEST_F(ExportTest, SingleSequenceExportsAtTheTop) {
  ExportOptions options;
  options.format = "kitti";
  options.out = Path("single");
  const ExportSummary summary = ExportDataset(Path("pair/first"), options);
  EXPECT_EQ(summary.sequences, 1);
  EXPECT_EQ(summary.frames, 4);
  EXPECT_EQ(NumberRows(dir_ / "single/poses/00.txt").size(), 4u);
}

TEST_F(ExportTest, BadInputIsOneLine) {
  ExportOptions options;
  options.format = "colmap";
  options.out = Path("x");
  EXPECT_NE(test::InputErrorMessage([&] {
              ExportDataset(Path("pair"), options);
            }).find("unknown export format 'colmap' (one of maomaps, orbslam, rtabmap, euroc, kitti)"),
            std::string::npos);
  fs::remove(dir_ / "pair/second/groundtruth.txt");
  options.format = "euroc";
  const std::string message = test::InputErrorMessage([&] { ExportDataset(Path("pair"), options); });
  EXPECT_NE(message.find("incomplete dataset: second/groundtruth.txt: missing"), std::string::npos)
      << message;
  EXPECT_FALSE(fs::exists(dir_ / "x"));  // nothing half-written
  // A non-empty --out is refused before anything is read.
  fs::create_directories(dir_ / "full");
  Write("full/keep.txt", "x");
  options.out = Path("full");
  EXPECT_NE(test::InputErrorMessage([&] {
              ExportDataset(Path("pair/first"), options);
            }).find("exists and is not empty"),
            std::string::npos);
}

}  // namespace
}  // namespace simslam
