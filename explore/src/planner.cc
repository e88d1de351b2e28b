// A* and Dijkstra on the inflated costmap, 8-connected.
#include "simslam/explore/planner.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <utility>

namespace simslam {
namespace {

constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
constexpr double kSqrt2 = 1.4142135623730951;

// Open-list entry: priority first so the default pair ordering sorts by it.
using Entry = std::pair<float, int>;
using MinQueue = std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>>;

bool Enterable(const Costmap& costmap, int x, int y) {
  return costmap.InWindow(x, y) && !costmap.Lethal(x, y);
}

float StepCost(const Costmap& costmap, int x, int y, int direction, const PlannerOptions& options) {
  const double length = (direction < 4 ? 1.0 : kSqrt2) * costmap.frame.resolution;
  return static_cast<float>(length * (1.0 + options.inflation_weight * costmap.cost[costmap.Index(x, y)]));
}

// The cells from the source to `goal_index` by the predecessors, their
// centres and the geometric length; the caller sets the cost it searched.
Path TracePath(const Costmap& costmap, const std::vector<int>& parent, int goal_index) {
  Path path;
  for (int i = goal_index; i >= 0; i = parent[i])
    path.cells.emplace_back(i % costmap.width(), i / costmap.width());
  std::reverse(path.cells.begin(), path.cells.end());
  for (size_t k = 0; k < path.cells.size(); ++k) {
    path.points_world.push_back(costmap.frame.CellCenter(path.cells[k].x(), path.cells[k].y()));
    if (k > 0)
      path.length_m += (path.cells[k] - path.cells[k - 1]).cast<double>().norm() * costmap.frame.resolution;
  }
  return path;
}

}  // namespace

bool PlannerOptions::IsValid(std::string* why) const {
  if (!(inflation_weight >= 0.0)) {
    if (why) *why = "planner.inflation_weight: must be >= 0";
    return false;
  }
  if (!(escape_radius_m >= 0.0)) {
    if (why) *why = "planner.escape_radius_m: must be >= 0";
    return false;
  }
  return true;
}

std::optional<Eigen::Vector2i> SearchStart(const Costmap& costmap, const Eigen::Vector2i& start,
                                           const PlannerOptions& options) {
  if (Enterable(costmap, start.x(), start.y())) return start;
  const int r = static_cast<int>(std::ceil(options.escape_radius_m / costmap.frame.resolution));
  std::optional<Eigen::Vector2i> best;
  int best_d2 = r * r + 1;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const int d2 = dx * dx + dy * dy;
      if (d2 >= best_d2 || !Enterable(costmap, start.x() + dx, start.y() + dy)) continue;
      best_d2 = d2;
      best = Eigen::Vector2i(start.x() + dx, start.y() + dy);
    }
  }
  return best;
}

std::optional<Path> PlanAStar(const Costmap& costmap, const Eigen::Vector2i& start_cell,
                              const Eigen::Vector2i& goal, const PlannerOptions& options) {
  const std::optional<Eigen::Vector2i> start = SearchStart(costmap, start_cell, options);
  if (!start || !Enterable(costmap, goal.x(), goal.y())) return std::nullopt;
  const int w = costmap.width();
  const size_t n = static_cast<size_t>(w) * costmap.height();
  const double res = costmap.frame.resolution;
  // Octile distance: the cost of the best path without any inflation cost.
  auto heuristic = [&](int x, int y) {
    const int ax = std::abs(x - goal.x()), ay = std::abs(y - goal.y());
    return static_cast<float>(res * (std::max(ax, ay) + (kSqrt2 - 1.0) * std::min(ax, ay)));
  };
  std::vector<float> g(n, DistanceField::kInf);
  std::vector<int> parent(n, -1);
  std::vector<bool> closed(n, false);
  const int start_index = start->y() * w + start->x();
  const int goal_index = goal.y() * w + goal.x();
  g[start_index] = 0.0f;
  MinQueue open;
  open.emplace(heuristic(start->x(), start->y()), start_index);
  while (!open.empty()) {
    const int i = open.top().second;
    open.pop();
    if (closed[i]) continue;
    closed[i] = true;
    if (i == goal_index) {
      Path path = TracePath(costmap, parent, goal_index);
      path.cost_m = g[goal_index];
      return path;
    }
    const int x = i % w, y = i / w;
    for (int k = 0; k < 8; ++k) {
      const int nx = x + kDx[k], ny = y + kDy[k];
      if (!Enterable(costmap, nx, ny)) continue;
      const int j = ny * w + nx;
      if (closed[j]) continue;
      const float candidate = g[i] + StepCost(costmap, nx, ny, k, options);
      if (candidate >= g[j]) continue;
      g[j] = candidate;
      parent[j] = i;
      open.emplace(candidate + heuristic(nx, ny), j);
    }
  }
  return std::nullopt;
}

std::optional<DistanceField> ComputeDistanceField(const Costmap& costmap, const Eigen::Vector2i& start_cell,
                                                  const PlannerOptions& options) {
  const std::optional<Eigen::Vector2i> start = SearchStart(costmap, start_cell, options);
  if (!start) return std::nullopt;
  DistanceField field;
  field.width = costmap.width();
  field.height = costmap.height();
  field.source = *start;
  const int w = field.width;
  const size_t n = static_cast<size_t>(w) * field.height;
  field.cost_m.assign(n, DistanceField::kInf);
  field.parent.assign(n, -1);
  const int start_index = start->y() * w + start->x();
  field.cost_m[start_index] = 0.0f;
  MinQueue open;
  open.emplace(0.0f, start_index);
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > field.cost_m[i]) continue;  // a stale entry: the cell was reached cheaper since
    const int x = i % w, y = i / w;
    for (int k = 0; k < 8; ++k) {
      const int nx = x + kDx[k], ny = y + kDy[k];
      if (!Enterable(costmap, nx, ny)) continue;
      const int j = ny * w + nx;
      const float candidate = d + StepCost(costmap, nx, ny, k, options);
      if (candidate >= field.cost_m[j]) continue;
      field.cost_m[j] = candidate;
      field.parent[j] = i;
      open.emplace(candidate, j);
    }
  }
  return field;
}

std::optional<Path> DistanceField::PathTo(const Costmap& costmap, const Eigen::Vector2i& goal) const {
  if (goal.x() < 0 || goal.y() < 0 || goal.x() >= width || goal.y() >= height ||
      !Reachable(goal.x(), goal.y())) {
    return std::nullopt;
  }
  Path path = TracePath(costmap, parent, goal.y() * width + goal.x());
  path.cost_m = Cost(goal.x(), goal.y());
  return path;
}

}  // namespace simslam
