// Nearest-neighbour map accuracy and floor removal (see map_metric.h).
#include "simslam/eval/map_metric.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>

#include "morton.h"
#include "simslam/core/error.h"

namespace simslam {
namespace {

// nanoflann's dataset interface over a point vector.
struct CloudAdaptor {
  const std::vector<Eigen::Vector3f>* points;
  size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(size_t index, size_t dim) const { return (*points)[index][static_cast<int>(dim)]; }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox&) const {
    return false;  // let nanoflann compute it
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>,
                                                   CloudAdaptor, 3, uint32_t>;

// Leaf size trading build time against query time: 8 to 64 were within
// noise of each other on 1M-point clouds (eval_bench); 16 is in the middle.
constexpr size_t kLeafSize = 16;
// Queries per TBB task: large enough to amortise scheduling.
constexpr size_t kQueryGrain = 4096;

// Walking tree and queries in Morton order keeps consecutive searches in
// cache: measured 6x faster than file order on 1M-point clouds (eval_bench),
// for the cost of one sort.
std::vector<Eigen::Vector3f> InMortonOrder(const std::vector<Eigen::Vector3f>& points) {
  const std::vector<uint32_t> order = MortonOrder(points);
  std::vector<Eigen::Vector3f> sorted(points.size());
  for (size_t i = 0; i < order.size(); ++i) sorted[i] = points[order[i]];
  return sorted;
}

}  // namespace

struct NearestNeighborIndex::Impl {
  explicit Impl(const std::vector<Eigen::Vector3f>& cloud)
      : points(InMortonOrder(cloud)),
        adaptor{&points},
        tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize)) {}
  std::vector<Eigen::Vector3f> points;
  CloudAdaptor adaptor;
  KdTree tree;
};

NearestNeighborIndex::NearestNeighborIndex(const std::vector<Eigen::Vector3f>& points) {
  SIMSLAM_CHECK(points.size() < (size_t{1} << 32));
  impl_ = std::make_unique<Impl>(points);
}

NearestNeighborIndex::~NearestNeighborIndex() = default;

size_t NearestNeighborIndex::size() const { return impl_->points.size(); }

std::vector<double> NearestNeighborIndex::Distances(const std::vector<Eigen::Vector3f>& queries) const {
  SIMSLAM_CHECK(!impl_->points.empty());
  SIMSLAM_CHECK(queries.size() < (size_t{1} << 32));
  std::vector<double> distances(queries.size());
  const std::vector<uint32_t> order = MortonOrder(queries);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, queries.size(), kQueryGrain), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k != r.end(); ++k) {
          const size_t i = order[k];
          uint32_t index = 0;
          float distance_sq = 0.0f;
          impl_->tree.knnSearch(queries[i].data(), 1, &index, &distance_sq);
          // Recomputed in double: the tree's float distance loses digits for
          // near-coincident points, and self-comparison must give exactly 0.
          distances[i] = (queries[i].cast<double>() - impl_->points[index].cast<double>()).norm();
        }
      });
  return distances;
}

bool FloorOptions::IsValid(std::string* why) const {
  if (!(bin_size_m > 0.0) || !std::isfinite(bin_size_m)) {
    *why = "floor bin size must be > 0";
    return false;
  }
  if (!(min_bin_fraction > 0.0 && min_bin_fraction <= 1.0)) {
    *why = "floor bin fraction must be in (0, 1]";
    return false;
  }
  if (!(band_m >= 0.0) || !std::isfinite(band_m)) {
    *why = "floor band must be >= 0";
    return false;
  }
  return true;
}

bool MapEvalOptions::IsValid(std::string* why) const { return floor.IsValid(why); }

std::optional<double> DetectFloorZ(const std::vector<Eigen::Vector3f>& points, const FloorOptions& options) {
  if (points.empty()) return std::nullopt;
  // Sorting instead of a dense histogram: one stray point far below the room
  // must not make the histogram huge.
  std::vector<float> z(points.size());
  for (size_t i = 0; i < points.size(); ++i) z[i] = points[i].z();
  tbb::parallel_sort(z.begin(), z.end());
  const double z_min = z.front();
  const double needed = options.min_bin_fraction * static_cast<double>(z.size());
  size_t begin = 0;
  while (begin < z.size()) {
    const double bin = std::floor((z[begin] - z_min) / options.bin_size_m);
    const double bin_top = z_min + (bin + 1.0) * options.bin_size_m;
    const size_t end = static_cast<size_t>(std::lower_bound(z.begin() + static_cast<std::ptrdiff_t>(begin),
                                                            z.end(), static_cast<float>(bin_top)) -
                                           z.begin());
    // Float rounding at the bin edge must still make progress.
    const size_t stop = std::max(end, begin + 1);
    if (static_cast<double>(stop - begin) >= needed) return z_min + bin * options.bin_size_m;
    begin = stop;
  }
  return std::nullopt;
}

std::vector<Eigen::Vector3f> PointsAbove(const std::vector<Eigen::Vector3f>& points, double z_min) {
  std::vector<Eigen::Vector3f> kept;
  kept.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    if (p.z() >= z_min) kept.push_back(p);
  }
  return kept;
}

MapEvalResult EvaluateMap(const std::vector<Eigen::Vector3f>& gt, const std::vector<Eigen::Vector3f>& est,
                          const MapEvalOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("map evaluation: " + why);
  if (gt.empty()) throw InputError("map evaluation: the ground-truth cloud is empty");
  if (est.empty()) throw InputError("map evaluation: the estimated cloud is empty");
  for (const auto* cloud : {&gt, &est}) {
    const bool finite =
        std::all_of(cloud->begin(), cloud->end(), [](const Eigen::Vector3f& p) { return p.allFinite(); });
    if (!finite)
      throw InputError(std::string("map evaluation: the ") + (cloud == &gt ? "ground-truth" : "estimated") +
                       " cloud has non-finite points");
  }
  MapEvalResult result;
  result.gt_points = gt.size();
  result.est_points = est.size();
  result.ame_nn = ComputeErrorStatistics(NearestNeighborIndex(gt).Distances(est));
  if (!options.without_floor) return result;

  const std::optional<double> gt_floor = DetectFloorZ(gt, options.floor);
  if (!gt_floor) {
    result.note = "no floor found in the ground truth (no z-slice holds the floor fraction of its points)";
    return result;
  }
  const std::optional<double> est_floor = DetectFloorZ(est, options.floor);
  result.gt_floor_z = *gt_floor;
  result.est_floor_z = est_floor.value_or(*gt_floor);
  result.est_floor_from_gt = !est_floor.has_value();
  const std::vector<Eigen::Vector3f> gt_rest = PointsAbove(gt, result.gt_floor_z + options.floor.band_m);
  const std::vector<Eigen::Vector3f> est_rest = PointsAbove(est, result.est_floor_z + options.floor.band_m);
  result.gt_points_no_floor = gt_rest.size();
  result.est_points_no_floor = est_rest.size();
  if (gt_rest.empty() || est_rest.empty()) {
    result.note =
        std::string("nothing left above the floor in the ") + (gt_rest.empty() ? "ground truth" : "estimate");
    return result;
  }
  result.floor_removed = true;
  result.ame_nn_no_floor = ComputeErrorStatistics(NearestNeighborIndex(gt_rest).Distances(est_rest));
  return result;
}

}  // namespace simslam
