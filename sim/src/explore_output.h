// The images and the report of an exploration run: coverage over steps, the
// top-down view of the GT grid with what was explored, and report.html.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "simslam/core/grid.h"

namespace simslam::sim_internal {

// One row of coverage.csv: the state once the step's frame is observed.
struct CoverageRow {
  int step = 0;
  double t_s = 0.0;  // simulated seconds since the start
  double coverage_m2 = 0.0;
  double coverage = 0.0;  // fraction of the explorable area
  int collisions = 0;     // so far
  double path_m = 0.0;    // so far
};

std::string CoverageCsv(const std::vector<CoverageRow>& rows);

// Coverage (%) over steps, axes with ticks and labels, 50 % and 90 % lines.
void WriteCoveragePlot(const std::string& path, const std::vector<CoverageRow>& rows);

struct TopDownLayers {
  const OccupancyGrid* gt = nullptr;  // free light, occupied dark, unknown grey
  const std::vector<uint8_t>* explorable = nullptr;
  const std::vector<uint8_t>* seen = nullptr;           // explored = explorable and seen, tinted
  std::vector<Eigen::Vector2d> true_path;               // world x-y
  std::vector<Eigen::Vector2d> estimated_path;          // world x-y (SLAM poses through the start link)
  std::vector<std::vector<Eigen::Vector2d>> frontiers;  // cells' world centres, per frontier
};

// The GT grid top-down (north up, `scale` pixels per cell).
void WriteTopDown(const std::string& path, const TopDownLayers& layers, int scale = 4);

// Self-contained report.html: the metrics table and both PNGs inline (base64).
void WriteReport(const std::string& path, const std::string& title,
                 const std::vector<std::pair<std::string, std::string>>& metrics,
                 const std::vector<std::string>& png_paths);

}  // namespace simslam::sim_internal
