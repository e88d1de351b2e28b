// Map accuracy by nearest neighbours (METRICS.md 5): AME_nn of an estimated
// cloud against the GT cloud, with and without the floor.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>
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

// The spacing of a surface cloud: the side of the square grid with the same
// density, median over points of (distance to the 8th nearest other point)
// / sqrt(2) (exactly the spacing on a square grid), over at most
// `max_samples` points taken at a fixed stride; coincident duplicates are
// looked past; 0 when no point has 8 distinct neighbours. The nearest
// neighbour alone underestimates a random sampling's gaps about twofold.
double SurfaceSpacing(const std::vector<Eigen::Vector3f>& points, size_t max_samples = 200000);
// Unit normals by PCA of each point's `neighbors` nearest points (the
// eigenvector of the smallest eigenvalue; unoriented). A point whose
// neighbourhood is degenerate (collinear, too few points) gets (0, 0, 0).
std::vector<Eigen::Vector3f> EstimateNormals(const std::vector<Eigen::Vector3f>& points, int neighbors);

struct FloorOptions {
  // Points within this distance of the floor plane are floor: 5 cm takes
  // in depth noise and skirting boards (METRICS.md 5).
  double band_m = 0.05;
  // RANSAC, when no dataset gives the floor level: planes tilted more than
  // this from horizontal are not floors (a SLAM world is gravity-aligned to
  // a few degrees).
  double max_tilt_rad = 0.1745;     // 10 deg
  double inlier_distance_m = 0.02;  // a plane's support: points this close to it
  // A floor holds at least this share of the cloud: a room's floor is 20-50 %
  // of its surface, a table top or a shelf a few per cent.
  double min_support = 0.05;
  int iterations = 400;  // per plane; a plane holding 5 % is found with p > 0.99 after ~40
  int max_planes = 6;    // floor, ceiling, and what else is horizontal and large
  uint64_t seed = 1;

  bool IsValid(std::string* why) const;
};

// A horizontal-ish plane: height(p) = normal . p + offset, normal up.
struct FloorPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  double support = 0.0;  // share of the cloud within inlier_distance_m
  double Height(const Eigen::Vector3f& p) const { return normal.dot(p.cast<double>()) + offset; }
};

// The lowest plane of `points` with an upward normal (tilt <= max_tilt_rad)
// and support >= min_support, found by sequential RANSAC (each plane's
// inliers removed before the next), never one whose centre lies above
// `max_floor_z` (the lowest camera: a floor is below the sensor).
// std::nullopt when no plane qualifies. Seeded: the same cloud, the same plane.
std::optional<FloorPlane> DetectFloorPlane(const std::vector<Eigen::Vector3f>& points,
                                           const FloorOptions& options,
                                           double max_floor_z = std::numeric_limits<double>::infinity());

// Where the floor cut came from.
enum class FloorRule { kNone, kDataset, kRansac };
const char* FloorRuleName(FloorRule rule);

struct MapEvalOptions {
  FloorOptions floor;
  // Also score the maps with their floors removed (the flaw METRICS.md 5
  // names: over a floor, a badly placed wall point still finds a near GT point).
  bool without_floor = true;
  // The dataset's floor level (calibration.yaml floor_z, in the GT world the
  // estimate has been aligned to): rule "dataset". Without it, RANSAC on the GT.
  std::optional<double> floor_z;
  // RANSAC planes above this are not floors (the lowest camera height).
  double max_floor_z = std::numeric_limits<double>::infinity();

  bool IsValid(std::string* why) const;
};

struct MapEvalResult {
  size_t gt_points = 0;
  size_t est_points = 0;
  ErrorStatistics ame_nn;  // NN distances of every estimated point; AME_nn is .rmse
  // The same with the GT's floor removed from both clouds; valid when floor_removed.
  bool floor_removed = false;
  ErrorStatistics ame_nn_no_floor;
  FloorRule floor_rule = FloorRule::kNone;
  FloorPlane floor;  // the plane cut (the dataset rule: z = floor_z)
  size_t gt_points_no_floor = 0;
  size_t est_points_no_floor = 0;
  std::string note;  // why there is no floor-free result, when there is none
  // A cut that takes under 1 % or over 60 % of a cloud is suspicious
  // (no floor in view, or a floor-only map): said here, and on stderr by the CLI.
  std::vector<std::string> warnings;
};

// AME_nn = sqrt(mean_j ||m*_j - NN_gt(m*_j)||^2) and its statistics. InputError
// for empty clouds or invalid options.
MapEvalResult EvaluateMap(const std::vector<Eigen::Vector3f>& gt, const std::vector<Eigen::Vector3f>& est,
                          const MapEvalOptions& options = {});

}  // namespace simslam
