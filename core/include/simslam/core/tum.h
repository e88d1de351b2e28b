// TUM RGB-D trajectory files: "timestamp tx ty tz qx qy qz qw" per line.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "simslam/core/pose.h"

namespace simslam {

struct StampedPose {
  int64_t t_ns = 0;     // timestamp in nanoseconds
  SE3d T_world_camera;  // or T_world_body: the file says which frame
};

// Seconds (double, as in files) <-> nanoseconds (int64, in memory).
// SecondsToNs is for in-code values only (it checks |seconds| < kMaxStampSeconds);
// stamps from files go through StampReader.
int64_t SecondsToNs(double seconds);
double NsToSeconds(int64_t t_ns);

// The largest stamp in seconds whose nanoseconds fit in int64 (year 2262).
inline constexpr double kMaxStampSeconds = 9'223'372'036.0;

// The unit of a file's timestamps.
enum class StampUnit {
  kSeconds,      // decimal seconds, as TUM RGB-D writes them ("1305031102.175304")
  kNanoseconds,  // integer nanoseconds, as ROS and EuRoC write them ("1403636579763555584")
};

// Reads the timestamps of one file, in file order. The first stamp decides
// the unit: a plain integer too large to be seconds (> kMaxStampSeconds)
// means the file is in nanoseconds; anything else is seconds, parsed from the
// digits (a double has only ~0.24 us resolution at 1.3e9 s). Every later
// stamp must be in the same unit. Bad stamps throw InputError naming
// `where`, the text, and what is allowed; never an internal check.
class StampReader {
 public:
  // `where` prefixes messages ("path:line: ").
  int64_t Read(std::string_view text, const std::string& where);
  // The unit seen so far (kSeconds before the first stamp).
  StampUnit unit() const { return unit_.value_or(StampUnit::kSeconds); }

 private:
  std::optional<StampUnit> unit_;
};

// A stamp as TUM files write it: the exact nanoseconds as decimal seconds,
// 6 decimals, or 9 when microseconds would lose part of it. Every writer of
// stamps (trajectories, rgb.txt, depth.txt, associations) uses this, so one
// stamp is written the same way in each file.
std::string FormatStamp(int64_t t_ns);

// Reads '#' comments and blank lines, space or comma separated values. Bad
// lines throw InputError "file:line: what is wrong". Quaternions normalised.
// Stamps as StampReader reads them; `unit`, when given, gets the file's unit.
std::vector<StampedPose> ReadTumTrajectory(const std::string& path, StampUnit* unit = nullptr);
// Writes with a header comment, 6 decimals for time, 9 for values; atomic.
void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses,
                        const std::string& header_comment = "");

}  // namespace simslam
