// Point-cloud readers for map evaluation: PLY, PCD (ASCII and binary) and
// XYZ text, chosen by file extension.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace simslam {

// Positions from .ply (core ReadPly), .pcd or .xyz/.txt/.pts/.csv (three or
// more numeric columns: x y z first). Throws InputError "file: problem" for
// unknown extensions, malformed content and empty clouds. PCD points with a
// NaN coordinate (PCL's "no point" in organised clouds) are skipped,
// and so are non-finite PLY vertices.
std::vector<Eigen::Vector3f> ReadPointCloud(const std::string& path);

// The readers behind ReadPointCloud, for files with other extensions.
std::vector<Eigen::Vector3f> ReadPcd(const std::string& path);
std::vector<Eigen::Vector3f> ReadXyz(const std::string& path);

}  // namespace simslam
