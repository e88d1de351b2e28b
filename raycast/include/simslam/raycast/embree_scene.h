// The one place simslam starts Embree: a device with one error policy (an
// EmbreeError naming what failed and Embree's reason, never an abort, a
// null device or a silently empty result), and a scene of plain triangle
// meshes with first-hit queries. The renderer, the collision checker and
// eval's ground-truth caster build on it; each keeps its own queries.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace simslam {

// Embree could not start or build (not the user's input: exit status 1).
class EmbreeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws EmbreeError "embree: <what>: <Embree's error> (<message>)" when the
// device holds an error; a no-op otherwise. Call after every build step.
void CheckEmbree(RTCDevice device, const std::string& what);

struct EmbreeSceneOptions {
  // Watertight traversal: without it a ray through an edge shared by two
  // triangles can slip through and report the surface behind (a metre-sized
  // map error at every mesh seam; a pose grazing a wall read as free).
  bool robust = true;
  // Spend on BVH quality when the scene is queried many times (renders,
  // clearance checks); the eval caster builds once per evaluation.
  bool high_quality = false;
};

class EmbreeScene {
 public:
  // EmbreeError when no device can be created.
  explicit EmbreeScene(const EmbreeSceneOptions& options = {});
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  // A triangle mesh as geometry `id` (its vertices and indices are copied);
  // vertex indices out of range are an EmbreeError naming the face.
  void AddTriangles(unsigned id, const std::vector<Eigen::Vector3f>& positions,
                    const std::vector<Eigen::Vector3i>& triangles, unsigned mask = ~0u);
  // Builds the BVH; EmbreeError when Embree reports a failure.
  void Commit();

  // Distance along the unit `direction` to the first hit in (0, t_far];
  // nullopt when nothing is hit. Thread-safe after Commit.
  std::optional<float> Cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                            float t_far = std::numeric_limits<float>::infinity()) const;
  // Cast for `count` rays from one origin as coherent 16-ray packets;
  // distances[i] is +inf on a miss.
  void CastFrom(const Eigen::Vector3f& origin, const Eigen::Vector3f* directions, size_t count,
                float* distances) const;

  RTCDevice device() const { return device_; }
  RTCScene scene() const { return scene_; }

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

// A device for callers that build their own scenes (the renderer's
// attributed geometry); EmbreeError when it cannot be created. Release it
// with rtcReleaseDevice.
RTCDevice NewEmbreeDevice();

}  // namespace simslam
