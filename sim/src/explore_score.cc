// GT grid, explorable area, coverage, ATE and grid IoU of an exploration run
// (see explore_score.h).
#include "simslam/sim/explore_score.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <deque>

#include "simslam/core/error.h"

namespace simslam {
namespace {

// Cells whose centres lie within `radius` (m) of a cell's centre, plus half a
// cell: the cells a disc of that radius centred on a cell centre touches.
std::vector<Eigen::Vector2i> DiscOffsets(double radius, double resolution) {
  const double reach = radius / resolution + 0.5;
  const int r = static_cast<int>(std::ceil(reach));
  std::vector<Eigen::Vector2i> offsets;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (dx * dx + dy * dy <= reach * reach) offsets.emplace_back(dx, dy);
    }
  }
  return offsets;
}

}  // namespace

double FloorUnder(const CollisionChecker& checker, const Eigen::Vector2d& xy, double camera_height) {
  const double lowest = checker.bounds().Empty() ? 0.0 : checker.bounds().min.z();
  return checker.FloorHeight(Eigen::Vector3d(xy.x(), xy.y(), lowest + camera_height)).value_or(lowest);
}

OccupancyGrid BuildSceneGrid(const CollisionChecker& checker, double floor_z, const RobotOptions& robot,
                             const ScoringOptions& scoring) {
  const double res = scoring.grid_resolution;
  Eigen::Vector2d lo(0.0, 0.0), hi(res, res);
  if (!checker.bounds().Empty()) {
    lo = checker.bounds().min.head<2>().cast<double>();
    hi = checker.bounds().max.head<2>().cast<double>();
  }
  // The same framing as BuildOccupancyGrid, so both GT grids of a scene align.
  const Eigen::Vector2d origin = (lo / res).array().floor() * res - res;
  const int width = static_cast<int>(std::ceil((hi.x() - origin.x()) / res)) + 1;
  const int height = static_cast<int>(std::ceil((hi.y() - origin.y()) / res)) + 1;
  OccupancyGrid grid(width, height, res, origin);
  // Half the cell diagonal: a sphere this big around the axis covers the cell.
  const double half_diagonal = 0.5 * std::sqrt(2.0) * res;
  const double z_min = floor_z + robot.obstacle_min_height;
  const double z_max = floor_z + robot.height;
  tbb::parallel_for(0, height, [&](int cy) {
    for (int cx = 0; cx < width; ++cx) {
      const Eigen::Vector2d c = grid.CellCenter(cx, cy);
      const SegmentClearance band = checker.CheckSegment(Eigen::Vector3d(c.x(), c.y(), z_min),
                                                         Eigen::Vector3d(c.x(), c.y(), z_max), half_diagonal);
      int8_t cell = OccupancyGrid::kUnknown;
      if (!band.clear) {
        cell = OccupancyGrid::kOccupied;
      } else {
        const std::optional<double> below = checker.FloorHeight(Eigen::Vector3d(c.x(), c.y(), z_min));
        if (below && std::abs(*below - floor_z) <= scoring.floor_tolerance) cell = OccupancyGrid::kFree;
      }
      grid.at(cx, cy) = cell;
    }
  });
  return grid;
}

ExplorableArea FindExplorableArea(const OccupancyGrid& grid, const Eigen::Vector2d& start_xy,
                                  double robot_radius) {
  ExplorableArea area;
  const size_t n = grid.cells.size();
  area.explorable.assign(n, 0);
  area.reachable.assign(n, 0);
  const std::vector<Eigen::Vector2i> disc = DiscOffsets(robot_radius, grid.resolution);
  const auto inside = [&](int x, int y) { return x >= 0 && y >= 0 && x < grid.width && y < grid.height; };
  // Cells the centre can stand on: free, and the disc around them is free
  // (anything else, unknown included, could be an obstacle).
  std::vector<uint8_t> standable(n, 0);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      if (grid.at(x, y) != OccupancyGrid::kFree) continue;
      bool ok = true;
      for (const Eigen::Vector2i& d : disc) {
        if (!inside(x + d.x(), y + d.y()) || grid.at(x + d.x(), y + d.y()) != OccupancyGrid::kFree) {
          ok = false;
          break;
        }
      }
      standable[static_cast<size_t>(y) * grid.width + x] = ok;
    }
  }
  int sx = 0, sy = 0;
  if (!grid.WorldToCell(start_xy, &sx, &sy) || !standable[static_cast<size_t>(sy) * grid.width + sx])
    return area;
  area.start_ok = true;
  std::deque<Eigen::Vector2i> queue = {Eigen::Vector2i(sx, sy)};
  area.reachable[static_cast<size_t>(sy) * grid.width + sx] = 1;
  while (!queue.empty()) {
    const Eigen::Vector2i c = queue.front();
    queue.pop_front();
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = c.x() + dx, y = c.y() + dy;
        if (!inside(x, y)) continue;
        const size_t i = static_cast<size_t>(y) * grid.width + x;
        if (!standable[i] || area.reachable[i]) continue;
        area.reachable[i] = 1;
        queue.emplace_back(x, y);
      }
    }
  }
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      if (!area.reachable[static_cast<size_t>(y) * grid.width + x]) continue;
      for (const Eigen::Vector2i& d : disc) {
        const size_t i = static_cast<size_t>(y + d.y()) * grid.width + (x + d.x());
        if (grid.cells[i] == OccupancyGrid::kFree) area.explorable[i] = 1;
      }
    }
  }
  for (uint8_t e : area.explorable) area.cells += e;
  area.area_m2 = area.cells * grid.resolution * grid.resolution;
  return area;
}

CoverageTracker::CoverageTracker(const OccupancyGrid& gt_grid, std::vector<uint8_t> explorable,
                                 double floor_z, const RobotOptions& robot, const ScoringOptions& scoring)
    : explorable_(std::move(explorable)),
      floor_z_(floor_z),
      band_min_(floor_z + robot.obstacle_min_height),
      band_max_(floor_z + robot.height),
      scoring_(scoring) {
  SIMSLAM_CHECK(explorable_.size() == gt_grid.cells.size());
  observed_ = OccupancyGrid(gt_grid.width, gt_grid.height, gt_grid.resolution, gt_grid.origin.head<2>());
  seen_.assign(gt_grid.cells.size(), 0);
}

double CoverageTracker::covered_m2() const { return covered_ * observed_.resolution * observed_.resolution; }

void CoverageTracker::See(int cx, int cy, bool occupied) {
  const size_t i = static_cast<size_t>(cy) * observed_.width + cx;
  if (occupied) {
    observed_.cells[i] = OccupancyGrid::kOccupied;
  } else if (observed_.cells[i] == OccupancyGrid::kUnknown) {
    observed_.cells[i] = OccupancyGrid::kFree;
  }
  if (seen_[i]) return;
  seen_[i] = 1;
  covered_ += explorable_[i];
}

void CoverageTracker::Integrate(const ImageF32& range, const RayTable& rays, const SE3d& T_world_camera) {
  SIMSLAM_CHECK(range.width == rays.width && range.height == rays.height);
  const double res = observed_.resolution;
  const Eigen::Vector3d origin = T_world_camera.translation();
  const Eigen::Matrix3d R_world_camera = T_world_camera.rotation();
  const Eigen::Vector2d grid_origin = observed_.origin.head<2>();
  const int stride = scoring_.ray_stride;
  const int ox = static_cast<int>(std::floor((origin.x() - grid_origin.x()) / res));
  const int oy = static_cast<int>(std::floor((origin.y() - grid_origin.y()) / res));
  const auto inside = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < observed_.width && y < observed_.height;
  };
  for (int py = stride / 2; py < range.height; py += stride) {
    for (int px = stride / 2; px < range.width; px += stride) {
      const float r = range.at(px, py);
      const bool hit = r > 0.0f && r <= scoring_.max_range;
      const double length = hit ? r : scoring_.max_range;
      const Eigen::Vector3d d_world = R_world_camera * rays.at(px, py).cast<double>();
      const Eigen::Vector3d end = origin + length * d_world;
      // The part of the ray below the band's top: the free path a 2.5D map
      // can claim (above it the ray passes over whatever stands below).
      double t_free = 1.0;
      if (end.z() > band_max_ && origin.z() < band_max_)
        t_free = (band_max_ - origin.z()) / (end.z() - origin.z());
      if (origin.z() >= band_max_) t_free = 0.0;
      const Eigen::Vector2d a = (origin.head<2>() - grid_origin) / res;
      const Eigen::Vector2d b =
          (origin.head<2>() + t_free * (end.head<2>() - origin.head<2>()) - grid_origin) / res;
      // Amanatides-Woo traversal from a to b over the cells.
      int x = ox, y = oy;
      const int ex = static_cast<int>(std::floor(b.x())), ey = static_cast<int>(std::floor(b.y()));
      const Eigen::Vector2d delta = b - a;
      const int step_x = delta.x() > 0 ? 1 : -1, step_y = delta.y() > 0 ? 1 : -1;
      const double inf = std::numeric_limits<double>::infinity();
      const double t_dx = delta.x() != 0.0 ? std::abs(1.0 / delta.x()) : inf;
      const double t_dy = delta.y() != 0.0 ? std::abs(1.0 / delta.y()) : inf;
      double t_x = delta.x() != 0.0
                       ? ((step_x > 0 ? std::floor(a.x()) + 1.0 - a.x() : a.x() - std::floor(a.x())) * t_dx)
                       : inf;
      double t_y = delta.y() != 0.0
                       ? ((step_y > 0 ? std::floor(a.y()) + 1.0 - a.y() : a.y() - std::floor(a.y())) * t_dy)
                       : inf;
      const bool end_in_band = hit && end.z() >= band_min_ && end.z() <= band_max_;
      const bool end_floor = hit && end.z() < band_min_;
      while (true) {
        const bool last = x == ex && y == ey;
        // An obstacle's ray stops short of its cell, which the end point marks.
        if (!(last && end_in_band) && inside(x, y)) See(x, y, false);
        if (last || (t_x > 1.0 && t_y > 1.0)) break;
        if (t_x < t_y) {
          x += step_x;
          t_x += t_dx;
        } else {
          y += step_y;
          t_y += t_dy;
        }
      }
      if (t_free < 1.0 || !(end_in_band || end_floor)) continue;
      int cx = 0, cy = 0;
      if (observed_.WorldToCell(end.head<2>(), &cx, &cy)) See(cx, cy, end_in_band);
    }
  }
}

double AlignedAteRmse(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& truth) {
  SIMSLAM_CHECK(est.size() == truth.size());
  const size_t n = est.size();
  if (n < 3) return 0.0;
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (size_t i = 0; i < n; ++i) {
    src.col(static_cast<Eigen::Index>(i)) = est[i];
    dst.col(static_cast<Eigen::Index>(i)) = truth[i];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, /*with_scaling=*/false);
  const Eigen::Matrix3Xd aligned = (T.topLeftCorner<3, 3>() * src).colwise() + T.topRightCorner<3, 1>();
  return std::sqrt((aligned - dst).colwise().squaredNorm().sum() / static_cast<double>(n));
}

GridIoU CompareGrids(const OccupancyGrid& gt, const OccupancyGrid& map, const SE3d& T_world_map,
                     const std::vector<uint8_t>& seen) {
  SIMSLAM_CHECK(seen.size() == gt.cells.size());
  GridIoU iou;
  const SE3d T_map_world = T_world_map.Inverse();
  int inter_free = 0, union_free = 0, inter_occ = 0, union_occ = 0;
  for (int y = 0; y < gt.height; ++y) {
    for (int x = 0; x < gt.width; ++x) {
      const int8_t truth = gt.at(x, y);
      if (truth == OccupancyGrid::kUnknown) continue;
      const Eigen::Vector2d c = gt.CellCenter(x, y);
      const Eigen::Vector3d p_map =
          T_map_world * Eigen::Vector3d(c.x(), c.y(), T_world_map.translation().z());
      int mx = 0, my = 0;
      const int8_t estimate =
          map.WorldToCell(p_map.head<2>(), &mx, &my) ? map.at(mx, my) : int8_t{OccupancyGrid::kUnknown};
      const bool known = estimate != OccupancyGrid::kUnknown;
      if (!known && !seen[static_cast<size_t>(y) * gt.width + x]) continue;
      ++iou.cells;
      const bool gt_free = truth == OccupancyGrid::kFree, map_free = estimate == OccupancyGrid::kFree;
      const bool gt_occ = truth == OccupancyGrid::kOccupied, map_occ = estimate == OccupancyGrid::kOccupied;
      inter_free += gt_free && map_free;
      union_free += gt_free || map_free;
      inter_occ += gt_occ && map_occ;
      union_occ += gt_occ || map_occ;
    }
  }
  iou.free = union_free ? static_cast<double>(inter_free) / union_free : 0.0;
  iou.occupied = union_occ ? static_cast<double>(inter_occ) / union_occ : 0.0;
  iou.mean = 0.5 * (iou.free + iou.occupied);
  return iou;
}

}  // namespace simslam
