// The monocular depth network as a file: an ONNX model exported by
// tools/train_depth.py, run through OpenCV's dnn module on the CPU.
//
// The network sees a fixed-size RGB image and predicts focal-normalised log
// depth: y = ln(depth_z * ref_focal / f_in), f_in the camera's focal length
// in pixels at the input size. A camera of any resolution and focal length
// gets depth_z = exp(y) * f_in / ref_focal (see docs/depth.md).
#pragma once

#include <memory>
#include <string>

#include "simslam/core/image.h"

namespace simslam {

class MonoDepthModel {
 public:
  // Loads and checks the model: a 1x3xHxW float input of fixed size, a
  // 1x1xHxW output, simslam's metadata (ref focal, preprocessing). InputError
  // "PATH: problem" when the file is missing, corrupt or not such a model.
  // `threads` is what cv::dnn uses (cv::setNumThreads is process-wide).
  MonoDepthModel(const std::string& path, int threads);
  ~MonoDepthModel();
  MonoDepthModel(const MonoDepthModel&) = delete;
  MonoDepthModel& operator=(const MonoDepthModel&) = delete;

  int input_width() const;
  int input_height() const;
  double ref_focal_px() const;  // the focal length (input pixels) the output is normalised to
  double max_depth_m() const;   // the training range: predictions beyond it are not trusted

  // The raw output y for an RGB image of exactly the input size, at the
  // input size.
  ImageF32 Forward(const ImageRgb8& rgb_input);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simslam
