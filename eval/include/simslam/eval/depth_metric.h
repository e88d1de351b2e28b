// Depth-map accuracy (METRICS.md, depth metrics): AbsRel, SqRel, RMSE,
// RMSE_log, delta thresholds and the error near GT depth discontinuities.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "simslam/core/image.h"

namespace simslam {

struct DepthEvalOptions {
  // GT pixels count when 0 < depth <= max_depth_m; 10 m is the indoor cap
  // (NYU protocol), beyond the range of RGB-D sensors.
  double max_depth_m = 10.0;
  // 16-bit PNG units per metre (TUM's); EXR files hold metres.
  double png_scale = kTumDepthScale;
  // A GT discontinuity lies between 4-neighbours a, b when
  // |z_a - z_b| > edge_relative_jump * min(z_a, z_b): 10% separates object
  // boundaries from the slope of a wall seen at a grazing angle.
  double edge_relative_jump = 0.1;
  // Pixels within this many pixels (Chebyshev) of a discontinuity are edge pixels.
  int edge_radius_px = 2;

  bool IsValid(std::string* why) const;
};

// The METRICS.md depth metrics over a set of pixels, d = estimate, d* = GT.
struct DepthErrors {
  size_t n = 0;           // pixels with valid GT and a positive estimate
  double abs_rel = 0.0;   // mean |d - d*| / d*
  double sq_rel = 0.0;    // mean (d - d*)^2 / d*, metres
  double rmse = 0.0;      // sqrt(mean (d - d*)^2), metres
  double rmse_log = 0.0;  // sqrt(mean (ln d - ln d*)^2)
  double delta1 = 0.0;    // share with max(d/d*, d*/d) < 1.25
  double delta2 = 0.0;    // < 1.25^2
  double delta3 = 0.0;    // < 1.25^3
};

struct DepthEvalResult {
  size_t images = 0;
  // Valid GT pixels where the estimate is 0, negative or not finite: no
  // ratio or log exists, so they are counted here, not scored.
  size_t est_missing = 0;
  DepthErrors all;
  DepthErrors edges;                      // only the pixels near GT discontinuities
  std::vector<std::string> unmatched_gt;  // GT files with no estimate of the same name
};

// Edge pixels of a GT depth map (1 = within edge_radius_px of a discontinuity).
std::vector<uint8_t> DepthEdgeMask(const ImageF32& gt_m, const DepthEvalOptions& options);

// One pair of depth maps in metres; InputError when their sizes differ.
DepthEvalResult EvaluateDepthImages(const ImageF32& gt_m, const ImageF32& est_m,
                                    const DepthEvalOptions& options = {});

// Depth in metres from a 16-bit PNG (divided by png_scale) or an EXR.
ImageF32 ReadDepthMetres(const std::string& path, double png_scale);

// Every .png/.exr in gt_dir against the file with the same stem in est_dir
// (either may be a single file instead). Pixels are pooled over all images,
// each pixel weighing the same. InputError when nothing matches.
DepthEvalResult EvaluateDepthDirectories(const std::string& gt_dir, const std::string& est_dir,
                                         const DepthEvalOptions& options = {});

}  // namespace simslam
