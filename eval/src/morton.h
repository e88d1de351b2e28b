// Morton (Z-curve) ordering of point clouds, shared by the eval metrics: work
// done in this order touches memory (KD-tree nodes, voxels, rays into a BVH)
// coherently.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace simslam {

// Indices of `points` in Morton order of their positions (10 bits per axis
// over the cloud's bounding box); non-finite points sort anywhere.
std::vector<uint32_t> MortonOrder(const std::vector<Eigen::Vector3f>& points);

}  // namespace simslam
