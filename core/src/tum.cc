// TUM RGB-D trajectory files and exact second <-> nanosecond conversion (see tum.h).
#include "simslam/core/tum.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string_view>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"

namespace simslam {
namespace {

constexpr int64_t kNsPerSecond = 1'000'000'000;
constexpr int kValuesPerLine = 8;
// Quaternions shorter than this carry no direction to normalise: a zeroed or
// garbage line, not a rotation.
constexpr double kMinQuaternionNorm = 1e-6;
constexpr std::array<const char*, kValuesPerLine> kFieldNames = {"timestamp", "tx", "ty", "tz",
                                                                 "qx",        "qy", "qz", "qw"};

// Decimal text -> nanoseconds, rounded to nearest (ties away from zero), done
// on the digits: a double has only ~0.24 us resolution at 1.3e9 s, so
// "1305031102.175304" must never pass through one. nullopt on bad syntax or overflow.
std::optional<int64_t> ParseDecimalNs(std::string_view text) {
  size_t i = 0;
  bool negative = false;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) negative = text[i++] == '-';
  std::string digits;  // significant digits of integer and fraction parts, leading zeros dropped
  int fraction_digits = 0;
  bool seen_point = false;
  bool seen_digit = false;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c >= '0' && c <= '9') {
      seen_digit = true;
      if (seen_point) ++fraction_digits;
      if (!digits.empty() || c != '0') digits += c;
    } else if (c == '.' && !seen_point) {
      seen_point = true;
    } else {
      break;
    }
  }
  if (!seen_digit) return std::nullopt;
  int exponent = 0;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i + 1 < text.size() && text[i] == '+' && text[i + 1] != '-') ++i;
    const auto [end, ec] = std::from_chars(text.data() + i, text.data() + text.size(), exponent);
    if (ec != std::errc() || end == text.data() + i) return std::nullopt;
    i = static_cast<size_t>(end - text.data());
  }
  if (i != text.size()) return std::nullopt;
  if (digits.empty()) return 0;

  // value = digits * 10^shift nanoseconds.
  const int64_t shift = static_cast<int64_t>(exponent) - fraction_digits + 9;
  if (shift > 19) return std::nullopt;
  size_t kept = digits.size();
  bool round_up = false;
  if (shift < 0) {
    const int64_t dropped = -shift;
    if (dropped > static_cast<int64_t>(digits.size())) return 0;
    kept = digits.size() - static_cast<size_t>(dropped);
    round_up = digits[kept] >= '5';
  }
  uint64_t magnitude = 0;
  for (size_t d = 0; d < kept; ++d) {
    if (__builtin_mul_overflow(magnitude, 10u, &magnitude) ||
        __builtin_add_overflow(magnitude, static_cast<uint64_t>(digits[d] - '0'), &magnitude)) {
      return std::nullopt;
    }
  }
  for (int64_t s = 0; s < shift; ++s) {
    if (__builtin_mul_overflow(magnitude, 10u, &magnitude)) return std::nullopt;
  }
  if (round_up && __builtin_add_overflow(magnitude, 1u, &magnitude)) return std::nullopt;
  if (magnitude > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) return std::nullopt;
  const int64_t value = static_cast<int64_t>(magnitude);
  return negative ? -value : value;
}

std::optional<double> ParseDouble(std::string_view text) {
  // from_chars rejects a leading '+', which hand-edited files do contain.
  if (!text.empty() && text[0] == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  const auto is_separator = [](char c) { return c == ' ' || c == '\t' || c == ',' || c == '\r'; };
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_separator(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_separator(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

bool IsPlainInteger(std::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string Quoted(std::string_view text) {
  // A fuzzed or binary file can hold a megabyte "stamp"; the message stays one short line.
  constexpr size_t kMaxShown = 40;
  std::string shown(text.substr(0, kMaxShown));
  for (char& c : shown) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  }
  return "'" + shown + (text.size() > kMaxShown ? "...'" : "'");
}

StampedPose ParseLine(const std::string& where, const std::vector<std::string_view>& fields,
                      StampReader* stamps) {
  if (fields.size() != kValuesPerLine) {
    throw InputError(where + ": expected 8 values (timestamp tx ty tz qx qy qz qw), got " +
                     std::to_string(fields.size()));
  }
  StampedPose pose;
  pose.t_ns = stamps->Read(fields[0], where);
  std::array<double, kValuesPerLine> v{};
  for (int k = 1; k < kValuesPerLine; ++k) {
    const std::optional<double> value = ParseDouble(fields[k]);
    if (!value || !std::isfinite(*value)) {
      throw InputError(where + ": " + kFieldNames[k] + " " + Quoted(fields[k]) + " is not a finite number");
    }
    v[k] = *value;
  }
  const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
  if (q.norm() < kMinQuaternionNorm) throw InputError(where + ": zero quaternion (qx qy qz qw all ~0)");
  pose.T_world_camera = SE3d(q, Eigen::Vector3d(v[1], v[2], v[3]));
  return pose;
}

}  // namespace

int64_t StampReader::Read(std::string_view text, const std::string& where) {
  if (!unit_) {
    unit_ = StampUnit::kSeconds;
    if (IsPlainInteger(text)) {
      const std::optional<int64_t> as_seconds = ParseDecimalNs(text);
      if (!as_seconds) unit_ = StampUnit::kNanoseconds;
    }
  }
  if (*unit_ == StampUnit::kNanoseconds) {
    int64_t t_ns = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), t_ns);
    if (!IsPlainInteger(text) || ec != std::errc() || end != text.data() + text.size()) {
      throw InputError(
          where + ": timestamp " + Quoted(text) +
          " is not an integer number of nanoseconds below 9223372036854775808, the unit "
          "this file's first stamp set (a stamp too large for seconds); write one unit per file");
    }
    return t_ns;
  }
  const std::optional<int64_t> t_ns = ParseDecimalNs(text);
  if (!t_ns) {
    throw InputError(where + ": timestamp " + Quoted(text) +
                     " is not a number of seconds in [-9223372036, 9223372036] (int64 nanoseconds, year "
                     "2262); nanosecond stamps (ROS, EuRoC) are read when the file's first stamp is "
                     "a plain integer");
  }
  return *t_ns;
}

std::string FormatStamp(int64_t t_ns) {
  const uint64_t magnitude = t_ns < 0 ? 0 - static_cast<uint64_t>(t_ns) : static_cast<uint64_t>(t_ns);
  const auto whole = static_cast<unsigned long long>(magnitude / kNsPerSecond);
  const auto fraction = static_cast<unsigned long long>(magnitude % kNsPerSecond);
  const char* sign = t_ns < 0 ? "-" : "";
  char buffer[48];
  if (fraction % 1000 == 0) {
    std::snprintf(buffer, sizeof(buffer), "%s%llu.%06llu", sign, whole, fraction / 1000);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%s%llu.%09llu", sign, whole, fraction);
  }
  return buffer;
}

int64_t SecondsToNs(double seconds) {
  SIMSLAM_CHECK(std::isfinite(seconds));
  // The shortest decimal that round-trips is the value a person or file wrote
  // (1305031102.175304), not the double's binary expansion (...175303936), so
  // converting through it keeps file stamps and in-code stamps identical.
  char buffer[400];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), seconds, std::chars_format::fixed);
  SIMSLAM_CHECK(ec == std::errc());
  const std::optional<int64_t> t_ns =
      ParseDecimalNs(std::string_view(buffer, static_cast<size_t>(end - buffer)));
  SIMSLAM_CHECK(t_ns.has_value());
  return *t_ns;
}

double NsToSeconds(int64_t t_ns) {
  // Whole seconds are exact in a double; only the fraction is rounded.
  return static_cast<double>(t_ns / kNsPerSecond) + static_cast<double>(t_ns % kNsPerSecond) / 1e9;
}

std::vector<StampedPose> ReadTumTrajectory(const std::string& path, StampUnit* unit) {
  const std::string bytes = ReadFileBytes(path);
  std::vector<StampedPose> poses;
  StampReader stamps;
  const std::string_view text(bytes);
  size_t line_start = 0;
  for (int line_number = 1; line_start < text.size(); ++line_number) {
    size_t line_end = text.find('\n', line_start);
    if (line_end == std::string_view::npos) line_end = text.size();
    std::string_view line = text.substr(line_start, line_end - line_start);
    line_start = line_end + 1;
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.empty()) continue;
    poses.push_back(ParseLine(path + ":" + std::to_string(line_number), fields, &stamps));
  }
  if (unit) *unit = stamps.unit();
  return poses;
}

void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses,
                        const std::string& header_comment) {
  std::string out;
  std::string_view comment(header_comment);
  while (!comment.empty()) {
    const size_t newline = std::min(comment.find('\n'), comment.size());
    out += "# " + std::string(comment.substr(0, newline)) + "\n";
    comment.remove_prefix(std::min(newline + 1, comment.size()));
  }
  out += "# timestamp tx ty tz qx qy qz qw\n";
  char buffer[256];
  for (const StampedPose& pose : poses) {
    const Eigen::Vector3d& t = pose.T_world_camera.translation();
    const Eigen::Quaterniond& q = pose.T_world_camera.quaternion();
    std::snprintf(buffer, sizeof(buffer), " %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", t.x(), t.y(), t.z(), q.x(),
                  q.y(), q.z(), q.w());
    out += FormatStamp(pose.t_ns);
    out += buffer;
  }
  WriteFileAtomic(path, out);
}

}  // namespace simslam
