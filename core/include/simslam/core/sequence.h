// Reading a TUM RGB-D layout sequence: calibration.yaml and the list of
// associated RGB and depth frames (associations file, or rgb.txt + depth.txt
// associated by time as TUM's associate.py does).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "simslam/core/camera.h"

namespace simslam {

// What readers need from SEQ/calibration.yaml. The file is the generator's and
// grows with it, so only the intrinsics are required and other keys are
// ignored.
struct SequenceCalibration {
  CameraModel camera;
  double depth_scale = 5000.0;            // depth/<t>.png units per metre
  std::optional<double> max_range_m;      // `max_range`, when the file gives the sensor's range
  std::optional<double> camera_height_m;  // `camera_height` above the floor, when known
  std::optional<double> floor_z_m;        // `floor_z`: world z of the floor the GT was made on
};

// Reads width, height, fx, fy, cx, cy (required), distortion + coeffs,
// depth_scale, max_range, camera_height and floor_z (optional). InputError
// "file:line: key: problem".
SequenceCalibration ReadSequenceCalibration(const std::string& path);

struct SequenceFrame {
  int64_t t_rgb_ns = 0;
  std::string rgb_path;  // joined with the sequence folder
  int64_t t_depth_ns = 0;
  std::string depth_path;
};

// The frames of SEQ_DIR in file order: from `associations_name` when it
// exists ("t_rgb rgb/x.png t_depth depth/x.png" lines), otherwise from rgb.txt
// and `depth_list_name` associated one-to-one by nearest timestamp within
// max_difference_s (greedy by smallest difference, as associate.py). Missing
// lists are an InputError naming the file; malformed lines name file:line.
std::vector<SequenceFrame> ReadSequenceFrames(const std::string& seq_dir,
                                              const std::string& associations_name = "associations.txt",
                                              const std::string& depth_list_name = "depth.txt",
                                              double max_difference_s = 0.02);

// Whether `dir` is a sequence folder (it has associations.txt or rgb.txt).
bool IsSequenceFolder(const std::string& dir);
// The sequence folders at or below `dir` (a sequence, a pair's first/ and
// second/, a set of pairs' set_k/first ...), relative to it ("" for `dir`
// itself), sorted; hidden folders are skipped.
std::vector<std::string> FindSequenceFolders(const std::string& dir);

}  // namespace simslam
