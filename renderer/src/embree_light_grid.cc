// The light-visibility grid (see embree_light_grid.h).
#include "embree_light_grid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "embree_mesh.h"

namespace simslam {
namespace {

// About 50 cells along the longest side: 0.2 m in a flat, coarse enough to
// build in well under a second, fine enough to separate rooms.
constexpr float kCellsAlongLongestSide = 50.f;
constexpr float kMinCell = 0.05f;
constexpr int kMaxLights = 64;
// Shadow segments stop short of the light sample by this much, so a lamp
// shade modelled exactly at the light does not occlude it.
constexpr float kEndGap = 1e-3f;

}  // namespace

std::vector<Eigen::Vector3f> LightTargetPoints(const shading::LightShape& light, bool area_corners) {
  std::vector<Eigen::Vector3f> points = {light.position};
  if (light.type == Light::Type::kArea && area_corners) {
    for (const float su : {-1.f, 1.f}) {
      for (const float sv : {-1.f, 1.f})
        points.push_back(light.position + su * light.area_u + sv * light.area_v);
    }
  }
  return points;
}

LightGrid::LightGrid(RTCScene scene, unsigned occluder_mask, const std::vector<shading::LightShape>& lights,
                     const Box3& bounds) {
  const int light_count = static_cast<int>(lights.size());
  if (light_count == 0 || light_count > kMaxLights || bounds.Empty()) return;
  all_ = light_count == kMaxLights ? ~0ull : (1ull << light_count) - 1;
  const Eigen::Vector3f size = bounds.Size();
  const float cell = std::max(size.maxCoeff() / kCellsAlongLongestSide, kMinCell);
  inv_cell_ = 1.f / cell;
  // A margin of a cell on every side, shifted by a third of a cell so grid
  // vertices do not sit on the axis-aligned floors and walls they would
  // otherwise start their rays in.
  origin_ = bounds.min - Eigen::Vector3f::Constant(cell * 1.0f / 3.0f + cell);
  nx_ = static_cast<int>(std::ceil(size.x() * inv_cell_)) + 3;
  ny_ = static_cast<int>(std::ceil(size.y() * inv_cell_)) + 3;
  nz_ = static_cast<int>(std::ceil(size.z() * inv_cell_)) + 3;

  std::vector<std::vector<Eigen::Vector3f>> targets;
  for (const auto& light : lights) targets.push_back(LightTargetPoints(light, true));
  // Visibility at the (n+1)^3 vertices.
  const int vx = nx_ + 1, vy = ny_ + 1, vz = nz_ + 1;
  std::vector<uint64_t> vertices(static_cast<size_t>(vx) * vy * vz, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, vy * vz), [&](const tbb::blocked_range<int>& rows) {
    for (int row = rows.begin(); row < rows.end(); ++row) {
      const int j = row % vy, k = row / vy;
      for (int i = 0; i < vx; ++i) {
        const Eigen::Vector3f p = origin_ + cell * Eigen::Vector3f(i, j, k);
        uint64_t bits = 0;
        for (int l = 0; l < light_count; ++l) {
          if (lights[l].type == Light::Type::kSun) {
            if (Unoccluded(scene, occluder_mask, p, -lights[l].direction,
                           std::numeric_limits<float>::infinity())) {
              bits |= 1ull << l;
            }
            continue;
          }
          for (const Eigen::Vector3f& q : targets[l]) {
            const Eigen::Vector3f to = q - p;
            const float d = to.norm();
            if (d <= kEndGap || Unoccluded(scene, occluder_mask, p, to / d, d - kEndGap)) {
              bits |= 1ull << l;
              break;
            }
          }
        }
        vertices[(static_cast<size_t>(k) * vy + j) * vx + i] = bits;
      }
    }
  });
  // Cells: union over the vertices of the cell and of its 26 neighbours,
  // i.e. the vertices in a 4x4x4 block around it.
  cells_.assign(static_cast<size_t>(nx_) * ny_ * nz_, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nz_), [&](const tbb::blocked_range<int>& slabs) {
    for (int k = slabs.begin(); k < slabs.end(); ++k) {
      for (int j = 0; j < ny_; ++j) {
        for (int i = 0; i < nx_; ++i) {
          uint64_t bits = 0;
          for (int c = std::max(k - 1, 0); c <= std::min(k + 2, vz - 1); ++c) {
            for (int b = std::max(j - 1, 0); b <= std::min(j + 2, vy - 1); ++b) {
              for (int a = std::max(i - 1, 0); a <= std::min(i + 2, vx - 1); ++a) {
                bits |= vertices[(static_cast<size_t>(c) * vy + b) * vx + a];
              }
            }
          }
          cells_[(static_cast<size_t>(k) * ny_ + j) * nx_ + i] = bits;
        }
      }
    }
  });
}

uint64_t LightGrid::Mask(const Eigen::Vector3f& p_world) const {
  if (cells_.empty()) return all_;
  const Eigen::Vector3f g = (p_world - origin_) * inv_cell_;
  const int i = static_cast<int>(std::floor(g.x())), j = static_cast<int>(std::floor(g.y())),
            k = static_cast<int>(std::floor(g.z()));
  if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_) return all_;
  return cells_[(static_cast<size_t>(k) * ny_ + j) * nx_ + i];
}

uint64_t LightGrid::MaskInBox(const Box3& box_world) const {
  if (cells_.empty() || box_world.Empty()) return all_;
  const Eigen::Vector3f lo = (box_world.min - origin_) * inv_cell_,
                        hi = (box_world.max - origin_) * inv_cell_;
  if ((lo.array() < 0.f).any() || hi.x() >= nx_ || hi.y() >= ny_ || hi.z() >= nz_) return all_;
  uint64_t bits = 0;
  for (int k = static_cast<int>(lo.z()); k <= static_cast<int>(hi.z()); ++k) {
    for (int j = static_cast<int>(lo.y()); j <= static_cast<int>(hi.y()); ++j) {
      for (int i = static_cast<int>(lo.x()); i <= static_cast<int>(hi.x()); ++i)
        bits |= cells_[(static_cast<size_t>(k) * ny_ + j) * nx_ + i];
    }
  }
  return bits;
}

}  // namespace simslam
