// Collision queries against a Scene's triangles through an Embree BVH: first
// hit along a ray, clearance (exact distance to the nearest triangle), swept
// sphere along a segment, floor height. Trajectories use it to keep every
// camera pose a clearance away from the mesh.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "simslam/scenes/scene.h"

namespace simslam {

struct RayHit {
  double distance = 0.0;   // along the (normalised) ray direction, metres
  Eigen::Vector3d normal;  // geometric normal of the hit triangle (unit, not oriented)
  int mesh = -1;           // index into Scene::meshes
};

struct ClosestPoint {
  double distance = 0.0;  // Euclidean distance from the query point
  Eigen::Vector3d point;  // nearest point on the mesh
  int mesh = -1;          // index into Scene::meshes
};

// Result of sweeping a sphere along a segment.
struct SegmentClearance {
  double min_clearance_m = std::numeric_limits<double>::infinity();  // smallest clearance seen
  Eigen::Vector3d where = Eigen::Vector3d::Zero();                   // point of the segment where it was seen
  bool clear = true;  // min_clearance_m >= the requested clearance
};

// Built once per scene (copies the triangles); all queries are const and
// thread-safe. An empty scene has infinite clearance and no ray hits.
class CollisionChecker {
 public:
  explicit CollisionChecker(const Scene& scene);
  ~CollisionChecker();
  CollisionChecker(CollisionChecker&&) noexcept;
  CollisionChecker& operator=(CollisionChecker&&) noexcept;

  // First triangle hit along origin + t * direction for t in (0, max_distance];
  // direction need not be unit length.
  std::optional<RayHit> CastRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                double max_distance = std::numeric_limits<double>::infinity()) const;

  // Distances of the first hits along origin + t * directions[i] (unit
  // directions, any t > 0): what CastRay(origin, directions[i]).distance
  // gives, infinity for a miss. Traced as coherent packets of 16, several
  // times faster than one CastRay per ray when the rays fan out from one
  // camera.
  void CastRays(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3f>& directions,
                std::vector<float>* distances) const;

  // Nearest mesh point within max_distance of p (nullopt when none is that close).
  std::optional<ClosestPoint> Closest(const Eigen::Vector3d& p,
                                      double max_distance = std::numeric_limits<double>::infinity()) const;
  // Distance from p to the nearest triangle, capped at max_distance (a small
  // cap prunes the BVH search, so "is it at least d away" is cheap).
  double Clearance(const Eigen::Vector3d& p,
                   double max_distance = std::numeric_limits<double>::infinity()) const;

  // Sphere of radius `clearance` swept from a to b, approximated by clearance
  // samples: after a sample with clearance d the next one is max(d - clearance,
  // clearance / 2) further on, so wherever the sweep is clearly free the steps
  // are exact (nothing can be nearer) and near the mesh they are clearance / 2;
  // closer than the clearance they shrink to min(d, clearance / 2), at least
  // 1 cm, so the reported minimum is the real closest approach.
  SegmentClearance CheckSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double clearance) const;

  // Height (world z) of the first surface straight below p; nullopt when
  // nothing is below.
  std::optional<double> FloorHeight(const Eigen::Vector3d& p) const;

  // Bounds of all triangles (empty box for an empty scene).
  const Box3& bounds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simslam
