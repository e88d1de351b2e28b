// Inflated costmap: exact Euclidean distance transform over the search
// window, then lethal / inflation / unknown costs per cell.
#include "simslam/explore/costmap.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace simslam {
namespace {

// Stands in for +inf inside the transform: inf - inf would make the
// parabola intersections NaN. Anything this large is "no seed".
constexpr double kFar = 1e20;

// 1D squared distance transform of f (n samples) into d, by the lower
// envelope of the parabolas (q - v)^2 + f(v). v and z are scratch (n and n + 1).
void Transform1d(const double* f, int n, double* d, int* v, double* z) {
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  auto intersection = [&](int q, int p) {
    return ((f[q] + static_cast<double>(q) * q) - (f[p] + static_cast<double>(p) * p)) / (2.0 * (q - p));
  };
  for (int q = 1; q < n; ++q) {
    // z[0] = -inf ends the loop at k = 0: s is finite since f is (kFar).
    double s = intersection(q, v[k]);
    while (s <= z[k]) s = intersection(q, v[--k]);
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = q - v[k];
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

bool CostmapOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (!(robot_radius_m >= 0.0)) return fail("costmap.robot_radius_m: must be >= 0");
  if (!(inflation_radius_m >= 0.0)) return fail("costmap.inflation_radius_m: must be >= 0");
  if (!(inflation_decay_per_m >= 0.0)) return fail("costmap.inflation_decay_per_m: must be >= 0");
  if (!(unknown_cost >= 0.0 && unknown_cost <= 1.0)) return fail("costmap.unknown_cost: must be in [0, 1]");
  if (!(window_margin_m >= 0.0)) return fail("costmap.window_margin_m: must be >= 0");
  return true;
}

std::vector<float> SquaredDistanceTransform(const std::vector<bool>& seed, int w, int h) {
  std::vector<double> image(static_cast<size_t>(w) * h);
  for (size_t i = 0; i < image.size(); ++i) image[i] = seed[i] ? 0.0 : kFar;
  const int n = std::max(w, h);
  std::vector<double> f(n), d(n), z(n + 1);
  std::vector<int> v(n);
  for (int x = 0; x < w; ++x) {
    for (int y = 0; y < h; ++y) f[y] = image[static_cast<size_t>(y) * w + x];
    Transform1d(f.data(), h, d.data(), v.data(), z.data());
    for (int y = 0; y < h; ++y) image[static_cast<size_t>(y) * w + x] = d[y];
  }
  std::vector<float> out(image.size());
  for (int y = 0; y < h; ++y) {
    const double* row = &image[static_cast<size_t>(y) * w];
    Transform1d(row, w, d.data(), v.data(), z.data());
    for (int x = 0; x < w; ++x) {
      out[static_cast<size_t>(y) * w + x] =
          d[x] >= kFar / 2 ? std::numeric_limits<float>::infinity() : static_cast<float>(d[x]);
    }
  }
  return out;
}

Costmap BuildCostmap(const OccupancyGrid& grid, const CostmapOptions& options) {
  Costmap costmap;
  costmap.frame.width = grid.width;
  costmap.frame.height = grid.height;
  costmap.frame.resolution = grid.resolution;
  costmap.frame.origin = grid.origin;
  costmap.occupancy = grid.cells;
  const size_t n = grid.cells.size();
  const float outside_cost =
      options.unknown_is_lethal ? Costmap::kLethal : static_cast<float>(options.unknown_cost);
  costmap.cost.assign(n, outside_cost);
  costmap.obstacle_distance_m.assign(n, std::numeric_limits<float>::infinity());

  int kx0 = grid.width, ky0 = grid.height, kx1 = -1, ky1 = -1;
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      if (grid.at(x, y) == OccupancyGrid::kUnknown) continue;
      kx0 = std::min(kx0, x);
      kx1 = std::max(kx1, x);
      ky0 = std::min(ky0, y);
      ky1 = std::max(ky1, y);
    }
  }
  if (kx1 < 0) return costmap;  // nothing known: an empty window
  const int margin = static_cast<int>(std::ceil(options.window_margin_m / grid.resolution));
  costmap.x0 = std::max(0, kx0 - margin);
  costmap.y0 = std::max(0, ky0 - margin);
  costmap.x1 = std::min(grid.width, kx1 + 1 + margin);
  costmap.y1 = std::min(grid.height, ky1 + 1 + margin);
  const int w = costmap.x1 - costmap.x0, h = costmap.y1 - costmap.y0;

  std::vector<bool> occupied(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      occupied[static_cast<size_t>(y) * w + x] =
          grid.at(x + costmap.x0, y + costmap.y0) == OccupancyGrid::kOccupied;
    }
  }
  const std::vector<float> squared = SquaredDistanceTransform(occupied, w, h);
  const double r = options.robot_radius_m;
  const double r_inflated = options.robot_radius_m + options.inflation_radius_m;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = costmap.Index(x + costmap.x0, y + costmap.y0);
      const double d =
          std::sqrt(static_cast<double>(squared[static_cast<size_t>(y) * w + x])) * grid.resolution;
      costmap.obstacle_distance_m[i] = static_cast<float>(d);
      const int8_t cell = grid.cells[i];
      if (cell == OccupancyGrid::kOccupied || d < r ||
          (cell == OccupancyGrid::kUnknown && options.unknown_is_lethal)) {
        costmap.cost[i] = Costmap::kLethal;
        continue;
      }
      double cost = d < r_inflated ? std::exp(-options.inflation_decay_per_m * (d - r)) : 0.0;
      if (cell == OccupancyGrid::kUnknown) cost = std::max(cost, options.unknown_cost);
      costmap.cost[i] = static_cast<float>(cost);
    }
  }
  return costmap;
}

}  // namespace simslam
