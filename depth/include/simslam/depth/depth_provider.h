// Where the SLAM's depth comes from, behind one small interface created by
// name: `gt` and `sensor` pass the sequence's own depth channel through,
// `mono` predicts depth from the RGB alone with the shipped network.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "simslam/core/camera.h"
#include "simslam/core/image.h"

namespace simslam {

struct DepthProviderOptions {
  // mono: the ONNX model (tools/train_depth.py writes it; simslam ships
  // depth/models/fastdepth_sim.onnx). Required: a default path baked into
  // the binary would break the moment the binary is installed elsewhere.
  std::string model_path;
  // mono: cv::dnn threads. 2 = the cores of the machine the targets are
  // measured on; more only contend with the SLAM's own threads.
  int threads = 2;
  // mono: edge-aware refinement, a guided filter of the log depth with the
  // image as guide: the network's edges are blurred over a few input pixels
  // and upsampling widens them; the filter moves them back to the image's.
  bool refine = true;
  // mono: filter window radius in the network's input pixels (the blur it
  // removes lives there), scaled to the camera's resolution.
  double refine_radius_input_px = 1.5;
  // mono: guided filter regulariser on grey levels in [0, 1]: below ~0.03^2
  // of local grey variance the filter smooths instead of following the image,
  // so texture inside a surface does not print into its depth.
  double refine_eps = 1e-3;

  bool IsValid(std::string* why) const;
};

// How far a provider's depth can be trusted, in SlamOptions' form sigma(z) =
// sigma_m + sigma_growth (z - 0.4)^2, for a SLAM that weighs depth residuals.
struct DepthNoise {
  double sigma_m = 0.0;
  double sigma_growth = 0.0;
  // How far odometry on this depth may drift, for the loop closer's drift
  // check (loop.max_drift_m + max_drift_ratio * path, max_drift_deg_per_m).
  double drift_m = 0.0;
  double drift_ratio = 0.0;
  double drift_deg_per_m = 0.0;
};

class DepthProvider {
 public:
  virtual ~DepthProvider() = default;
  // The name it was created by (gt, sensor, mono).
  virtual const char* Name() const = 0;
  // Whether Depth() needs the depth channel the sequence holds for the frame
  // (gt and sensor do; mono reads only the RGB).
  virtual bool UsesSequenceDepth() const = 0;
  // The noise to weigh this depth with; none when the SLAM's own depth
  // sensor model applies (gt, sensor).
  virtual std::optional<DepthNoise> Noise() const { return std::nullopt; }
  // depth_z in metres at the camera's resolution, 0 = no valid depth.
  // `sequence_depth_z` is the sequence's depth of this frame (empty for
  // mono). InputError when an image does not match the camera.
  virtual ImageF32 Depth(const ImageRgb8& rgb, ImageF32 sequence_depth_z) = 0;
};

// "gt", "sensor" or "mono"; InputError (one line) for an unknown name, bad
// options, or a mono model that is missing, corrupt or of the wrong shape.
std::unique_ptr<DepthProvider> CreateDepthProvider(const std::string& name, const CameraModel& camera,
                                                   const DepthProviderOptions& options = {});

// Edge-aware smoothing (He et al., guided image filter) of a one-channel
// float image with the RGB's grey levels as guide; box filters of radius
// `radius_px`, regulariser `eps` on [0, 1] grey. Same size in and out.
ImageF32 GuidedFilter(const ImageRgb8& guide, const ImageF32& input, int radius_px, double eps);

}  // namespace simslam
