// Trajectory readers for the formats SLAM systems write: TUM, KITTI and EuRoC,
// with format detection from the file's content.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "simslam/core/tum.h"

namespace simslam {

enum class TrajectoryFormat {
  kAuto,   // detect from the content (see DetectTrajectoryFormat)
  kTum,    // "t tx ty tz qx qy qz qw", t in seconds, x-first quaternion
  kKitti,  // 12 values: the 3x4 matrix [R | t] row-major, no timestamps
  kEuroc,  // "t_ns, px, py, pz, qw, qx, qy, qz, ...", w-first quaternion
};

const char* TrajectoryFormatName(TrajectoryFormat format);
// "auto" | "tum" | "kitti" | "euroc"; std::nullopt for anything else.
std::optional<TrajectoryFormat> ParseTrajectoryFormat(const std::string& name);

struct TrajectoryReadOptions {
  // kAuto reads the first data line: a "#timestamp" header or comma-separated
  // integer stamps mean EuRoC, 12 values KITTI, 8 values TUM.
  TrajectoryFormat format = TrajectoryFormat::kAuto;
  // KITTI only: a file with one time in seconds per line (KITTI's times.txt).
  // Empty: poses are stamped with their index in seconds and has_timestamps
  // is false, so they can only be associated by index.
  std::string kitti_times_path;
};

struct TrajectoryFile {
  std::vector<StampedPose> poses;  // sorted by time
  TrajectoryFormat format = TrajectoryFormat::kTum;
  bool has_timestamps = true;
  std::vector<std::string> warnings;  // one line each, e.g. "stamps were not sorted"
};

// Reads a trajectory. Throws InputError "file:line: what is wrong" for wrong
// column counts, unparsable or non-finite values, zero quaternions and KITTI
// matrices that are not rotations; unsorted stamps are sorted with a warning.
TrajectoryFile ReadTrajectory(const std::string& path, const TrajectoryReadOptions& options = {});

// The format of a file's content; InputError when no rule fits.
TrajectoryFormat DetectTrajectoryFormat(const std::string& path);

}  // namespace simslam
