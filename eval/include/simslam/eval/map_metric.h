// Map accuracy by nearest neighbours (METRICS.md 5): AME_nn of an estimated
// cloud against the GT cloud, with and without the floor.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "simslam/eval/statistics.h"

namespace simslam {

// A KD-tree (nanoflann) over a cloud, answering nearest-neighbour distances
// in parallel (TBB). The cloud is copied in Morton order (cache locality);
// heavy state behind pimpl.
class NearestNeighborIndex {
 public:
  explicit NearestNeighborIndex(const std::vector<Eigen::Vector3f>& points);
  ~NearestNeighborIndex();
  NearestNeighborIndex(const NearestNeighborIndex&) = delete;
  NearestNeighborIndex& operator=(const NearestNeighborIndex&) = delete;

  // ||q - nearest point|| for each query; the index must not be empty.
  std::vector<double> Distances(const std::vector<Eigen::Vector3f>& queries) const;
  size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct FloorOptions {
  // Height of the z-histogram bins: 2 cm holds a flat floor with depth noise.
  double bin_size_m = 0.02;
  // The floor is the lowest bin holding at least this share of the cloud: a
  // floor is 20-50% of a room's points, a 2 cm slice of wall well under 1%.
  double min_bin_fraction = 0.05;
  // Points below floor + band are floor: 5 cm takes in noise and skirting.
  double band_m = 0.05;

  bool IsValid(std::string* why) const;
};

// The floor level of a cloud: the lower edge of the lowest histogram bin
// (bins counted up from the lowest point) holding >= min_bin_fraction of the
// points; std::nullopt when no bin is that dense.
std::optional<double> DetectFloorZ(const std::vector<Eigen::Vector3f>& points, const FloorOptions& options);
// The points at or above z_min.
std::vector<Eigen::Vector3f> PointsAbove(const std::vector<Eigen::Vector3f>& points, double z_min);

struct MapEvalOptions {
  FloorOptions floor;
  // Also score the maps with their floors removed (the flaw METRICS.md 5
  // names: over a floor, a badly placed wall point still finds a near GT point).
  bool without_floor = true;

  bool IsValid(std::string* why) const;
};

struct MapEvalResult {
  size_t gt_points = 0;
  size_t est_points = 0;
  ErrorStatistics ame_nn;  // NN distances of every estimated point; AME_nn is .rmse
  // The same with both floors removed; valid when floor_removed.
  bool floor_removed = false;
  ErrorStatistics ame_nn_no_floor;
  double gt_floor_z = 0.0;
  // The estimate's own floor level; when it has no dense low slice (a map
  // without a floor), the GT level: the maps share one world frame.
  double est_floor_z = 0.0;
  bool est_floor_from_gt = false;
  size_t gt_points_no_floor = 0;
  size_t est_points_no_floor = 0;
  std::string note;  // why there is no floor-free result, when there is none
};

// AME_nn = sqrt(mean_j ||m*_j - NN_gt(m*_j)||^2) and its statistics. InputError
// for empty clouds or invalid options.
MapEvalResult EvaluateMap(const std::vector<Eigen::Vector3f>& gt, const std::vector<Eigen::Vector3f>& est,
                          const MapEvalOptions& options = {});

}  // namespace simslam
