// The shared option parsers (see parse_args.h).
#include "parse_args.h"

#include <cmath>
#include <sstream>

#include "simslam/core/error.h"

namespace simslam::cli {

std::vector<double> ParseNumbers(const std::string& text, size_t count, const std::string& option,
                                 const std::string& format) {
  std::istringstream in(text);
  std::vector<double> values;
  std::string token;
  while (in >> token) {
    size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(token, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != token.size())
      throw InputError(option + ": '" + token + "' is not a number (expected \"" + format + "\")");
    if (!std::isfinite(value)) throw InputError(option + ": '" + token + "' is not finite");
    values.push_back(value);
  }
  if (values.size() != count) {
    throw InputError(option + ": expected " + std::to_string(count) + " numbers \"" + format + "\", got " +
                     std::to_string(values.size()));
  }
  return values;
}

CameraModel ParseCamera(const std::string& text) {
  const std::vector<double> v = ParseNumbers(text, 6, "--camera", "W H fx fy cx cy");
  CameraModel camera;
  for (int i = 0; i < 2; ++i) {
    if (v[i] < 1.0 || v[i] > 65536.0 || v[i] != std::floor(v[i])) {
      throw InputError(std::string("--camera: ") + (i == 0 ? "width" : "height") +
                       " must be a whole number in [1, 65536]");
    }
  }
  camera.width = static_cast<int>(v[0]);
  camera.height = static_cast<int>(v[1]);
  camera.fx = v[2];
  camera.fy = v[3];
  camera.cx = v[4];
  camera.cy = v[5];
  if (!(camera.fx > 0.0) || !(camera.fy > 0.0)) throw InputError("--camera: fx and fy must be > 0");
  // Pixel centres sit at integer coordinates, so the image spans
  // [-0.5, W - 0.5] x [-0.5, H - 0.5].
  if (camera.cx < -0.5 || camera.cx > camera.width - 0.5 || camera.cy < -0.5 ||
      camera.cy > camera.height - 0.5) {
    throw InputError("--camera: principal point (" + std::to_string(camera.cx) + ", " +
                     std::to_string(camera.cy) + ") is outside the " + std::to_string(camera.width) + "x" +
                     std::to_string(camera.height) + " image");
  }
  std::string why;
  if (!camera.IsValid(&why)) throw InputError("--camera: " + why);
  return camera;
}

}  // namespace simslam::cli
