// `export maomaps`: MAOMaps' pair layout (CnnDepth/MAOMaps README): a ROS 1
// bag per sequence with /habitat/rgb/image (rgb8), /habitat/depth/image
// (32FC1 metres), /habitat/rgb/camera_info and /true_pose (PoseStamped), and
// the text files its scripts read: gt_points_*.txt + gt_colors_*.txt,
// gt_poses_*.txt ("x y z roll pitch yaw") + gt_poses_*_timestamps.txt,
// start_pose_*.txt ("x y z" then the heading), and the .pcd clouds.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "export_internal.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"

#ifdef SIMSLAM_HAVE_ROSBAG
#include "bag_io.h"
#endif

namespace simslam {
namespace {
namespace fs = std::filesystem;
using export_internal::Num;

// Columns: the body axes (x forward, y left, z up) in the OpenCV camera frame.
Eigen::Matrix3d RCameraBody() {
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return R;
}

Eigen::Matrix3d Rz180() { return Eigen::Vector3d(-1, -1, 1).asDiagonal(); }

}  // namespace

SE3d MaomapsPoseFromCamera(const SE3d& T_world_camera) {
  return SE3d(Rz180() * T_world_camera.rotation() * RCameraBody(), T_world_camera.translation());
}

SE3d CameraPoseFromMaomaps(const SE3d& T_world_maomaps) {
  return SE3d(Rz180().transpose() * T_world_maomaps.rotation() * RCameraBody().transpose(),
              T_world_maomaps.translation());
}

Eigen::Vector3d EulerSxyz(const Eigen::Matrix3d& R) {
  const double cy = std::hypot(R(0, 0), R(1, 0));
  if (cy > 1e-12)
    return {std::atan2(R(2, 1), R(2, 2)), std::atan2(-R(2, 0), cy), std::atan2(R(1, 0), R(0, 0))};
  return {std::atan2(-R(1, 2), R(1, 1)), std::atan2(-R(2, 0), cy),
          0.0};  // gimbal lock, as transformations.py
}

Eigen::Matrix3d RotationFromEulerSxyz(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

namespace export_internal {
namespace {

void WriteCloud(const std::string& ply_path, const fs::path& out, const std::string& suffix,
                ExportSummary* summary) {
  const PlyData cloud = ReadPly(ply_path);
  std::string points, colors;
  std::string pcd =
      "# .PCD v0.7 - Point Cloud Data file format (simslam " + suffix +
      " ground truth)\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
      "WIDTH " +
      std::to_string(cloud.positions.size()) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
      std::to_string(cloud.positions.size()) + "\nDATA ascii\n";
  for (size_t i = 0; i < cloud.positions.size(); ++i) {
    const Eigen::Vector3f& p = cloud.positions[i];
    const std::string xyz = Num(p.x()) + " " + Num(p.y()) + " " + Num(p.z());
    const std::array<uint8_t, 3> c =
        cloud.colors.empty() ? std::array<uint8_t, 3>{255, 255, 255} : cloud.colors[i];
    points += xyz + "\n";
    colors += std::to_string(c[0]) + " " + std::to_string(c[1]) + " " + std::to_string(c[2]) + "\n";
    const uint32_t rgb = (uint32_t{c[0]} << 16) | (uint32_t{c[1]} << 8) | c[2];
    pcd += xyz + " " + std::to_string(rgb) + "\n";
  }
  for (const auto& [name, text] :
       {std::pair<std::string, const std::string&>{"gt_points_" + suffix + ".txt", points},
        {"gt_colors_" + suffix + ".txt", colors},
        {"gt_points_" + suffix + ".pcd", pcd}}) {
    WriteFileAtomic((out / name).string(), text);
    summary->files.push_back(name);
  }
}

#ifdef SIMSLAM_HAVE_ROSBAG
void WriteBag(const DatasetSequence& seq, const fs::path& path) {
  const CameraModel& c = seq.calibration.camera;
  bag::CameraInfo info;
  info.frame_id = "camera_link";
  info.width = static_cast<uint32_t>(c.width);
  info.height = static_cast<uint32_t>(c.height);
  info.distortion_model = c.distortion == DistortionModel::kEquidistant ? "equidistant" : "plumb_bob";
  info.D = c.coeffs;
  info.D.resize(c.distortion == DistortionModel::kEquidistant ? 4 : 5, 0.0);
  info.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0};
  try {
    bag::Writer writer(path.string());
    for (const DatasetFrame& frame : seq.frames) {
      const ImageRgb8 rgb = ReadImageRgb8(frame.rgb_path);
      bag::Image rgb_msg;
      rgb_msg.stamp_ns = frame.t_ns;
      rgb_msg.frame_id = "camera_link";
      rgb_msg.width = static_cast<uint32_t>(rgb.width);
      rgb_msg.height = static_cast<uint32_t>(rgb.height);
      rgb_msg.encoding = "rgb8";
      rgb_msg.step = rgb_msg.width * 3;
      rgb_msg.data = rgb.data;
      writer.Write("/habitat/rgb/image", rgb_msg);
      const ImageF32 depth = DecodeDepth(ReadImageU16(frame.depth_path), seq.calibration.depth_scale);
      bag::Image depth_msg;
      depth_msg.stamp_ns = frame.t_depth_ns;
      depth_msg.frame_id = "camera_link";
      depth_msg.width = static_cast<uint32_t>(depth.width);
      depth_msg.height = static_cast<uint32_t>(depth.height);
      depth_msg.encoding = "32FC1";  // metres, 0 = no measurement (little-endian floats)
      depth_msg.step = depth_msg.width * 4;
      depth_msg.data.resize(depth.data.size() * sizeof(float));
      std::memcpy(depth_msg.data.data(), depth.data.data(), depth_msg.data.size());
      writer.Write("/habitat/depth/image", depth_msg);
      info.stamp_ns = frame.t_ns;
      writer.Write("/habitat/rgb/camera_info", info);
      const SE3d T = MaomapsPoseFromCamera(frame.T_world_camera);
      const Eigen::Quaterniond& q = T.quaternion();
      bag::Pose pose;
      pose.stamp_ns = frame.t_ns;
      pose.frame_id = "map";
      pose.x = T.translation().x();
      pose.y = T.translation().y();
      pose.z = T.translation().z();
      pose.qx = q.x();
      pose.qy = q.y();
      pose.qz = q.z();
      pose.qw = q.w();
      writer.Write("/true_pose", pose);
    }
    writer.Close();
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const InputError*>(&e)) throw;
    throw InputError(path.string() + ": writing the bag failed: " + e.what());
  }
}
#endif

}  // namespace

void ExportMaomaps(const Dataset& dataset, const fs::path& out, ExportSummary* summary) {
  // A single sequence is exported as the first of a pair (MAOMaps' names).
  const bool pair = dataset.is_pair;
  for (const DatasetSequence& seq : dataset.sequences) {
    const std::string suffix = pair ? seq.name : "first";
#ifdef SIMSLAM_HAVE_ROSBAG
    WriteBag(seq, out / (suffix + ".bag"));
    summary->files.push_back(suffix + ".bag");
#endif
    std::string poses, stamps;
    for (const DatasetFrame& frame : seq.frames) {
      const SE3d T = MaomapsPoseFromCamera(frame.T_world_camera);
      const Eigen::Vector3d rpy = EulerSxyz(T.rotation());
      const Eigen::Vector3d& p = T.translation();
      poses += Num(p.x()) + " " + Num(p.y()) + " " + Num(p.z()) + " " + Num(rpy.x()) + " " + Num(rpy.y()) +
               " " + Num(rpy.z()) + "\n";
      char t[48];
      std::snprintf(t, sizeof t, "%.9f\n", static_cast<double>(frame.t_ns) * 1e-9);
      stamps += t;
    }
    WriteFileAtomic((out / ("gt_poses_" + suffix + ".txt")).string(), poses);
    WriteFileAtomic((out / ("gt_poses_" + suffix + "_timestamps.txt")).string(), stamps);
    const SE3d T0 = MaomapsPoseFromCamera(seq.frames.front().T_world_camera);
    WriteFileAtomic((out / ("start_pose_" + suffix + ".txt")).string(),
                    Num(T0.translation().x()) + " " + Num(T0.translation().y()) + " " +
                        Num(T0.translation().z()) + "\n" + Num(EulerSxyz(T0.rotation()).z()) + "\n");
    for (const char* name : {"gt_poses_", "start_pose_"}) summary->files.push_back(name + suffix + ".txt");
    WriteCloud(seq.gt_cloud_path, out, suffix, summary);
  }
  if (pair) WriteCloud(dataset.merged_cloud_path, out, "merged", summary);
}

}  // namespace export_internal
}  // namespace simslam
