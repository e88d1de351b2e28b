// Nearest-neighbour map accuracy and floor removal (see map_metric.h).
#include "simslam/eval/map_metric.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nanoflann.hpp>
#include <tuple>

#include "morton.h"
#include "simslam/core/error.h"
#include "simslam/core/rng.h"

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

double SurfaceSpacing(const std::vector<Eigen::Vector3f>& points, size_t max_samples) {
  constexpr size_t kNeighbor = 8;    // 4 edge + 4 diagonal neighbours on a square grid
  constexpr size_t kDuplicates = 4;  // coincident copies looked past (merged voxel maps, repeated vertices)
  if (points.size() <= kNeighbor || max_samples == 0) return 0.0;
  const CloudAdaptor adaptor{&points};
  KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  const size_t stride = std::max<size_t>(1, points.size() / max_samples);
  const size_t count = (points.size() + stride - 1) / stride;
  std::vector<double> spacing(count, 0.0);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, count, kQueryGrain), [&](const tbb::blocked_range<size_t>& r) {
        constexpr size_t kSearch = kNeighbor + kDuplicates + 1;  // + the point itself
        uint32_t index[kSearch];
        float distance_sq[kSearch];
        for (size_t k = r.begin(); k != r.end(); ++k) {
          const size_t found = tree.knnSearch(points[k * stride].data(), kSearch, index, distance_sq);
          size_t distinct = 0;
          for (size_t j = 0; j < found; ++j) {
            if (distance_sq[j] > 0.0f && ++distinct == kNeighbor) {
              spacing[k] = std::sqrt(static_cast<double>(distance_sq[j]) / 2.0);
              break;
            }
          }
        }
      });
  std::erase(spacing, 0.0);
  if (spacing.empty()) return 0.0;
  const auto middle = spacing.begin() + static_cast<std::ptrdiff_t>(spacing.size() / 2);
  std::nth_element(spacing.begin(), middle, spacing.end());
  return *middle;
}

std::vector<Eigen::Vector3f> EstimateNormals(const std::vector<Eigen::Vector3f>& points, int neighbors) {
  SIMSLAM_CHECK(neighbors >= 3);
  std::vector<Eigen::Vector3f> normals(points.size(), Eigen::Vector3f::Zero());
  if (points.size() < 3) return normals;
  const CloudAdaptor adaptor{&points};
  KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  const size_t k_max = std::min<size_t>(static_cast<size_t>(neighbors), points.size());
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, points.size(), kQueryGrain), [&](const tbb::blocked_range<size_t>& r) {
        std::vector<uint32_t> index(k_max);
        std::vector<float> distance_sq(k_max);
        for (size_t i = r.begin(); i != r.end(); ++i) {
          const size_t found = tree.knnSearch(points[i].data(), k_max, index.data(), distance_sq.data());
          if (found < 3) continue;
          Eigen::Vector3d mean = Eigen::Vector3d::Zero();
          for (size_t j = 0; j < found; ++j) mean += points[index[j]].cast<double>();
          mean /= static_cast<double>(found);
          Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
          for (size_t j = 0; j < found; ++j) {
            const Eigen::Vector3d d = points[index[j]].cast<double>() - mean;
            covariance += d * d.transpose();
          }
          const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
          const Eigen::Vector3d eigenvalues = solver.eigenvalues();
          // A line or a point has no plane: the two smallest
          // eigenvalues are both ~0.
          if (!(eigenvalues[1] > 1e-6 * eigenvalues[2])) continue;
          normals[i] = solver.eigenvectors().col(0).cast<float>();
        }
      });
  return normals;
}

bool FloorOptions::IsValid(std::string* why) const {
  if (!(band_m >= 0.0) || !std::isfinite(band_m)) {
    *why = "floor band must be >= 0";
    return false;
  }
  if (!(max_tilt_rad >= 0.0 && max_tilt_rad < 1.5)) {
    *why = "floor max tilt must be in [0, 1.5) rad";
    return false;
  }
  if (!(inlier_distance_m > 0.0) || !std::isfinite(inlier_distance_m)) {
    *why = "floor inlier distance must be > 0";
    return false;
  }
  if (!(min_support > 0.0 && min_support <= 1.0)) {
    *why = "floor support must be in (0, 1]";
    return false;
  }
  if (iterations < 1 || max_planes < 1) {
    *why = "floor RANSAC iterations and planes must be >= 1";
    return false;
  }
  return true;
}

bool MapEvalOptions::IsValid(std::string* why) const {
  if (floor_z && !std::isfinite(*floor_z)) {
    *why = "floor_z must be finite";
    return false;
  }
  return floor.IsValid(why);
}

const char* FloorRuleName(FloorRule rule) {
  switch (rule) {
    case FloorRule::kNone:
      return "none";
    case FloorRule::kDataset:
      return "dataset floor_z";
    case FloorRule::kRansac:
      return "lowest RANSAC plane of the GT";
  }
  return "?";
}

namespace {

// Points counted per RANSAC hypothesis: a fixed-stride subset keeps a 1M
// point cloud's search at ~0.1 s while a 5 % plane still has 5000 samples.
constexpr size_t kRansacSamples = 100000;

}  // namespace

std::optional<FloorPlane> DetectFloorPlane(const std::vector<Eigen::Vector3f>& points,
                                           const FloorOptions& options, double max_floor_z) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("floor detection: " + why);
  const size_t stride = std::max<size_t>(1, points.size() / kRansacSamples);
  std::vector<Eigen::Vector3d> rest;
  for (size_t i = 0; i < points.size(); i += stride) rest.push_back(points[i].cast<double>());
  if (rest.size() < 3) return std::nullopt;
  const double total = static_cast<double>(rest.size());
  const double min_cos = std::cos(options.max_tilt_rad);
  Rng rng(options.seed);
  std::optional<FloorPlane> lowest;
  double lowest_z = std::numeric_limits<double>::infinity();
  for (int plane = 0; plane < options.max_planes && rest.size() >= 3; ++plane) {
    FloorPlane best;
    size_t best_count = 0;
    const int64_t last = static_cast<int64_t>(rest.size()) - 1;
    for (int it = 0; it < options.iterations; ++it) {
      const Eigen::Vector3d& a = rest[static_cast<size_t>(rng.UniformInt(0, last))];
      const Eigen::Vector3d& b = rest[static_cast<size_t>(rng.UniformInt(0, last))];
      const Eigen::Vector3d& c = rest[static_cast<size_t>(rng.UniformInt(0, last))];
      Eigen::Vector3d normal = (b - a).cross(c - a);
      if (!(normal.norm() > 0.0)) continue;
      normal.normalize();
      if (normal.z() < 0.0) normal = -normal;
      if (normal.z() < min_cos) continue;  // not horizontal: no floor, and not worth counting
      const double offset = -normal.dot(a);
      size_t count = 0;
      for (const Eigen::Vector3d& p : rest)
        count += std::abs(normal.dot(p) + offset) <= options.inlier_distance_m;
      if (count > best_count) {
        best_count = count;
        best.normal = normal;
        best.offset = offset;
      }
    }
    if (best_count == 0) break;
    best.support = static_cast<double>(best_count) / total;
    if (best.support < options.min_support) break;  // the planes left are all smaller
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> outliers;
    for (const Eigen::Vector3d& p : rest) {
      if (std::abs(best.Height(p.cast<float>())) <= options.inlier_distance_m) {
        centre += p;
      } else {
        outliers.push_back(p);
      }
    }
    centre /= static_cast<double>(best_count);
    if (centre.z() <= max_floor_z && centre.z() < lowest_z) {
      lowest_z = centre.z();
      lowest = best;
    }
    rest = std::move(outliers);
  }
  return lowest;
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

  // The floor is the ground truth's, for both clouds (they share the GT
  // world after alignment): a map's own lowest dense slice can be its ceiling.
  if (options.floor_z) {
    result.floor_rule = FloorRule::kDataset;
    result.floor.offset = -*options.floor_z;
  } else if (const std::optional<FloorPlane> plane =
                 DetectFloorPlane(gt, options.floor, options.max_floor_z)) {
    result.floor_rule = FloorRule::kRansac;
    result.floor = *plane;
  } else {
    result.note = "no floor found in the ground truth (no horizontal plane below the cameras holds " +
                  std::to_string(static_cast<int>(100 * options.floor.min_support)) + " % of its points)";
    return result;
  }
  const auto above_floor = [&](const std::vector<Eigen::Vector3f>& cloud) {
    std::vector<Eigen::Vector3f> kept;
    kept.reserve(cloud.size());
    for (const Eigen::Vector3f& p : cloud) {
      if (std::abs(result.floor.Height(p)) > options.floor.band_m) kept.push_back(p);
    }
    return kept;
  };
  const std::vector<Eigen::Vector3f> gt_rest = above_floor(gt);
  const std::vector<Eigen::Vector3f> est_rest = above_floor(est);
  result.gt_points_no_floor = gt_rest.size();
  result.est_points_no_floor = est_rest.size();
  for (const auto& [name, all, kept] : {std::tuple{"ground truth", gt.size(), gt_rest.size()},
                                        std::tuple{"estimate", est.size(), est_rest.size()}}) {
    const double removed = 1.0 - static_cast<double>(kept) / static_cast<double>(all);
    if (removed < 0.01 || removed > 0.60) {
      char line[200];
      std::snprintf(line, sizeof line, "the floor cut (%s) removed %.1f %% of the %s's points",
                    FloorRuleName(result.floor_rule), 100.0 * removed, name);
      result.warnings.push_back(line);
    }
  }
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
