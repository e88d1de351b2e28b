// Shared pieces of the SLAM tests: generated sequences, cached under the
// build folder so that the many ctest processes of one binary render each
// sequence once (a file lock serialises the first ones).
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "simslam/core/fs.h"
#include "simslam/core/hash.h"
#include "simslam/sim/generate.h"
#include "simslam/sim/generate_config.h"

namespace simslam::test {

// A hand-held tour around one furnished, textured room at 320x240 and 30 Hz
// that comes back near its start (a loop), with the Kinect v1 depth model
// next to the exact depth.
inline std::string HandheldLoopConfig() {
  return "scene:\n"
         "  type: procedural\n"
         "  layout: apartment\n"
         "  num_rooms: 2\n"
         "  total_area: 30\n"
         "  seed: 3\n"
         "  texture_set: rich\n"
         "  furniture_density: 0.8\n"
         "trajectory:\n"
         "  type: tour\n"
         "  rate_hz: 30\n"
         "  max_speed: 0.5\n"
         "  camera_height: 1.4\n"
         "  motion: {model: handheld}\n"
         "  tour: {max_rooms: 1, close_loop: true}\n"
         "camera: {width: 320, height: 240, hfov_deg: 70}\n"
         "renderer: {preset: fast}\n"
         "sensor:\n"
         "  depth: {model: kinect_v1}\n"
         "seed: 2\n";
}

// The sequence folder generated from `config_text` (first `frames` frames),
// cached by the hash of the text.
inline std::string GeneratedSequence(const std::string& config_text, int frames) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(SIMSLAM_TEST_DATA_DIR) / "slam";
  fs::create_directories(root);
  // Keyed by the config and by this build of the test binary too: a
  // renderer change relinks it, and stale images would hide what the change
  // does to the SLAM.
  const auto built = fs::last_write_time(fs::read_symlink("/proc/self/exe")).time_since_epoch().count();
  const std::string name = "seq_" + HexDigest(Fnv1a64(config_text.data(), config_text.size()) + frames +
                                              static_cast<uint64_t>(built));
  const fs::path dir = root / name;
  const int lock = ::open((root / (name + ".lock")).c_str(), O_CREAT | O_RDWR, 0644);
  ::flock(lock, LOCK_EX);
  if (!fs::exists(dir / "manifest.json")) {
    const std::string config_path = (root / (name + ".yaml")).string();
    WriteFileAtomic(config_path, config_text);
    ConfigOverrides overrides;
    overrides.max_frames = frames;
    GenerateOptions options;
    options.out_dir = dir.string();
    options.progress = false;
    options.force = true;
    Generate(LoadGenerateConfig(config_path, overrides), options);
  }
  ::flock(lock, LOCK_UN);
  ::close(lock);
  return dir.string();
}

}  // namespace simslam::test
