// 2D occupancy grids and the ROS map_server format (PGM + YAML).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace simslam {

struct OccupancyGrid {
  enum Cell : int8_t { kUnknown = -1, kFree = 0, kOccupied = 100 };

  int width = 0;                                     // cells along x
  int height = 0;                                    // cells along y
  double resolution = 0.05;                          // metres per cell
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // x, y, yaw of cell (0, 0)'s lower-left corner
  std::vector<int8_t> cells;                         // row-major, row 0 at origin y (bottom)

  OccupancyGrid() = default;
  OccupancyGrid(int w, int h, double res, const Eigen::Vector2d& origin_xy);
  int8_t& at(int x, int y) { return cells[static_cast<size_t>(y) * width + x]; }
  int8_t at(int x, int y) const { return cells[static_cast<size_t>(y) * width + x]; }
  // Cell containing world point (x, y); false outside the grid. A non-zero
  // yaw rotates the grid about its origin (map_server's origin pose).
  bool WorldToCell(const Eigen::Vector2d& p_world, int* cx, int* cy) const;
  Eigen::Vector2d CellCenter(int cx, int cy) const;
  bool operator==(const OccupancyGrid& other) const = default;
};

// Writes BASE.pgm (P5, 254 free / 0 occupied / 205 unknown, top row = max y)
// and BASE.yaml (image, resolution, origin, negate 0, occupied_thresh 0.65,
// free_thresh 0.196), atomically. `yaml_path` ends in .yaml.
void WriteMapServerGrid(const std::string& yaml_path, const OccupancyGrid& grid);
// Reads a map_server YAML and its PGM (P5 or P2, path relative to the YAML),
// trinary interpretation; InputError "file:line: field: problem" on bad input.
OccupancyGrid ReadMapServerGrid(const std::string& yaml_path);

}  // namespace simslam
