// Location-aware YAML config access (see config.h).
#include "simslam/core/config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "simslam/core/error.h"

namespace simslam {
namespace {

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string Join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

template <typename T>
T Convert(const YAML::Node& node, const ConfigNode& where, const char* expected) {
  if (!node || node.IsNull()) where.Fail(std::string("missing value, expected ") + expected);
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    std::string got = node.IsScalar() ? "'" + node.Scalar() + "'" : (node.IsMap() ? "a map" : "a list");
    where.Fail(std::string("expected ") + expected + ", got " + got);
  }
}

// Map keys as strings; a YAML key that is itself a list or map is bad input,
// not a yaml-cpp conversion exception escaping the InputError path.
std::string KeyName(const YAML::Node& key, const ConfigNode& where) {
  if (!key.IsScalar()) where.Fail("map keys must be plain strings");
  return key.Scalar();
}

}  // namespace

ConfigNode::ConfigNode(YAML::Node node, std::shared_ptr<const std::string> file, std::string path, int line)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)), line_(line) {
  if (node_ && node_.Mark().line >= 0) line_ = node_.Mark().line + 1;
}

ConfigNode ConfigNode::LoadFile(const std::string& path) {
  // An ifstream opens a directory without error and reads it as empty.
  if (std::filesystem::is_directory(path)) {
    throw InputError(path + ": cannot open config file (is a directory)");
  }
  std::ifstream in(path);
  if (!in) {
    throw InputError(path + ": cannot open config file (" +
                     (std::filesystem::exists(path) ? "not readable" : "no such file") + ")");
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return LoadString(buffer.str(), path);
}

ConfigNode ConfigNode::LoadString(const std::string& text, const std::string& name) {
  auto file = std::make_shared<const std::string>(name);
  try {
    return ConfigNode(YAML::Load(text), file, "", 1);
  } catch (const YAML::ParserException& e) {
    throw InputError(name + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
}

bool ConfigNode::Has(const std::string& key) const {
  return node_.IsMap() && node_[key] && !node_[key].IsNull();
}

ConfigNode ConfigNode::operator[](const std::string& key) const {
  // Copy-construct, never assign: assigning to the invalid node that a
  // missing key yields throws YAML::InvalidNode.
  const YAML::Node child = node_.IsMap() && node_[key] ? node_[key] : YAML::Node();
  return ConfigNode(child, file_, Join(path_, key), line_);
}

ConfigNode ConfigNode::operator[](size_t index) const {
  if (!node_.IsSequence() || index >= node_.size()) Fail("index " + std::to_string(index) + " out of range");
  return ConfigNode(node_[index], file_, path_ + "[" + std::to_string(index) + "]", line_);
}

std::vector<std::string> ConfigNode::Keys() const {
  std::vector<std::string> keys;
  if (node_.IsMap()) {
    for (const auto& kv : node_) keys.push_back(KeyName(kv.first, *this));
  }
  return keys;
}

void ConfigNode::ExpectMap() const {
  if (!IsNull() && !node_.IsMap()) Fail("expected a map of keys");
}

void ConfigNode::ExpectKeys(std::initializer_list<std::string_view> allowed) const {
  ExpectMap();
  if (!node_.IsMap()) return;
  // yaml-cpp keeps the first of two equal keys; a silently ignored second
  // value is worse than an error.
  std::set<std::string> seen;
  for (const auto& kv : node_) {
    const std::string key = KeyName(kv.first, *this);
    if (!seen.insert(key).second) ConfigNode(kv.first, file_, Join(path_, key), line_).Fail("duplicate key");
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string_view best;
    size_t best_distance = 3;  // suggest only near misses (typos)
    for (std::string_view a : allowed) {
      const size_t d = EditDistance(key, a);
      if (d < best_distance) best_distance = d, best = a;
    }
    std::string message = "unknown key";
    if (!best.empty()) message += " (did you mean '" + std::string(best) + "'?)";
    ConfigNode(kv.first, file_, Join(path_, key), line_).Fail(message);
  }
}

void ConfigNode::Fail(const std::string& message) const {
  throw InputError(Location() + ": " + (path_.empty() ? "" : path_ + ": ") + message);
}

std::string ConfigNode::Location() const { return *file_ + ":" + std::to_string(line_); }

std::string ConfigNode::Directory() const { return std::filesystem::path(*file_).parent_path().string(); }

std::string ConfigNode::ResolvePath(const std::string& relative) const {
  std::filesystem::path p(relative);
  if (p.is_absolute()) return p.string();
  return (std::filesystem::path(Directory()) / p).lexically_normal().string();
}

template <>
double ConfigNode::As<double>() const {
  return Convert<double>(node_, *this, "a number");
}
template <>
float ConfigNode::As<float>() const {
  return Convert<float>(node_, *this, "a number");
}
template <>
int ConfigNode::As<int>() const {
  return Convert<int>(node_, *this, "an integer");
}
template <>
int64_t ConfigNode::As<int64_t>() const {
  return Convert<int64_t>(node_, *this, "an integer");
}
template <>
uint64_t ConfigNode::As<uint64_t>() const {
  return Convert<uint64_t>(node_, *this, "a non-negative integer");
}
template <>
bool ConfigNode::As<bool>() const {
  return Convert<bool>(node_, *this, "true or false");
}
template <>
std::string ConfigNode::As<std::string>() const {
  if (IsNull()) Fail("missing value, expected a string");
  if (!node_.IsScalar()) Fail("expected a string");
  return node_.Scalar();
}
template <>
std::vector<double> ConfigNode::As<std::vector<double>>() const {
  if (IsNull()) Fail("missing value, expected a list of numbers");
  if (!node_.IsSequence()) Fail("expected a list of numbers");
  std::vector<double> values;
  for (size_t i = 0; i < node_.size(); ++i) values.push_back((*this)[i].As<double>());
  return values;
}

namespace {
template <int N>
Eigen::Matrix<double, N, 1> AsVector(const ConfigNode& node) {
  const std::vector<double> v = node.As<std::vector<double>>();
  if (v.size() != N)
    node.Fail("expected a list of " + std::to_string(N) + " numbers, got " + std::to_string(v.size()));
  return Eigen::Map<const Eigen::Matrix<double, N, 1>>(v.data());
}
}  // namespace

template <>
Eigen::Vector2d ConfigNode::As<Eigen::Vector2d>() const {
  return AsVector<2>(*this);
}
template <>
Eigen::Vector3d ConfigNode::As<Eigen::Vector3d>() const {
  return AsVector<3>(*this);
}
template <>
Eigen::Vector4d ConfigNode::As<Eigen::Vector4d>() const {
  return AsVector<4>(*this);
}

bool NumberRange::Contains(double value) const {
  if (!std::isfinite(value)) return false;
  const bool above_min = min_open ? value > min : value >= min;
  const bool below_max = max_open ? value < max : value <= max;
  return above_min && below_max;
}

std::string NumberRange::ToString() const {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "%s%.10g, %.10g%s", min_open ? "(" : "[", min, max,
                max_open ? ")" : "]");
  return buffer;
}

std::string OutOfRangeMessage(double value, const NumberRange& range, const std::string& unit) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  const std::string allowed = range.ToString() + (unit.empty() ? "" : " " + unit);
  if (!std::isfinite(value)) return std::string(buffer) + " is not a finite number in " + allowed;
  return std::string(buffer) + " is outside " + allowed;
}

double GetNumberInRange(const ConfigNode& node, const std::string& key, double fallback,
                        const NumberRange& range, const std::string& unit) {
  if (!node.Has(key)) return fallback;
  const double value = node[key].As<double>();
  if (!range.Contains(value)) node[key].Fail(OutOfRangeMessage(value, range, unit));
  return value;
}

int64_t GetIntegerInRange(const ConfigNode& node, const std::string& key, int64_t fallback, int64_t min,
                          int64_t max, const std::string& unit) {
  if (!node.Has(key)) return fallback;
  const ConfigNode child = node[key];
  // Read as a double first, so 1e12 or 3.5 gets the range message, not a type error.
  const double as_double = child.As<double>();
  const NumberRange range{static_cast<double>(min), static_cast<double>(max)};
  if (!range.Contains(as_double)) child.Fail(OutOfRangeMessage(as_double, range, unit));
  if (as_double != std::floor(as_double)) child.Fail("must be a whole number in " + range.ToString());
  return static_cast<int64_t>(as_double);
}

}  // namespace simslam
