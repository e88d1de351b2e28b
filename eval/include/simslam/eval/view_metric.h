// The view-based map metric (METRICS.md 6-8): each estimated point is
// compared with what the TRUE camera sees through the pixel where the
// estimated camera saw it, by casting that ray into the ground truth.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/ply.h"
#include "simslam/core/pose.h"
#include "simslam/eval/statistics.h"

namespace simslam {

// First-hit ray queries into the ground truth. Implementations are safe to
// call from several threads at once.
class GroundTruthRaycaster {
 public:
  virtual ~GroundTruthRaycaster() = default;
  // Distance along the unit `direction` from `origin` to the first GT
  // surface; std::nullopt when the ray hits nothing.
  virtual std::optional<float> Cast(const Eigen::Vector3f& origin,
                                    const Eigen::Vector3f& direction) const = 0;
  // Cast for `count` rays from one origin; distances[i] is +inf on a miss.
  // The mesh caster traces them as packets (one camera's rays are coherent).
  virtual void CastFrom(const Eigen::Vector3f& origin, const Eigen::Vector3f* directions, size_t count,
                        float* distances) const;
};

// Embree BVH over a triangle mesh (e.g. SEQ/scene.ply); InputError without faces.
std::unique_ptr<GroundTruthRaycaster> CreateMeshRaycaster(const PlyData& mesh);
// The GT cloud as occupied voxels, marched with a 3D DDA (Amanatides-Woo).
// The hit distance is that of the voxel's point centroid projected on the
// ray, clamped to the voxel's ray interval: for a sampled wall this is the
// wall, not the voxel face up to one voxel before it. InputError when the
// grid would exceed kMaxVoxels.
std::unique_ptr<GroundTruthRaycaster> CreateVoxelRaycaster(const std::vector<Eigen::Vector3f>& cloud,
                                                           double voxel_m);
// A mesh raycaster for a PLY with faces, else the PLY/PCD/XYZ cloud as voxels.
std::unique_ptr<GroundTruthRaycaster> LoadGroundTruthRaycaster(const std::string& path, double voxel_m);

// How "not hidden" is decided (METRICS.md 6).
enum class Visibility {
  // A z-buffer of the estimated map at the estimated pose, each point a
  // surface patch of the map's spacing (the default: the map's own view).
  kMap,
  // Seen = not hidden in the GT mesh, cast from the estimated camera: a
  // diagnostic of how much the map's own occlusion test changes the score.
  kMesh,
  // Field of view and range only, nothing is hidden: the reference the
  // default must equal where nothing can hide (a convex room).
  kFieldOfView,
};
std::optional<Visibility> ParseVisibility(const std::string& name);  // "map", "mesh", "fov"
const char* VisibilityName(Visibility visibility);

struct ViewMetricOptions {
  // Points farther than this (Euclidean range from the estimated camera, the
  // problem statement's D) are not seen: 10 m covers RGB-D sensors indoors.
  double max_range_m = 10.0;
  // Spacing s of the estimated map (its voxel size); 0 = measured from the
  // map (SurfaceSpacing in map_metric.h), so the test follows the map's real
  // density instead of a guess.
  double map_voxel_m = 0.0;
  Visibility visibility = Visibility::kMap;
  // Each point covers a square of side footprint_scale * s * f / z pixels
  // in the z-buffer: 2.5 closes the gaps of an irregular (randomly sampled)
  // surface at any distance; 2 left points behind a pillar seen through its
  // 1 cm random sampling (5 mm self-score instead of 1.2 mm).
  double footprint_scale = 2.5;
  // Footprints wider than this (a dense map a few cm from the camera) are
  // capped: past ~64 px a patch hides no more than its neighbours do.
  int max_footprint_px = 64;
  // A point is hidden behind a patch covering its pixel when it lies more
  // than s * (depth_tolerance + footprint_scale * slope) behind the patch's
  // centre, slope = tan of the angle between the patch's normal and its
  // viewing ray (capped at max_slope): a patch on a slanted surface covers
  // pixels whose true depth lies up to its footprint times the slope behind
  // its centre, so it must not hide them, while a patch facing the camera
  // hides whatever is more than about s behind it.
  double depth_tolerance = 1.0;
  // tan 63.4 deg. A larger cap lets a grazing face of an object near its
  // edge hide nothing behind it (the back face leaks through): 6 doubled the
  // self-score of a 5 cm voxelised room with a pillar; patches seen more
  // obliquely than this may hide a few of their own surface's points, which
  // changed the convex-room result by < 0.4 % (tests/eval/view_visibility_test.cc).
  double max_slope = 2.0;
  // Neighbours of the PCA that estimates each point's normal (nanoflann).
  int normal_neighbors = 10;

  bool IsValid(std::string* why) const;
};

// AME and the two RME forms of one way of picking t, over the scored points.
struct ViewMetricValues {
  size_t n = 0;      // points scored
  double ame = 0.0;  // sqrt(mean ||m* - f(m*)||^2), metres
  // Default RME: ||M_{q̂_t}^-1 (m* - p̂_t) - M_{q_t}^-1 (f - p_t)||, the error
  // along the pixel ray, free of the pose error (METRICS.md 8).
  double rme = 0.0;
  // The original literal form with M_{q_t}^-1 in both terms.
  double rme_literal = 0.0;
  // Full statistics of the per-point distances behind the three values
  // above (their rmse is the value).
  ErrorStatistics ame_stats, rme_stats, rme_literal_stats;
};

struct ViewMetricResult {
  size_t points = 0;
  size_t frames = 0;
  size_t never_seen = 0;              // in no frame's view (FOV, range, z-buffer)
  size_t no_hit = 0;                  // seen, but no ray of theirs hit the GT
  size_t correspondences = 0;         // (point, t) pairs seen with a hit
  size_t ray_misses = 0;              // (point, t) pairs seen whose ray hit nothing
  size_t hidden = 0;                  // (point, t) pairs in the field of view but hidden
  double map_spacing_m = 0.0;         // s used by the visibility test
  bool map_spacing_measured = false;  // s came from the map, not from the options
  ViewMetricValues first;             // first t in view (with a hit)
  ViewMetricValues last;              // last t in view
  ViewMetricValues closest;           // t with the estimated camera nearest the point
  ViewMetricValues all;               // every t in view: per-point mean distance, then RMS
  // Per map point, in input order: its `all` distance d_i = mean_t ||m* - f_t||,
  // NaN when the point was never seen or no ray of its hit the GT. The
  // report colours the map by it.
  std::vector<float> point_ame_all;
};

// The view-based metrics of an estimated map seen from estimated poses,
// against true poses (associated: T_world_camera_true[t] with est[t]) and
// the GT. InputError on mismatched pose counts, invalid options or camera.
ViewMetricResult EvaluateViewMetric(const std::vector<Eigen::Vector3f>& map_est,
                                    const std::vector<SE3d>& T_world_camera_est,
                                    const std::vector<SE3d>& T_world_camera_true, const CameraModel& camera,
                                    const GroundTruthRaycaster& gt, const ViewMetricOptions& options = {});

}  // namespace simslam
