// Embree-backed collision queries (see collision.h).
#include "simslam/trajectories/collision.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "simslam/core/error.h"
#include "simslam/raycast/embree_scene.h"

namespace simslam {
namespace {

// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection,
// 5.1.5): Voronoi regions of vertices, edges and the face, in double so that
// centimetre answers far from the origin stay exact.
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double denom = va + vb + vc;
  if (denom <= 0.0) return a;  // degenerate (zero-area) triangle: its vertex is as good as any
  return a + ab * (vb / denom) + ac * (vc / denom);
}

float ToEmbreeDistance(double d) {
  return d >= static_cast<double>(std::numeric_limits<float>::max()) ? std::numeric_limits<float>::infinity()
                                                                     : static_cast<float>(d);
}

}  // namespace

struct CollisionChecker::Impl {
  struct MeshData {
    std::vector<Eigen::Vector3f> positions;
    std::vector<Eigen::Vector3i> triangles;
  };
  struct PointQueryState {
    const Impl* impl;
    Eigen::Vector3d p;
    std::optional<ClosestPoint> best;
  };

  // Robust traversal: poses graze walls at exactly the clearance, where the
  // fast path's missed edge hits would read as free space.
  EmbreeScene embree{EmbreeSceneOptions{.robust = true, .high_quality = true}};
  std::vector<MeshData> meshes;  // indexed like Scene::meshes (geometry id = mesh index)
  Box3 bounds;

  static bool PointQueryCallback(RTCPointQueryFunctionArguments* args) {
    auto* state = static_cast<PointQueryState*>(args->userPtr);
    const MeshData& mesh = state->impl->meshes[args->geomID];
    const Eigen::Vector3i& tri = mesh.triangles[args->primID];
    const Eigen::Vector3d closest =
        ClosestPointOnTriangle(state->p, mesh.positions[tri[0]].cast<double>(),
                               mesh.positions[tri[1]].cast<double>(), mesh.positions[tri[2]].cast<double>());
    const double d = (closest - state->p).norm();
    if (d > args->query->radius || (state->best && d >= state->best->distance)) return false;
    state->best = ClosestPoint{d, closest, static_cast<int>(args->geomID)};
    args->query->radius = static_cast<float>(d);
    return true;
  }
};

CollisionChecker::CollisionChecker(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  impl_->meshes.resize(scene.meshes.size());
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    if (mesh.triangles.empty() || mesh.positions.empty()) continue;
    Impl::MeshData& data = impl_->meshes[m];
    data.positions = mesh.positions;
    data.triangles = mesh.triangles;
    for (const Eigen::Vector3f& p : mesh.positions) impl_->bounds.Extend(p);
    impl_->embree.AddTriangles(static_cast<unsigned>(m), data.positions, data.triangles);
  }
  impl_->embree.Commit();
}

CollisionChecker::~CollisionChecker() = default;
CollisionChecker::CollisionChecker(CollisionChecker&&) noexcept = default;
CollisionChecker& CollisionChecker::operator=(CollisionChecker&&) noexcept = default;

std::optional<RayHit> CollisionChecker::CastRay(const Eigen::Vector3d& origin,
                                                const Eigen::Vector3d& direction, double max_distance) const {
  SIMSLAM_CHECK(direction.norm() > 0.0);
  const Eigen::Vector3d unit = direction.normalized();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rayhit{};
  rayhit.ray.org_x = static_cast<float>(origin.x());
  rayhit.ray.org_y = static_cast<float>(origin.y());
  rayhit.ray.org_z = static_cast<float>(origin.z());
  rayhit.ray.dir_x = static_cast<float>(unit.x());
  rayhit.ray.dir_y = static_cast<float>(unit.y());
  rayhit.ray.dir_z = static_cast<float>(unit.z());
  rayhit.ray.tnear = 0.0f;
  rayhit.ray.tfar = ToEmbreeDistance(max_distance);
  rayhit.ray.mask = 0xFFFFFFFFu;
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->embree.scene(), &context, &rayhit);
  if (rayhit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  const Eigen::Vector3d normal(rayhit.hit.Ng_x, rayhit.hit.Ng_y, rayhit.hit.Ng_z);
  return RayHit{rayhit.ray.tfar, normal.normalized(), static_cast<int>(rayhit.hit.geomID)};
}

void CollisionChecker::CastRays(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3f>& directions,
                                std::vector<float>* distances) const {
  constexpr int kPacket = 16;
  distances->assign(directions.size(), std::numeric_limits<float>::infinity());
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (size_t begin = 0; begin < directions.size(); begin += kPacket) {
    const int count = static_cast<int>(std::min<size_t>(kPacket, directions.size() - begin));
    alignas(64) int valid[kPacket];
    alignas(64) RTCRayHit16 packet;
    for (int k = 0; k < kPacket; ++k) {
      valid[k] = k < count ? -1 : 0;
      const Eigen::Vector3f& d = directions[begin + static_cast<size_t>(std::min(k, count - 1))];
      packet.ray.org_x[k] = static_cast<float>(origin.x());
      packet.ray.org_y[k] = static_cast<float>(origin.y());
      packet.ray.org_z[k] = static_cast<float>(origin.z());
      packet.ray.dir_x[k] = d.x();
      packet.ray.dir_y[k] = d.y();
      packet.ray.dir_z[k] = d.z();
      packet.ray.tnear[k] = 0.0f;
      packet.ray.tfar[k] = std::numeric_limits<float>::infinity();
      packet.ray.mask[k] = 0xFFFFFFFFu;
      packet.ray.time[k] = 0.0f;
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, impl_->embree.scene(), &context, &packet);
    for (int k = 0; k < count; ++k) {
      if (packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID)
        (*distances)[begin + static_cast<size_t>(k)] = packet.ray.tfar[k];
    }
  }
}

std::optional<ClosestPoint> CollisionChecker::Closest(const Eigen::Vector3d& p, double max_distance) const {
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.time = 0.0f;
  query.radius = ToEmbreeDistance(max_distance);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  Impl::PointQueryState state{impl_.get(), p, std::nullopt};
  rtcPointQuery(impl_->embree.scene(), &query, &context, &Impl::PointQueryCallback, &state);
  if (state.best && state.best->distance > max_distance) return std::nullopt;
  return state.best;
}

double CollisionChecker::Clearance(const Eigen::Vector3d& p, double max_distance) const {
  const std::optional<ClosestPoint> closest = Closest(p, max_distance);
  return closest ? closest->distance : max_distance;
}

SegmentClearance CollisionChecker::CheckSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                                double clearance) const {
  // Without a clearance the half-clearance rule would never advance; 1 cm
  // still finds any crossing of a wall (walls are thicker than that).
  constexpr double kMinStep = 0.01;
  const double length = (b - a).norm();
  const Eigen::Vector3d direction =
      length > 0.0 ? Eigen::Vector3d((b - a) / length) : Eigen::Vector3d::Zero();
  SegmentClearance result;
  double s = 0.0;
  while (true) {
    const Eigen::Vector3d p = a + s * direction;
    // Nothing beyond the rest of the segment plus the clearance can matter.
    const double d = Clearance(p, (length - s) + clearance + kMinStep);
    if (d < result.min_clearance_m) result.min_clearance_m = d, result.where = p;
    if (s >= length) break;
    // Inside the clearance, shorter steps (down to kMinStep) resolve how
    // close the segment really gets, e.g. 0 where it goes through a wall.
    const double step =
        d >= clearance ? std::max(d - clearance, clearance / 2.0) : std::min(d, clearance / 2.0);
    s = std::min(length, s + std::max(step, kMinStep));
  }
  result.clear = result.min_clearance_m >= clearance;
  return result;
}

std::optional<double> CollisionChecker::FloorHeight(const Eigen::Vector3d& p) const {
  const std::optional<RayHit> hit = CastRay(p, -Eigen::Vector3d::UnitZ());
  if (!hit) return std::nullopt;
  return p.z() - hit->distance;
}

const Box3& CollisionChecker::bounds() const { return impl_->bounds; }

}  // namespace simslam
