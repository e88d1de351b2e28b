// Loading, checking and running the monocular depth network (see
// mono_depth_model.h) through cv::dnn.
#include "simslam/depth/mono_depth_model.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <sstream>

#include "onnx_info.h"
#include "simslam/core/error.h"

namespace simslam {
namespace {

// What tools/train_depth.py writes; a model with other values was trained
// for another pipeline and its numbers would be silently wrong here.
constexpr const char* kSchemaKey = "simslam.depth_schema";
constexpr const char* kSchema = "1";
constexpr const char* kPreprocess = "rgb/255-0.5";
constexpr const char* kOutput = "ln(depth_z*ref_focal/f_in)";
// The encoder halves the image four times; other sizes do not round-trip.
constexpr int kStride = 16;

std::string ReadModelBytes(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path + ": no such model file");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in) throw InputError(path + ": cannot read the model file");
  return bytes.str();
}

double MetadataNumber(const OnnxInfo& info, const std::string& key, const std::string& path) {
  const auto it = info.metadata.find(key);
  if (it == info.metadata.end()) throw InputError(path + ": model metadata lacks " + key);
  try {
    size_t used = 0;
    const double value = std::stod(it->second, &used);
    if (used == it->second.size() && std::isfinite(value) && value > 0.0) return value;
  } catch (const std::exception&) {
  }
  throw InputError(path + ": model metadata " + key + " = '" + it->second + "' is not a positive number");
}

void RequireMetadata(const OnnxInfo& info, const std::string& key, const std::string& expected,
                     const std::string& path) {
  const auto it = info.metadata.find(key);
  const std::string got = it == info.metadata.end() ? "(missing)" : it->second;
  if (got != expected) {
    throw InputError(path + ": model metadata " + key + " is " + got + ", simslam needs " + expected);
  }
}

}  // namespace

struct MonoDepthModel::Impl {
  cv::dnn::Net net;
  int width = 0;
  int height = 0;
  double ref_focal_px = 0.0;
  double max_depth_m = 0.0;
};

MonoDepthModel::MonoDepthModel(const std::string& path, int threads) : impl_(std::make_unique<Impl>()) {
  const std::string bytes = ReadModelBytes(path);
  const OnnxInfo info = ParseOnnxInfo(bytes, path);
  if (info.inputs.size() != 1) {
    throw InputError(path + ": the model has " + std::to_string(info.inputs.size()) +
                     " inputs, a depth network has one (the RGB image)");
  }
  const std::vector<int64_t>& dims = info.inputs[0].dims;
  const auto shape_text = [&dims] {
    std::string text;
    for (int64_t d : dims) text += (text.empty() ? "" : "x") + (d < 0 ? std::string("?") : std::to_string(d));
    return text;
  };
  if (dims.size() != 4 || dims[0] != 1 || dims[1] != 3 || dims[2] < kStride || dims[3] < kStride ||
      dims[2] % kStride != 0 || dims[3] % kStride != 0) {
    throw InputError(path + ": model input is " + shape_text() +
                     ", simslam needs a fixed 1x3xHxW RGB input (H, W multiples of 16)");
  }
  impl_->height = static_cast<int>(dims[2]);
  impl_->width = static_cast<int>(dims[3]);
  RequireMetadata(info, kSchemaKey, kSchema, path);
  RequireMetadata(info, "simslam.preprocess", kPreprocess, path);
  RequireMetadata(info, "simslam.output", kOutput, path);
  impl_->ref_focal_px = MetadataNumber(info, "simslam.ref_focal_px", path);
  impl_->max_depth_m = MetadataNumber(info, "simslam.max_depth_m", path);

  cv::setNumThreads(threads);
  try {
    impl_->net = cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
  } catch (const cv::Exception& e) {
    throw InputError(path + ": OpenCV cannot load the model: " + e.err);
  }
  if (impl_->net.empty()) throw InputError(path + ": OpenCV loaded an empty network");
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  // One pass now, so a model whose layers do not fit its declared input
  // fails here with its name, not in the middle of a run.
  const ImageF32 probe = Forward(ImageRgb8(impl_->width, impl_->height, 3));
  (void)probe;
}

MonoDepthModel::~MonoDepthModel() = default;

int MonoDepthModel::input_width() const { return impl_->width; }
int MonoDepthModel::input_height() const { return impl_->height; }
double MonoDepthModel::ref_focal_px() const { return impl_->ref_focal_px; }
double MonoDepthModel::max_depth_m() const { return impl_->max_depth_m; }

ImageF32 MonoDepthModel::Forward(const ImageRgb8& rgb_input) {
  SIMSLAM_CHECK(rgb_input.width == impl_->width && rgb_input.height == impl_->height &&
                rgb_input.channels == 3);
  const int w = impl_->width, h = impl_->height;
  const int blob_shape[] = {1, 3, h, w};
  cv::Mat blob(4, blob_shape, CV_32F);
  float* planes = blob.ptr<float>();
  const size_t plane = static_cast<size_t>(w) * h;
  for (size_t i = 0; i < plane; ++i) {
    for (int c = 0; c < 3; ++c) planes[c * plane + i] = rgb_input.data[i * 3 + c] / 255.0f - 0.5f;
  }
  cv::Mat out;
  try {
    impl_->net.setInput(blob);
    out = impl_->net.forward();
  } catch (const cv::Exception& e) {
    throw InputError("depth model: inference failed: " + e.err);
  }
  if (out.dims != 4 || out.size[0] != 1 || out.size[1] != 1 || out.size[2] != h || out.size[3] != w ||
      out.type() != CV_32F) {
    throw InputError("depth model: output is not 1x1x" + std::to_string(h) + "x" + std::to_string(w) +
                     " float (the input's size)");
  }
  ImageF32 y(w, h, 1);
  std::copy(out.ptr<float>(), out.ptr<float>() + plane, y.data.begin());
  return y;
}

}  // namespace simslam
