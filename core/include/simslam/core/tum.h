// TUM RGB-D trajectory files: "timestamp tx ty tz qx qy qz qw" per line.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "simslam/core/pose.h"

namespace simslam {

struct StampedPose {
  int64_t t_ns = 0;     // timestamp in nanoseconds
  SE3d T_world_camera;  // or T_world_body: the file says which frame
};

// Seconds (double, as in files) <-> nanoseconds (int64, in memory).
int64_t SecondsToNs(double seconds);
double NsToSeconds(int64_t t_ns);

// Reads '#' comments and blank lines, space or comma separated values. Bad
// lines throw InputError "file:line: what is wrong". Quaternions normalised.
std::vector<StampedPose> ReadTumTrajectory(const std::string& path);
// Writes with a header comment, 6 decimals for time, 9 for values; atomic.
void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses,
                        const std::string& header_comment = "");

}  // namespace simslam
