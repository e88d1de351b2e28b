// TUM, KITTI and EuRoC trajectory readers (see trajectory_io.h).
#include "simslam/eval/trajectory_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"

namespace simslam {
namespace {

// A KITTI rotation block may be off by float round-off, not by more: larger
// deviations mean the file is not [R | t] and re-orthonormalising would hide it.
constexpr double kRotationTolerance = 1e-3;
// Quaternions shorter than this carry no rotation.
constexpr double kMinQuaternionNorm = 1e-9;

struct DataLine {
  int number = 0;  // 1-based line number in the file
  std::vector<std::string_view> tokens;
};

// Data lines of a file: '#' comments and blank lines skipped, values split
// on spaces, tabs and commas. `text` owns the characters the tokens view.
std::vector<DataLine> SplitLines(const std::string& text, bool* has_commas) {
  std::vector<DataLine> lines;
  *has_commas = false;
  int number = 0;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    ++number;
    const std::string_view line(text.data() + begin, end - begin);
    begin = end + 1;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || line[first] == '#') continue;
    DataLine data{number, {}};
    size_t pos = first;
    while (pos < line.size()) {
      const size_t start = line.find_first_not_of(" \t\r,", pos);
      if (start == std::string_view::npos) break;
      size_t stop = line.find_first_of(" \t\r,", start);
      if (stop == std::string_view::npos) stop = line.size();
      data.tokens.push_back(line.substr(start, stop - start));
      pos = stop;
    }
    if (line.find(',') != std::string_view::npos) *has_commas = true;
    lines.push_back(std::move(data));
  }
  return lines;
}

std::string Where(const std::string& path, int line) { return path + ":" + std::to_string(line) + ": "; }

double ParseValue(std::string_view token, const std::string& path, int line) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size()) {
    throw InputError(Where(path, line) + "'" + std::string(token) + "' is not a number");
  }
  if (!std::isfinite(value)) {
    throw InputError(Where(path, line) + "non-finite value '" + std::string(token) + "'");
  }
  return value;
}

bool IsInteger(std::string_view token) {
  return !token.empty() &&
         std::all_of(token.begin(), token.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// EuRoC stamps are 19-digit integers: read from the digits (a double keeps
// only ~256 ns of them); other spellings ("1.4e18") through a double.
int64_t ParseNanoseconds(std::string_view token, const std::string& path, int line) {
  if (IsInteger(token)) {
    int64_t ns = 0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), ns);
    if (ec == std::errc() && end == token.data() + token.size()) return ns;
  }
  const double value = ParseValue(token, path, line);
  // 9.2e18 < 2^63: llround of anything inside is defined.
  if (std::abs(value) > 9.2e18) {
    throw InputError(Where(path, line) + "timestamp '" + std::string(token) +
                     "' is outside int64 nanoseconds (|t| <= 9.2e18 ns)");
  }
  return static_cast<int64_t>(std::llround(value));
}

Eigen::Quaterniond CheckedQuaternion(double w, double x, double y, double z, const std::string& path,
                                     int line) {
  const Eigen::Quaterniond q(w, x, y, z);
  if (q.norm() < kMinQuaternionNorm) throw InputError(Where(path, line) + "zero quaternion");
  return q.normalized();
}

void ExpectColumns(const DataLine& data, size_t at_least, const char* layout, const std::string& path,
                   bool exact) {
  if (data.tokens.size() < at_least || (exact && data.tokens.size() != at_least)) {
    throw InputError(Where(path, data.number) + "expected " + (exact ? "" : "at least ") +
                     std::to_string(at_least) + " values (" + layout + "), found " +
                     std::to_string(data.tokens.size()));
  }
}

StampedPose ParseTumLine(const DataLine& data, const std::string& path, StampReader* stamps) {
  ExpectColumns(data, 8, "timestamp tx ty tz qx qy qz qw", path, true);
  double v[8];
  for (int i = 1; i < 8; ++i) v[i] = ParseValue(data.tokens[i], path, data.number);
  StampedPose pose;
  pose.t_ns = stamps->Read(data.tokens[0], path + ":" + std::to_string(data.number));
  pose.T_world_camera =
      SE3d(CheckedQuaternion(v[7], v[4], v[5], v[6], path, data.number), Eigen::Vector3d(v[1], v[2], v[3]));
  return pose;
}

StampedPose ParseEurocLine(const DataLine& data, const std::string& path) {
  ExpectColumns(data, 8, "timestamp_ns, p_x, p_y, p_z, q_w, q_x, q_y, q_z", path, false);
  double v[8];
  for (int i = 1; i < 8; ++i) v[i] = ParseValue(data.tokens[i], path, data.number);
  StampedPose pose;
  pose.t_ns = ParseNanoseconds(data.tokens[0], path, data.number);
  pose.T_world_camera =
      SE3d(CheckedQuaternion(v[4], v[5], v[6], v[7], path, data.number), Eigen::Vector3d(v[1], v[2], v[3]));
  return pose;
}

SE3d ParseKittiLine(const DataLine& data, const std::string& path) {
  ExpectColumns(data, 12, "r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz", path, true);
  Eigen::Matrix<double, 3, 4> m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = ParseValue(data.tokens[r * 4 + c], path, data.number);
  }
  const Eigen::Matrix3d R = m.leftCols<3>();
  const double deviation = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (deviation > kRotationTolerance || R.determinant() < 0.0) {
    throw InputError(Where(path, data.number) +
                     "the 3x3 block is not a rotation (row-major [R | t] expected)");
  }
  return SE3d(R, m.col(3));
}

// The EuRoC header names its columns; any "#timestamp" first comment counts.
bool HasEurocHeader(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || text[first] != '#') return false;
  const size_t end = std::min(text.find('\n', first), text.size());
  const std::string_view line(text.data() + first, end - first);
  return line.find("timestamp") != std::string_view::npos && line.find(',') != std::string_view::npos;
}

TrajectoryFormat Detect(const std::string& text, const std::vector<DataLine>& lines, bool has_commas,
                        const std::string& path) {
  if (lines.empty()) throw InputError(path + ": no poses in file");
  if (HasEurocHeader(text)) return TrajectoryFormat::kEuroc;
  const DataLine& first = lines.front();
  if (has_commas && first.tokens.size() >= 8 && IsInteger(first.tokens[0])) return TrajectoryFormat::kEuroc;
  if (first.tokens.size() == 12) return TrajectoryFormat::kKitti;
  if (first.tokens.size() == 8) return TrajectoryFormat::kTum;
  throw InputError(Where(path, first.number) + "cannot tell the trajectory format from " +
                   std::to_string(first.tokens.size()) + " values; pass --format tum|kitti|euroc");
}

std::vector<int64_t> ReadTimes(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  bool has_commas = false;
  std::vector<int64_t> times;
  StampReader stamps;
  for (const DataLine& data : SplitLines(text, &has_commas)) {
    if (data.tokens.size() != 1)
      throw InputError(Where(path, data.number) + "expected one time in seconds per line");
    times.push_back(stamps.Read(data.tokens[0], path + ":" + std::to_string(data.number)));
  }
  return times;
}

}  // namespace

const char* TrajectoryFormatName(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kAuto:
      return "auto";
    case TrajectoryFormat::kTum:
      return "tum";
    case TrajectoryFormat::kKitti:
      return "kitti";
    case TrajectoryFormat::kEuroc:
      return "euroc";
  }
  return "?";
}

std::optional<TrajectoryFormat> ParseTrajectoryFormat(const std::string& name) {
  for (const TrajectoryFormat f : {TrajectoryFormat::kAuto, TrajectoryFormat::kTum, TrajectoryFormat::kKitti,
                                   TrajectoryFormat::kEuroc}) {
    if (name == TrajectoryFormatName(f)) return f;
  }
  return std::nullopt;
}

TrajectoryFormat DetectTrajectoryFormat(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  bool has_commas = false;
  const std::vector<DataLine> lines = SplitLines(text, &has_commas);
  return Detect(text, lines, has_commas, path);
}

TrajectoryFile ReadTrajectory(const std::string& path, const TrajectoryReadOptions& options) {
  const std::string text = ReadFileBytes(path);
  bool has_commas = false;
  const std::vector<DataLine> lines = SplitLines(text, &has_commas);
  TrajectoryFile file;
  file.format =
      options.format == TrajectoryFormat::kAuto ? Detect(text, lines, has_commas, path) : options.format;
  if (lines.empty()) throw InputError(path + ": no poses in file");
  file.poses.reserve(lines.size());
  switch (file.format) {
    case TrajectoryFormat::kTum: {
      StampReader stamps;
      for (const DataLine& data : lines) file.poses.push_back(ParseTumLine(data, path, &stamps));
      if (stamps.unit() == StampUnit::kNanoseconds) {
        file.warnings.push_back(path +
                                ": timestamps are integer nanoseconds (ROS/EuRoC style), read as such");
      }
      break;
    }
    case TrajectoryFormat::kEuroc:
      for (const DataLine& data : lines) file.poses.push_back(ParseEurocLine(data, path));
      break;
    case TrajectoryFormat::kKitti: {
      std::vector<int64_t> times;
      if (!options.kitti_times_path.empty()) {
        times = ReadTimes(options.kitti_times_path);
        if (times.size() != lines.size()) {
          throw InputError(options.kitti_times_path + ": " + std::to_string(times.size()) + " times for " +
                           std::to_string(lines.size()) + " poses in " + path);
        }
      }
      file.has_timestamps = !times.empty();
      for (size_t i = 0; i < lines.size(); ++i) {
        StampedPose pose;
        pose.t_ns = file.has_timestamps ? times[i] : static_cast<int64_t>(i) * 1'000'000'000;
        pose.T_world_camera = ParseKittiLine(lines[i], path);
        file.poses.push_back(pose);
      }
      break;
    }
    case TrajectoryFormat::kAuto:
      break;
  }
  const auto by_time = [](const StampedPose& a, const StampedPose& b) { return a.t_ns < b.t_ns; };
  if (!std::is_sorted(file.poses.begin(), file.poses.end(), by_time)) {
    std::stable_sort(file.poses.begin(), file.poses.end(), by_time);
    file.warnings.push_back(path + ": timestamps were not in increasing order; sorted " +
                            std::to_string(file.poses.size()) + " poses by time");
  }
  return file;
}

}  // namespace simslam
