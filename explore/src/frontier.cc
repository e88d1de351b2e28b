// Wavefront frontier detection, clustering, goal points and utilities.
#include "simslam/explore/frontier.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>

namespace simslam {
namespace {

constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

bool Inside(const OccupancyGrid& grid, int x, int y) {
  return x >= 0 && y >= 0 && x < grid.width && y < grid.height;
}
bool Free(const OccupancyGrid& grid, int x, int y) {
  return Inside(grid, x, y) && grid.at(x, y) == OccupancyGrid::kFree;
}

// The free cell the wavefront starts from: the robot's, or the nearest free
// one within `radius` cells (the SLAM rarely maps the floor under the robot).
std::optional<Eigen::Vector2i> FreeStart(const OccupancyGrid& grid, const Eigen::Vector2i& robot,
                                         int radius) {
  if (Free(grid, robot.x(), robot.y())) return robot;
  std::optional<Eigen::Vector2i> best;
  int best_d2 = radius * radius + 1;
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const int d2 = dx * dx + dy * dy;
      if (d2 >= best_d2 || !Free(grid, robot.x() + dx, robot.y() + dy)) continue;
      best_d2 = d2;
      best = Eigen::Vector2i(robot.x() + dx, robot.y() + dy);
    }
  }
  return best;
}

}  // namespace

bool FrontierOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (unknown_neighbourhood != 4 && unknown_neighbourhood != 8)
    return fail("frontier.unknown_neighbourhood: must be 4 or 8");
  if (!(min_frontier_size_m >= 0.0)) return fail("frontier.min_frontier_size_m: must be >= 0");
  if (!(gain_scale >= 0.0)) return fail("frontier.gain_scale: must be >= 0");
  if (!(potential_scale >= 0.0)) return fail("frontier.potential_scale: must be >= 0");
  if (!(goal_search_radius_m >= 0.0)) return fail("frontier.goal_search_radius_m: must be >= 0");
  return true;
}

bool IsFrontierCell(const OccupancyGrid& grid, int x, int y, int neighbourhood) {
  if (!Free(grid, x, y)) return false;
  for (int k = 0; k < neighbourhood; ++k) {
    const int nx = x + kDx[k], ny = y + kDy[k];
    if (Inside(grid, nx, ny) && grid.at(nx, ny) == OccupancyGrid::kUnknown) return true;
  }
  return false;
}

std::vector<Frontier> FindFrontiers(const OccupancyGrid& grid, const Eigen::Vector2i& robot_cell,
                                    const FrontierOptions& options, const DistanceField* field) {
  std::vector<Frontier> frontiers;
  if (grid.width <= 0 || grid.height <= 0) return frontiers;
  const int search_radius = static_cast<int>(std::ceil(options.goal_search_radius_m / grid.resolution));
  const std::optional<Eigen::Vector2i> start = FreeStart(grid, robot_cell, search_radius);
  if (!start) return frontiers;

  // The wavefront: every free cell reachable from the start, in BFS order.
  const int w = grid.width;
  std::vector<uint8_t> visited(grid.cells.size(), 0);
  std::vector<int> order;
  order.push_back(start->y() * w + start->x());
  visited[order.back()] = 1;
  for (size_t head = 0; head < order.size(); ++head) {
    const int x = order[head] % w, y = order[head] / w;
    for (int k = 0; k < 8; ++k) {
      const int nx = x + kDx[k], ny = y + kDy[k];
      if (!Free(grid, nx, ny) || visited[ny * w + nx]) continue;
      visited[ny * w + nx] = 1;
      order.push_back(ny * w + nx);
    }
  }

  // Clusters: 8-connected frontier cells among the reachable ones (a free
  // cell's free 8-neighbour is reachable too, so the cluster stays inside).
  std::vector<uint8_t> clustered(grid.cells.size(), 0);
  std::deque<int> queue;
  for (const int seed : order) {
    if (clustered[seed] || !IsFrontierCell(grid, seed % w, seed / w, options.unknown_neighbourhood)) continue;
    Frontier frontier;
    clustered[seed] = 1;
    queue.push_back(seed);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    while (!queue.empty()) {
      const int i = queue.front();
      queue.pop_front();
      const int x = i % w, y = i / w;
      frontier.cells.emplace_back(x, y);
      sum += grid.CellCenter(x, y);
      for (int k = 0; k < 8; ++k) {
        const int nx = x + kDx[k], ny = y + kDy[k];
        if (!Inside(grid, nx, ny) || clustered[ny * w + nx] ||
            !IsFrontierCell(grid, nx, ny, options.unknown_neighbourhood)) {
          continue;
        }
        clustered[ny * w + nx] = 1;
        queue.push_back(ny * w + nx);
      }
    }
    frontier.size_m = static_cast<double>(frontier.cells.size()) * grid.resolution;
    // A cluster of exactly the minimum size is kept despite rounding.
    if (frontier.size_m < options.min_frontier_size_m - 1e-9) continue;
    frontier.centroid_world = sum / static_cast<double>(frontier.cells.size());

    // Goal: the cell nearest the centroid, among those the planner can reach.
    auto reachable = [&](int x, int y) { return field == nullptr || field->Reachable(x, y); };
    double best = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2i& c : frontier.cells) {
      const double d2 = (grid.CellCenter(c.x(), c.y()) - frontier.centroid_world).squaredNorm();
      if (d2 < best && reachable(c.x(), c.y())) {
        best = d2;
        frontier.goal_cell = c;
      }
    }
    if (!std::isfinite(best)) {
      int cx = 0, cy = 0;
      if (!grid.WorldToCell(frontier.centroid_world, &cx, &cy)) continue;
      const double limit2 = options.goal_search_radius_m * options.goal_search_radius_m;
      for (int dy = -search_radius; dy <= search_radius; ++dy) {
        for (int dx = -search_radius; dx <= search_radius; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if (!Inside(grid, x, y) || !reachable(x, y)) continue;
          const double d2 = (grid.CellCenter(x, y) - frontier.centroid_world).squaredNorm();
          if (d2 <= limit2 && d2 < best) {
            best = d2;
            frontier.goal_cell = Eigen::Vector2i(x, y);
          }
        }
      }
      if (!std::isfinite(best)) continue;  // unreachable for the robot's footprint
    }
    frontier.goal_world = grid.CellCenter(frontier.goal_cell.x(), frontier.goal_cell.y());
    frontier.path_cost_m = field ? field->Cost(frontier.goal_cell.x(), frontier.goal_cell.y()) : 0.0;
    frontier.utility = options.gain_scale * frontier.size_m - options.potential_scale * frontier.path_cost_m;
    frontiers.push_back(std::move(frontier));
  }
  // Stable: equal utilities keep the wavefront's (nearest first) order.
  std::stable_sort(frontiers.begin(), frontiers.end(),
                   [](const Frontier& a, const Frontier& b) { return a.utility > b.utility; });
  return frontiers;
}

}  // namespace simslam
