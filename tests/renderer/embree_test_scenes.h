// Small scenes built in code for the Embree backend tests: a quad, a unit
// cube, and the cameras that look at them.
#pragma once

#include <Eigen/Core>
#include <utility>

#include "simslam/core/camera.h"
#include "simslam/scenes/scene.h"

namespace simslam::testing {

// A 64x48 pinhole camera whose principal point is a pixel centre, so pixel
// (32, 24) looks exactly along the optical axis.
inline CameraModel SmallCamera() {
  CameraModel camera;
  camera.width = 64;
  camera.height = 48;
  camera.fx = 40.0;
  camera.fy = 42.0;
  camera.cx = 32.0;
  camera.cy = 24.0;
  return camera;
}

// A material with no specular lobe, so reflected radiance is albedo / pi * E.
inline Material Matte(const Eigen::Vector3f& albedo) {
  Material m;
  m.name = "matte";
  m.base_color = albedo;
  m.specular = 0.f;
  m.roughness = 1.f;
  return m;
}

// Square quad centred at `center` spanning +-half_size along the unit axes
// `u` and `v`; its front face (right-handed order) points along u x v. The
// texture coordinates run 0..uv_repeat across it.
inline Mesh Quad(const Eigen::Vector3f& center, const Eigen::Vector3f& u, const Eigen::Vector3f& v,
                 float half_size, int material, uint16_t instance_id, float uv_repeat = 1.f) {
  Mesh mesh;
  mesh.name = "quad";
  mesh.positions = {center - half_size * u - half_size * v, center + half_size * u - half_size * v,
                    center + half_size * u + half_size * v, center - half_size * u + half_size * v};
  mesh.uvs = {{0.f, 0.f}, {uv_repeat, 0.f}, {uv_repeat, uv_repeat}, {0.f, uv_repeat}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  mesh.material = material;
  mesh.instance_id = instance_id;
  mesh.semantic = SemanticClass::kWall;
  return mesh;
}

// The unit cube [0, 1]^3 with outward-facing triangles and flat normals
// (no shared vertices between faces).
inline Mesh UnitCube(int material, uint16_t instance_id) {
  Mesh mesh;
  mesh.name = "cube";
  mesh.material = material;
  mesh.instance_id = instance_id;
  mesh.semantic = SemanticClass::kBox;
  const std::pair<Eigen::Vector3f, Eigen::Vector3f> faces[6] = {
      // Outward normal n, and an in-face axis a; the face's other axis is n x a.
      {{1, 0, 0}, {0, 1, 0}},  {{-1, 0, 0}, {0, 0, 1}}, {{0, 1, 0}, {0, 0, 1}},
      {{0, -1, 0}, {1, 0, 0}}, {{0, 0, 1}, {1, 0, 0}},  {{0, 0, -1}, {0, 1, 0}}};
  const Eigen::Vector3f centre(0.5f, 0.5f, 0.5f);
  for (const auto& [n, a] : faces) {
    const Eigen::Vector3f b = n.cross(a);
    const int base = static_cast<int>(mesh.positions.size());
    const Eigen::Vector3f c = centre + 0.5f * n;
    mesh.positions.push_back(c - 0.5f * a - 0.5f * b);
    mesh.positions.push_back(c + 0.5f * a - 0.5f * b);
    mesh.positions.push_back(c + 0.5f * a + 0.5f * b);
    mesh.positions.push_back(c - 0.5f * a + 0.5f * b);
    for (int k = 0; k < 4; ++k) mesh.normals.push_back(n);
    mesh.triangles.push_back({base, base + 1, base + 2});
    mesh.triangles.push_back({base, base + 2, base + 3});
  }
  return mesh;
}

// A scene with no lights and no ambient: tests add exactly what they measure.
inline Scene EmptyScene() {
  Scene scene;
  scene.name = "test";
  scene.ambient = 0.f;
  return scene;
}

}  // namespace simslam::testing
