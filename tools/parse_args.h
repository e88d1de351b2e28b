// Parsing of the number-list options several commands share (--camera, --pose).
#pragma once

#include <string>
#include <vector>

#include "simslam/core/camera.h"

namespace simslam::cli {

// Exactly `count` finite numbers separated by spaces, or InputError naming
// the option.
std::vector<double> ParseNumbers(const std::string& text, size_t count, const std::string& option,
                                 const std::string& format);
// "W H fx fy cx cy" of a pinhole camera; InputError "--camera: ..." when it
// makes no sense (fx <= 0, principal point outside the image).
CameraModel ParseCamera(const std::string& text);

}  // namespace simslam::cli
