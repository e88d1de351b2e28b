// Shared pieces of the generate tests: a small, fast config (a two-room
// procedural flat, 80x60 camera, 30 frames), temporary folders, and a
// byte-for-byte folder comparison.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/sim/generate.h"

namespace simslam::testing {

namespace fs = std::filesystem;

// Frames per test sequence: long enough to turn through a room, short enough for CI.
constexpr int kTestFrames = 30;

// A tour through a small procedural flat at 10 Hz with every channel on.
inline std::string TestConfigText(const std::string& extra = "") {
  return "scene:\n"
         "  type: procedural\n"
         "  num_rooms: 2\n"
         "  total_area: 30\n"
         "  texture_resolution: 32\n"
         "  seed: 4\n"
         "trajectory:\n"
         "  type: tour\n"
         "  rate_hz: 10\n"
         "  max_speed: 0.6\n"
         "camera: {width: 80, height: 60, hfov_deg: 80}\n"
         "renderer: {preset: fast}\n"
         "sensor:\n"
         "  depth: {model: kinect_v1}\n"
         "  rgb: {noise: {shot_gain: 0.001}}\n"
         "output: {normals: true, instance: true}\n"
         "seed: 11\n" +
         extra;
}

// A fresh folder under the system temp dir, removed afterwards.
class TempDir {
 public:
  TempDir() {
    path_ = (fs::temp_directory_path() /
             ("simslam_sim_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++)))
                .string();
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string operator/(const std::string& name) const { return (fs::path(path_) / name).string(); }
  const std::string& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::string path_;
};

inline std::string WriteConfig(const TempDir& dir, const std::string& text,
                               const std::string& name = "gen.yaml") {
  const std::string path = dir / name;
  WriteFileAtomic(path, text);
  return path;
}

inline GenerateOptions QuietOptions(const std::string& out) {
  GenerateOptions options;
  options.out_dir = out;
  options.progress = false;
  return options;
}

// Every regular file under `dir` (hidden work folder included) -> bytes.
inline std::map<std::string, std::string> FolderBytes(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      files[fs::relative(entry.path(), dir).generic_string()] = ReadFileBytes(entry.path().string());
    }
  }
  return files;
}

// Names of the files whose bytes differ or that exist on one side only.
inline std::vector<std::string> Differences(const std::string& a, const std::string& b) {
  const auto fa = FolderBytes(a), fb = FolderBytes(b);
  std::vector<std::string> diff;
  for (const auto& [name, bytes] : fa) {
    const auto it = fb.find(name);
    if (it == fb.end() || it->second != bytes) diff.push_back(name);
  }
  for (const auto& [name, bytes] : fb) {
    if (!fa.count(name)) diff.push_back(name + " (only in second)");
  }
  return diff;
}

template <typename Fn>
std::string InputErrorOf(Fn fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

}  // namespace simslam::testing
