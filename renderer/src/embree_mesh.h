// Embree helpers shared by the ray tracer, its precomputed light visibility
// and the rasterizer's light-culling pass: uploading a scene Mesh into a
// triangle geometry, filling a packet's lane, and one occlusion segment.
#pragma once

#include <embree3/rtcore.h>

#include "simslam/scenes/scene.h"

namespace simslam {

// A new, uncommitted triangle geometry holding the mesh's positions and
// triangles; the caller sets masks, commits, attaches and releases it.
inline RTCGeometry NewTriangleGeometry(RTCDevice device, const Mesh& mesh) {
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = mesh.positions[i][k];
  }
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) indices[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
  }
  return geometry;
}

// Lane `lane` of a ray packet: from `origin` along unit `dir` up to `tfar`.
inline void SetRay(RTCRay16* rays, int lane, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                   float tfar, unsigned mask) {
  rays->org_x[lane] = origin.x();
  rays->org_y[lane] = origin.y();
  rays->org_z[lane] = origin.z();
  rays->dir_x[lane] = dir.x();
  rays->dir_y[lane] = dir.y();
  rays->dir_z[lane] = dir.z();
  rays->tnear[lane] = 0.f;
  rays->tfar[lane] = tfar;
  rays->time[lane] = 0.f;
  rays->mask[lane] = mask;
  rays->id[lane] = static_cast<unsigned>(lane);
  rays->flags[lane] = 0;
}

// True when the segment from `from` along unit `dir` up to `tfar` meets no
// geometry in `mask` (one incoherent ray: for precomputation, not shading).
inline bool Unoccluded(RTCScene scene, unsigned mask, const Eigen::Vector3f& from, const Eigen::Vector3f& dir,
                       float tfar) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = from.x();
  ray.org_y = from.y();
  ray.org_z = from.z();
  ray.dir_x = dir.x();
  ray.dir_y = dir.y();
  ray.dir_z = dir.z();
  ray.tnear = 0.f;
  ray.tfar = tfar;
  ray.time = 0.f;
  ray.mask = mask;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(scene, &context, &ray);
  return ray.tfar >= 0.f;
}

}  // namespace simslam
