// Uploading a scene Mesh into an Embree triangle geometry, shared by the ray
// tracer and the rasterizer's light-culling pass.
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

}  // namespace simslam
