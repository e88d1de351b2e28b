// `simslam export FORMAT DATASET --out DIR`: a simslam sequence or pair in
// the layout another system reads: MAOMaps (ROS 1 bags + its text files),
// ORB-SLAM2/3 and RTAB-Map (settings files, associations, README with the
// command lines), EuRoC/ASL, KITTI odometry. docs/datasets.md has each layout.
#pragma once

#include <string>
#include <vector>

#include "simslam/dataset/dataset_reader.h"

namespace simslam {

// The formats, in the order `--help` lists them.
const std::vector<std::string>& ExportFormats();
// Whether this build can write `format` (maomaps needs librosbag-dev).
bool ExportFormatAvailable(const std::string& format);

struct ExportOptions {
  std::string format;  // one of ExportFormats()
  std::string out;     // created; must be empty or absent unless `force`
  // Which depth the export carries: the exact depth (what ground-truth
  // evaluations want) or the depth sensor model's, when the dataset has it.
  DepthSource depth = DepthSource::kGroundTruth;
  bool force = false;  // write into a non-empty folder
  bool IsValid(std::string* why) const;
};

struct ExportSummary {
  std::string out;
  int sequences = 0;
  int frames = 0;                  // over all sequences
  std::vector<std::string> files;  // top-level outputs, relative to out
};

// InputError (one line) for an unknown or unavailable format, an incomplete
// dataset, or a non-empty --out; the output is written to a temporary
// folder beside --out and renamed at the end, so a failed export leaves
// nothing that looks complete.
ExportSummary ExportDataset(const std::string& dataset_dir, const ExportOptions& options);

// ---- helpers shared by the exports and their tests ----

// The MAOMaps /true_pose and gt_poses frame: a ROS body frame (x forward,
// y left, z up) at the camera centre, turned by pi about the world z axis,
// because MAOMaps' scripts add pi to every stored heading (Habitat's agent
// faces -z). T_world_maomaps = Rz(pi) * T_world_camera * R_camera_body.
SE3d MaomapsPoseFromCamera(const SE3d& T_world_camera);
SE3d CameraPoseFromMaomaps(const SE3d& T_world_maomaps);
// Static-axes x-y-z Euler angles (roll, pitch, yaw) of R = Rz(yaw) Ry(pitch)
// Rx(roll), as transformations.euler_from_matrix(R, 'sxyz') that MAOMaps uses.
Eigen::Vector3d EulerSxyz(const Eigen::Matrix3d& R);
Eigen::Matrix3d RotationFromEulerSxyz(const Eigen::Vector3d& roll_pitch_yaw);

}  // namespace simslam
