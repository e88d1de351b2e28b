// Light culling for the Embree backend: a coarse voxel grid over the scene
// that records, per cell, which lights can reach any part of it, so shading
// skips shadow rays to lamps behind walls.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "shading.h"
#include "simslam/scenes/scene.h"

namespace simslam {

class LightGrid {
 public:
  // Every light reaches everywhere: no culling.
  LightGrid() = default;
  // Built once per scene with rtcOccluded1 rays: a grid vertex sees a light
  // when a segment to its centre or one of its corners is unoccluded (the sun:
  // a ray against its direction); a cell keeps every light seen from its 8
  // vertices or any neighbouring cell's, so light through gaps smaller than a
  // cell (door edges, grazing views) is not lost. Scenes with more than 64
  // lights, or an empty bound, are not culled.
  LightGrid(RTCScene scene, unsigned occluder_mask, const std::vector<shading::LightShape>& lights,
            const Box3& bounds);

  // Bit l set = light l may reach `p_world`. Points outside the grid see all.
  uint64_t Mask(const Eigen::Vector3f& p_world) const;
  // The union of Mask over every point of `box_world` (all lights when part
  // of it is outside the grid): the lights that may reach an object inside.
  uint64_t MaskInBox(const Box3& box_world) const;

 private:
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  float inv_cell_ = 0.f;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<uint64_t> cells_;  // x fastest
  uint64_t all_ = ~0ull;
};

// The points of a light that precomputed visibility tests against: its
// position (an area light's centre) and, with `area_corners`, an area
// light's four corners.
std::vector<Eigen::Vector3f> LightTargetPoints(const shading::LightShape& light, bool area_corners);

}  // namespace simslam
