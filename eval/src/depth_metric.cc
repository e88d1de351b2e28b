// Depth-map metrics (see depth_metric.h).
#include "simslam/eval/depth_metric.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>

#include "simslam/core/error.h"

namespace simslam {
namespace {

// Sums behind DepthErrors, merged in a fixed order so results do not depend
// on thread scheduling.
struct DepthSums {
  size_t n = 0;
  long double abs_rel = 0, sq_rel = 0, sq = 0, sq_log = 0;
  size_t under[3] = {0, 0, 0};

  void Add(double d, double d_gt) {
    const double diff = d - d_gt;
    ++n;
    abs_rel += std::abs(diff) / d_gt;
    sq_rel += diff * diff / d_gt;
    sq += diff * diff;
    const double log_diff = std::log(d) - std::log(d_gt);
    sq_log += log_diff * log_diff;
    const double ratio = std::max(d / d_gt, d_gt / d);
    if (ratio < 1.25) ++under[0];
    if (ratio < 1.25 * 1.25) ++under[1];
    if (ratio < 1.25 * 1.25 * 1.25) ++under[2];
  }
  void Merge(const DepthSums& o) {
    n += o.n;
    abs_rel += o.abs_rel;
    sq_rel += o.sq_rel;
    sq += o.sq;
    sq_log += o.sq_log;
    for (int k = 0; k < 3; ++k) under[k] += o.under[k];
  }
  DepthErrors Finish() const {
    DepthErrors e;
    e.n = n;
    if (n == 0) return e;
    const long double count = static_cast<long double>(n);
    e.abs_rel = static_cast<double>(abs_rel / count);
    e.sq_rel = static_cast<double>(sq_rel / count);
    e.rmse = static_cast<double>(std::sqrt(sq / count));
    e.rmse_log = static_cast<double>(std::sqrt(sq_log / count));
    e.delta1 = static_cast<double>(under[0] / count);
    e.delta2 = static_cast<double>(under[1] / count);
    e.delta3 = static_cast<double>(under[2] / count);
    return e;
  }
};

struct ImageSums {
  DepthSums all;
  DepthSums edges;
  size_t est_missing = 0;
};

ImageSums SumImage(const ImageF32& gt, const ImageF32& est, const DepthEvalOptions& options,
                   const std::string& name) {
  if (gt.width != est.width || gt.height != est.height || gt.channels != 1 || est.channels != 1) {
    throw InputError(name + ": estimate is " + std::to_string(est.width) + "x" + std::to_string(est.height) +
                     ", ground truth " + std::to_string(gt.width) + "x" + std::to_string(gt.height) +
                     "; resize the estimate to the GT resolution");
  }
  const std::vector<uint8_t> edges = DepthEdgeMask(gt, options);
  ImageSums sums;
  for (size_t i = 0; i < gt.data.size(); ++i) {
    const double d_gt = gt.data[i];
    if (!(d_gt > 0.0 && d_gt <= options.max_depth_m)) continue;
    const double d = est.data[i];
    if (!(d > 0.0) || !std::isfinite(d)) {
      ++sums.est_missing;
      continue;
    }
    sums.all.Add(d, d_gt);
    if (edges[i]) sums.edges.Add(d, d_gt);
  }
  return sums;
}

bool IsDepthFile(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".exr";
}

// Depth files of a directory by stem, or the one file given.
std::map<std::string, std::string> ListDepthFiles(const std::string& path) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) {
    files[std::filesystem::path(path).stem().string()] = path;
    return files;
  }
  if (!std::filesystem::is_directory(path, ec)) throw InputError(path + ": no such depth file or directory");
  for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
    if (entry.is_regular_file() && IsDepthFile(entry.path()))
      files[entry.path().stem().string()] = entry.path().string();
  }
  if (ec) throw InputError(path + ": cannot list directory: " + ec.message());
  return files;
}

}  // namespace

bool DepthEvalOptions::IsValid(std::string* why) const {
  if (!(max_depth_m > 0.0)) {
    *why = "max depth must be > 0";
    return false;
  }
  if (!(png_scale > 0.0) || !std::isfinite(png_scale)) {
    *why = "PNG depth scale must be > 0";
    return false;
  }
  if (!(edge_relative_jump > 0.0)) {
    *why = "edge jump threshold must be > 0";
    return false;
  }
  if (edge_radius_px < 0) {
    *why = "edge radius must be >= 0";
    return false;
  }
  return true;
}

std::vector<uint8_t> DepthEdgeMask(const ImageF32& gt, const DepthEvalOptions& options) {
  const int w = gt.width;
  const int h = gt.height;
  std::vector<uint8_t> jump(static_cast<size_t>(w) * h, 0);
  const auto is_jump = [&](float a, float b) {
    return a > 0.0f && b > 0.0f && std::abs(a - b) > options.edge_relative_jump * std::min(a, b);
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float z = gt.at(x, y);
      const size_t i = static_cast<size_t>(y) * w + x;
      if (x + 1 < w && is_jump(z, gt.at(x + 1, y))) jump[i] = jump[i + 1] = 1;
      if (y + 1 < h && is_jump(z, gt.at(x, y + 1))) jump[i] = jump[i + w] = 1;
    }
  }
  // Square dilation as two separable max passes.
  const int r = options.edge_radius_px;
  std::vector<uint8_t> rows(jump.size(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!jump[static_cast<size_t>(y) * w + x]) continue;
      for (int dx = std::max(0, x - r); dx <= std::min(w - 1, x + r); ++dx)
        rows[static_cast<size_t>(y) * w + dx] = 1;
    }
  }
  std::vector<uint8_t> mask(jump.size(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!rows[static_cast<size_t>(y) * w + x]) continue;
      for (int dy = std::max(0, y - r); dy <= std::min(h - 1, y + r); ++dy)
        mask[static_cast<size_t>(dy) * w + x] = 1;
    }
  }
  return mask;
}

DepthEvalResult EvaluateDepthImages(const ImageF32& gt_m, const ImageF32& est_m,
                                    const DepthEvalOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("depth evaluation: " + why);
  const ImageSums sums = SumImage(gt_m, est_m, options, "depth evaluation");
  DepthEvalResult result;
  result.images = 1;
  result.est_missing = sums.est_missing;
  result.all = sums.all.Finish();
  result.edges = sums.edges.Finish();
  return result;
}

ImageF32 ReadDepthMetres(const std::string& path, double png_scale) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".png") return DecodeDepth(ReadImageU16(path), png_scale);
  if (ext == ".exr") return ReadImageF32(path, 1);
  throw InputError(path + ": depth must be a 16-bit .png or a float .exr");
}

DepthEvalResult EvaluateDepthDirectories(const std::string& gt_dir, const std::string& est_dir,
                                         const DepthEvalOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("depth evaluation: " + why);
  const std::map<std::string, std::string> gt_files = ListDepthFiles(gt_dir);
  const std::map<std::string, std::string> est_files = ListDepthFiles(est_dir);
  // Two files name their pair themselves; directories pair by stem.
  std::error_code ec;
  const bool single =
      std::filesystem::is_regular_file(gt_dir, ec) && std::filesystem::is_regular_file(est_dir, ec);
  DepthEvalResult result;
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& [stem, gt_path] : gt_files) {
    const auto it = single ? est_files.begin() : est_files.find(stem);
    if (it == est_files.end()) {
      result.unmatched_gt.push_back(gt_path);
    } else {
      pairs.emplace_back(gt_path, it->second);
    }
  }
  if (pairs.empty()) {
    throw InputError(est_dir + ": no depth file matches one in " + gt_dir + " by name (.png x" +
                     std::to_string(static_cast<int>(options.png_scale)) + " or .exr)");
  }
  std::vector<ImageSums> per_image(pairs.size());
  tbb::parallel_for(size_t{0}, pairs.size(), [&](size_t k) {
    per_image[k] = SumImage(ReadDepthMetres(pairs[k].first, options.png_scale),
                            ReadDepthMetres(pairs[k].second, options.png_scale), options, pairs[k].second);
  });
  ImageSums total;
  for (const ImageSums& s : per_image) {
    total.all.Merge(s.all);
    total.edges.Merge(s.edges);
    total.est_missing += s.est_missing;
  }
  result.images = pairs.size();
  result.est_missing = total.est_missing;
  result.all = total.all.Finish();
  result.edges = total.edges.Finish();
  return result;
}

}  // namespace simslam
