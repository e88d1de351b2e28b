// YAML configuration access with location-aware errors: every failure reads
// "file:line: key.path: what is wrong", and unknown keys are errors.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace simslam {

class ConfigNode {
 public:
  // Parses a YAML file; InputError on a missing file or a syntax error.
  static ConfigNode LoadFile(const std::string& path);
  // Parses YAML text; `name` stands in for the file name in messages.
  static ConfigNode LoadString(const std::string& text, const std::string& name);

  bool IsMap() const { return node_.IsMap(); }
  bool IsSequence() const { return node_.IsSequence(); }
  bool IsNull() const { return !node_ || node_.IsNull(); }
  bool Has(const std::string& key) const;
  size_t size() const { return node_.size(); }

  // Child by key or index; a missing key returns a null node whose location
  // is the parent's, so a later Fail() still points somewhere useful.
  ConfigNode operator[](const std::string& key) const;
  ConfigNode operator[](size_t index) const;
  std::vector<std::string> Keys() const;

  // Conversions: double, float, int, int64_t, uint64_t, bool, std::string,
  // std::vector<double>, Eigen::Vector2d/3d/4d. Wrong types fail with the location.
  template <typename T>
  T As() const;
  template <typename T>
  T Get(const std::string& key, const T& fallback) const {
    return Has(key) ? (*this)[key].template As<T>() : fallback;
  }
  template <typename T>
  T Require(const std::string& key) const {
    if (!Has(key)) Fail("missing required key '" + key + "'");
    return (*this)[key].template As<T>();
  }

  // Every key of this map must be one of `allowed`; otherwise InputError
  // naming the unknown key (with a close allowed key as a suggestion).
  void ExpectKeys(std::initializer_list<std::string_view> allowed) const;
  // Fails unless this node is a map (null counts as an empty map).
  void ExpectMap() const;

  [[noreturn]] void Fail(const std::string& message) const;
  // "file:line" of this node (1-based line).
  std::string Location() const;
  const std::string& path() const { return path_; }  // dotted key path, e.g. "camera.fx"
  const std::string& file() const { return *file_; }
  // Directory of the file, for resolving relative paths inside the config.
  std::string Directory() const;
  // Resolves a path string relative to the config file's directory.
  std::string ResolvePath(const std::string& relative) const;

 private:
  ConfigNode(YAML::Node node, std::shared_ptr<const std::string> file, std::string path, int line);

  YAML::Node node_;
  std::shared_ptr<const std::string> file_;
  std::string path_;
  int line_ = 0;  // 1-based; 0 when unknown
};

// The largest world coordinate (metres) simslam places a camera, waypoint or
// mesh at: a building is ~1e2 m, a city 1e4 m; float meshes and Embree's
// single-precision rays lose centimetres past ~1e5 m and assert near 1e20.
inline constexpr double kMaxWorldCoordinate = 1e5;

// An allowed interval for a number from a config or the command line, e.g.
// {0, 1000, true} = (0, 1000]. Every numeric key has one (docs/configs.md).
struct NumberRange {
  double min = 0.0;
  double max = 0.0;
  bool min_open = false;  // min itself is not allowed
  bool max_open = false;  // max itself is not allowed

  bool Contains(double value) const;  // false for NaN and infinities
  std::string ToString() const;       // "(0, 1000]"
};

// "VALUE is outside RANGE[ UNIT]": the message for a number out of range.
std::string OutOfRangeMessage(double value, const NumberRange& range, const std::string& unit = "");

// A finite number in `range`, or `fallback` when the key is absent; otherwise
// InputError "file:line: key.path: 1e+05 is outside (0, 1000] Hz".
double GetNumberInRange(const ConfigNode& node, const std::string& key, double fallback,
                        const NumberRange& range, const std::string& unit = "");
// The same for an integer key in [min, max].
int64_t GetIntegerInRange(const ConfigNode& node, const std::string& key, int64_t fallback, int64_t min,
                          int64_t max, const std::string& unit = "");

}  // namespace simslam
