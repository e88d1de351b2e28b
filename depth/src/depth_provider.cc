// The depth providers: the sequence's depth passed through (gt, sensor) and
// the monocular network (mono), with the guided filter that refines it.
#include "simslam/depth/depth_provider.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "simslam/core/cv_view.h"
#include "simslam/core/error.h"
#include "simslam/depth/mono_depth_model.h"

namespace simslam {
namespace {

std::string SizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

void CheckSize(const char* what, int w, int h, const CameraModel& camera) {
  if (w != camera.width || h != camera.height) {
    throw InputError(std::string(what) + " is " + SizeText(w, h) + ", the camera is " +
                     SizeText(camera.width, camera.height));
  }
}

// The guided filter's work images, kept between frames: glibc hands
// megabyte buffers back to the kernel on free, and faulting fresh pages in
// every frame cost 10x the filter itself (40 ms instead of 4 at 640x480).
struct GuidedFilterBuffers {
  cv::Mat grey8, grey, mean_i, mean_p, corr_ii, corr_ip, product, a, b, mean_a, mean_b;
};

void GuidedFilterInto(const ImageRgb8& guide, const ImageF32& input, int radius_px, double eps,
                      GuidedFilterBuffers& w, ImageF32* out) {
  SIMSLAM_CHECK(guide.width == input.width && guide.height == input.height && input.channels == 1);
  const cv::Size size(input.width, input.height);
  cv::cvtColor(CvView(guide), w.grey8, cv::COLOR_RGB2GRAY);
  w.grey8.convertTo(w.grey, CV_32F, 1.0 / 255.0);
  const cv::Mat p = CvView(input);
  // Normalised box means over (2r+1)^2 windows, replicated at the border;
  // the per-pixel algebra in one loop each for a, b and q.
  const cv::Size window(2 * radius_px + 1, 2 * radius_px + 1);
  auto mean = [&window](const cv::Mat& m, cv::Mat& result) {
    cv::boxFilter(m, result, -1, window, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  };
  mean(w.grey, w.mean_i);
  mean(p, w.mean_p);
  cv::multiply(w.grey, w.grey, w.product);
  mean(w.product, w.corr_ii);
  cv::multiply(w.grey, p, w.product);
  mean(w.product, w.corr_ip);
  w.a.create(size, CV_32F);
  w.b.create(size, CV_32F);
  const auto n = static_cast<size_t>(size.area());
  const float* mi = w.mean_i.ptr<float>();
  const float* mp = w.mean_p.ptr<float>();
  const float* cii = w.corr_ii.ptr<float>();
  const float* cip = w.corr_ip.ptr<float>();
  float* pa = w.a.ptr<float>();
  float* pb = w.b.ptr<float>();
  const auto e = static_cast<float>(eps);
  for (size_t i = 0; i < n; ++i) {
    pa[i] = (cip[i] - mi[i] * mp[i]) / (cii[i] - mi[i] * mi[i] + e);
    pb[i] = mp[i] - pa[i] * mi[i];
  }
  mean(w.a, w.mean_a);
  mean(w.b, w.mean_b);
  if (out->width != input.width || out->height != input.height || out->channels != 1) {
    *out = ImageF32(input.width, input.height, 1);
  }
  const float* ma = w.mean_a.ptr<float>();
  const float* mb = w.mean_b.ptr<float>();
  const float* g = w.grey.ptr<float>();
  for (size_t i = 0; i < n; ++i) out->data[i] = ma[i] * g[i] + mb[i];
}

// gt and sensor: which channel is read is the sequence reader's business;
// the provider only checks what it is handed.
class SequenceDepthProvider : public DepthProvider {
 public:
  SequenceDepthProvider(const char* name, const CameraModel& camera) : name_(name), camera_(camera) {}
  const char* Name() const override { return name_; }
  bool UsesSequenceDepth() const override { return true; }
  ImageF32 Depth(const ImageRgb8& rgb, ImageF32 sequence_depth_z) override {
    CheckSize("the RGB image", rgb.width, rgb.height, camera_);
    CheckSize("the depth image", sequence_depth_z.width, sequence_depth_z.height, camera_);
    return sequence_depth_z;
  }

 private:
  const char* name_;
  CameraModel camera_;
};

class MonoDepthProvider : public DepthProvider {
 public:
  MonoDepthProvider(const CameraModel& camera, const DepthProviderOptions& options)
      : camera_(camera), options_(options), model_(options.model_path, options.threads) {
    // The rule of docs/depth.md: the focal length the network sees is the
    // camera's scaled to the input size (geometric mean when the resize
    // is not uniform or the pixels are not square).
    const double fx_in = camera.fx * model_.input_width() / camera.width;
    const double fy_in = camera.fy * model_.input_height() / camera.height;
    depth_per_unit_ = std::sqrt(fx_in * fy_in) / model_.ref_focal_px();
    radius_px_ = std::max(1, static_cast<int>(std::lround(options.refine_radius_input_px * camera.width /
                                                          model_.input_width())));
  }
  const char* Name() const override { return "mono"; }
  bool UsesSequenceDepth() const override { return false; }
  // The network errs by ~8-10 % of depth (held-out AbsRel), not by a depth
  // sensor's millimetres. With the sensor's sigma, bundle adjustment trusted
  // the network's depth over the image and the demo sequence tracked 41 % of
  // its frames; with these, all. Odometry on it drifts by decimetres over a
  // room, not by a sensor's 1 %: with the sensor's loop drift limits every
  // loop of the held-out icl-like sequence was refused (docs/depth.md).
  std::optional<DepthNoise> Noise() const override { return DepthNoise{0.05, 0.03, 0.3, 0.25, 3.0}; }

  ImageF32 Depth(const ImageRgb8& rgb, ImageF32 /*sequence_depth_z*/) override {
    CheckSize("the RGB image", rgb.width, rgb.height, camera_);
    const int w = model_.input_width(), h = model_.input_height();
    ImageRgb8 input(w, h, 3);
    // INTER_AREA as in training (tools/train_depth.py).
    cv::resize(CvView(rgb), CvView(input), cv::Size(w, h), 0, 0, cv::INTER_AREA);
    const ImageF32 y = model_.Forward(input);

    // Upsample and refine the log depth: relative errors and edges are what
    // matter, and the log keeps the filter from mixing near and far linearly.
    ImageF32 log_depth(rgb.width, rgb.height, 1);
    cv::resize(CvView(y), CvView(log_depth), cv::Size(rgb.width, rgb.height), 0, 0, cv::INTER_LINEAR);
    if (options_.refine) {
      GuidedFilterInto(rgb, log_depth, radius_px_, options_.refine_eps, filter_buffers_, &refined_);
      std::swap(log_depth, refined_);
    }

    const float max_depth = static_cast<float>(model_.max_depth_m());
    const float scale = static_cast<float>(depth_per_unit_);
    for (float& v : log_depth.data) {
      const float d = std::exp(v) * scale;
      v = std::isfinite(d) && d <= max_depth ? d : 0.0f;
    }
    return log_depth;
  }

 private:
  CameraModel camera_;
  DepthProviderOptions options_;
  MonoDepthModel model_;
  double depth_per_unit_ = 1.0;  // exp(y) -> metres for this camera
  int radius_px_ = 1;
  GuidedFilterBuffers filter_buffers_;
  ImageF32 refined_;  // the filter's output, swapped with the frame's buffer
};

}  // namespace

bool DepthProviderOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (threads < 1) return fail("threads must be >= 1");
  if (!(refine_radius_input_px > 0.0)) return fail("refine_radius_input_px must be > 0");
  if (!(refine_eps > 0.0)) return fail("refine_eps must be > 0");
  return true;
}

std::unique_ptr<DepthProvider> CreateDepthProvider(const std::string& name, const CameraModel& camera,
                                                   const DepthProviderOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("depth provider options: " + why);
  if (name == "gt") return std::make_unique<SequenceDepthProvider>("gt", camera);
  if (name == "sensor") return std::make_unique<SequenceDepthProvider>("sensor", camera);
  if (name == "mono") {
    if (options.model_path.empty()) {
      throw InputError(
          "--depth mono: needs --depth-model PATH (simslam ships depth/models/fastdepth_sim.onnx)");
    }
    return std::make_unique<MonoDepthProvider>(camera, options);
  }
  throw InputError("depth source: unknown '" + name + "' (gt, sensor or mono)");
}

ImageF32 GuidedFilter(const ImageRgb8& guide, const ImageF32& input, int radius_px, double eps) {
  GuidedFilterBuffers buffers;
  ImageF32 out;
  GuidedFilterInto(guide, input, radius_px, eps, buffers, &out);
  return out;
}

}  // namespace simslam
