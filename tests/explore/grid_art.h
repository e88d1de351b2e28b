// Hand-drawn occupancy grids for the explore tests: one string per row, the
// first string the top row (largest y), '.' free, '#' occupied, '?' unknown.
#pragma once

#include <string>
#include <vector>

#include "simslam/core/grid.h"

namespace simslam::testing {

inline OccupancyGrid GridFromArt(const std::vector<std::string>& rows, double resolution) {
  const int h = static_cast<int>(rows.size());
  const int w = static_cast<int>(rows.front().size());
  OccupancyGrid grid(w, h, resolution, Eigen::Vector2d::Zero());
  for (int r = 0; r < h; ++r) {
    for (int x = 0; x < w; ++x) {
      const char c = rows[r][x];
      grid.at(x, h - 1 - r) = c == '#'   ? OccupancyGrid::kOccupied
                              : c == '?' ? OccupancyGrid::kUnknown
                                         : OccupancyGrid::kFree;
    }
  }
  return grid;
}

}  // namespace simslam::testing
