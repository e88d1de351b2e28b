// Tour planning on an occupancy grid of the free floor (see tour.h).
#include "simslam/trajectories/tour.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <queue>
#include <sstream>

#include "simslam/core/error.h"
#include "simslam/core/rng.h"
#include "simslam/trajectories/spline.h"

namespace simslam {
namespace {

constexpr double kCostRange = 1.0;     // m: clearance beyond this costs nothing extra
constexpr double kCenterWeight = 2.0;  // extra cost per metre next to an obstacle, pulls routes to the middle
constexpr double kDoorDepth = 0.4;     // m either side of a door's wall line counted as doorway
constexpr double kCornerJitter = 0.15;  // m, seeded offset of each loop corner
constexpr double kMinGoalSpacing = 0.3;
constexpr double kSplineStep = 0.05;  // m between spline samples when verifying
constexpr int kMaxRefinements = 64;

// The margin the keep-out spots add at p (overlapping spots add up), on the
// grid or on the spline.
double KeepOutMargin(const std::vector<TourKeepOut>& keep_out, const Eigen::Vector2d& p, bool grid) {
  double extra = 0.0;
  for (const TourKeepOut& k : keep_out) {
    if ((!grid || k.grid) && (p - k.center).norm() <= k.radius) extra += k.extra_margin;
  }
  return extra;
}

struct Cell {
  int x = 0, y = 0;
  bool operator==(const Cell&) const = default;
};

class FloorGrid {
 public:
  FloorGrid(const Scene& scene, const CollisionChecker& checker, const TourOptions& options,
            const std::vector<TourKeepOut>& keep_out, double floor_z)
      : resolution_(options.resolution) {
    Box3 box;
    for (const Room& room : scene.rooms) {
      box.Extend(Eigen::Vector3f(room.min.x(), room.min.y(), 0.f));
      box.Extend(Eigen::Vector3f(room.max.x(), room.max.y(), 0.f));
    }
    origin_ = box.min.head<2>().cast<double>() - Eigen::Vector2d::Constant(2.0 * resolution_);
    width_ = static_cast<int>(std::ceil((box.max.x() - box.min.x()) / resolution_)) + 4;
    height_ = static_cast<int>(std::ceil((box.max.y() - box.min.y()) / resolution_)) + 4;
    free_.assign(static_cast<size_t>(width_) * height_, 0);
    clearance_.assign(free_.size(), 0.f);
    const double camera_z = floor_z + options.camera_height;
    // The band from just above the floor's own clearance to the camera: a
    // table top or a shelf below the camera blocks a cell as a wall does.
    const auto band_for = [&](double required) {
      std::vector<double> band;
      const double lowest = std::min(camera_z, floor_z + required + 0.01);
      const int layers =
          std::max(1, static_cast<int>(std::ceil((camera_z - lowest) / options.clearance)) + 1);
      for (int k = 0; k < layers; ++k) {
        band.push_back(layers == 1 ? camera_z : lowest + (camera_z - lowest) * k / (layers - 1));
      }
      return band;
    };
    const std::vector<double> common_band = band_for(options.clearance + options.margin);
    tbb::parallel_for(0, height_, [&](int y) {
      for (int x = 0; x < width_; ++x) {
        const Eigen::Vector2d p = Center({x, y});
        if (!InRegion(scene, p)) continue;
        const double extra = KeepOutMargin(keep_out, p, /*grid=*/true);
        const double required = options.clearance + options.margin + extra;
        const std::vector<double> band = extra > 0.0 ? band_for(required) : common_band;
        bool free = true;
        for (double z : band) {
          if (z == camera_z) continue;
          if (checker.Clearance(Eigen::Vector3d(p.x(), p.y(), z), required) < required) {
            free = false;
            break;
          }
        }
        const double at_camera = checker.Clearance(Eigen::Vector3d(p.x(), p.y(), camera_z), kCostRange);
        const size_t i = Index({x, y});
        clearance_[i] = static_cast<float>(at_camera);
        free_[i] = free && at_camera >= required;
      }
    });
  }

  Eigen::Vector2d Center(const Cell& c) const {
    return origin_ + resolution_ * Eigen::Vector2d(c.x + 0.5, c.y + 0.5);
  }
  Cell CellAt(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d q = (p - origin_) / resolution_;
    return {std::clamp(static_cast<int>(std::floor(q.x())), 0, width_ - 1),
            std::clamp(static_cast<int>(std::floor(q.y())), 0, height_ - 1)};
  }
  bool Inside(const Cell& c) const { return c.x >= 0 && c.y >= 0 && c.x < width_ && c.y < height_; }
  size_t Index(const Cell& c) const { return static_cast<size_t>(c.y) * width_ + c.x; }
  bool Free(const Cell& c) const { return Inside(c) && free_[Index(c)]; }
  double Cost(const Cell& c) const {
    return 1.0 + kCenterWeight * (1.0 - std::min<double>(clearance_[Index(c)], kCostRange) / kCostRange);
  }
  size_t size() const { return free_.size(); }
  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }

  // Whether one step from c by (dx, dy) stays on free cells: 8 neighbours,
  // no diagonal squeezing between two blocked cells.
  bool CanStep(const Cell& c, int dx, int dy) const {
    if ((dx == 0 && dy == 0) || !Free({c.x + dx, c.y + dy})) return false;
    return dx == 0 || dy == 0 || (Free({c.x + dx, c.y}) && Free({c.x, c.y + dy}));
  }

  // Connected components of free cells under CanStep, so that A* connects
  // any two cells of one component; -1 = blocked.
  std::vector<int> Components() const {
    std::vector<int> label(size(), -1);
    int next = 0;
    for (int y = 0; y < height_; ++y) {
      for (int x = 0; x < width_; ++x) {
        if (!Free({x, y}) || label[Index({x, y})] >= 0) continue;
        std::vector<Cell> stack{{x, y}};
        label[Index({x, y})] = next;
        while (!stack.empty()) {
          const Cell c = stack.back();
          stack.pop_back();
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              const Cell n{c.x + dx, c.y + dy};
              if (CanStep(c, dx, dy) && label[Index(n)] < 0) label[Index(n)] = next, stack.push_back(n);
            }
          }
        }
        ++next;
      }
    }
    return label;
  }

  // Every point sampled at a quarter cell along a -> b lies in a free cell.
  bool LineOfSight(const Cell& a, const Cell& b) const {
    const Eigen::Vector2d pa = Center(a), pb = Center(b);
    const int steps = static_cast<int>(std::ceil((pb - pa).norm() / (0.25 * resolution_))) + 1;
    for (int k = 0; k <= steps; ++k) {
      if (!Free(CellAt(pa + (pb - pa) * (static_cast<double>(k) / steps)))) return false;
    }
    return true;
  }

  // A* over CanStep's moves.
  std::vector<Cell> Plan(const Cell& from, const Cell& to) const {
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> g(size(), inf);
    std::vector<int64_t> parent(size(), -1);
    using Entry = std::pair<double, int64_t>;  // (f, index): ties broken by index, deterministically
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
    auto heuristic = [&](const Cell& c) {
      const double dx = std::abs(c.x - to.x), dy = std::abs(c.y - to.y);
      return resolution_ * (std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy));
    };
    g[Index(from)] = 0.0;
    open.push({heuristic(from), static_cast<int64_t>(Index(from))});
    while (!open.empty()) {
      const auto [f, index] = open.top();
      open.pop();
      const Cell c{static_cast<int>(index % width_), static_cast<int>(index / width_)};
      if (c == to) break;
      if (f > g[index] + heuristic(c) + 1e-12) continue;  // stale entry
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Cell n{c.x + dx, c.y + dy};
          if (!CanStep(c, dx, dy)) continue;
          const double step = resolution_ * ((dx != 0 && dy != 0) ? std::sqrt(2.0) : 1.0);
          const double candidate = g[index] + step * 0.5 * (Cost(c) + Cost(n));
          if (candidate < g[Index(n)]) {
            g[Index(n)] = candidate;
            parent[Index(n)] = index;
            open.push({candidate + heuristic(n), static_cast<int64_t>(Index(n))});
          }
        }
      }
    }
    std::vector<Cell> path;
    if (g[Index(to)] == inf) return path;
    for (int64_t i = static_cast<int64_t>(Index(to)); i >= 0; i = parent[i]) {
      path.push_back({static_cast<int>(i % width_), static_cast<int>(i / width_)});
    }
    std::reverse(path.begin(), path.end());
    return path;
  }

 private:
  static bool InRegion(const Scene& scene, const Eigen::Vector2d& p) {
    for (const Room& room : scene.rooms) {
      if (p.x() >= room.min.x() && p.x() <= room.max.x() && p.y() >= room.min.y() && p.y() <= room.max.y()) {
        return true;
      }
    }
    for (const Door& door : scene.doors) {
      const Eigen::Vector2d d = (p - door.center.cast<double>()).cwiseAbs();
      const double along = door.along_x ? d.x() : d.y(), across = door.along_x ? d.y() : d.x();
      if (along <= 0.5 * door.width && across <= kDoorDepth) return true;
    }
    return false;
  }

  double resolution_;
  Eigen::Vector2d origin_;
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> free_;
  std::vector<float> clearance_;  // at camera height, capped at kCostRange
};

// The free cell of the main component nearest to p inside the room, if any.
std::optional<Cell> NearestFreeInRoom(const FloorGrid& grid, const std::vector<int>& component, int main,
                                      const Room& room, const Eigen::Vector2d& p) {
  const Cell lo = grid.CellAt(room.min.cast<double>()), hi = grid.CellAt(room.max.cast<double>());
  std::optional<Cell> best;
  double best_d = std::numeric_limits<double>::infinity();
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      if (component[grid.Index({x, y})] != main) continue;
      const double d = (grid.Center({x, y}) - p).squaredNorm();
      if (d < best_d) best_d = d, best = Cell{x, y};
    }
  }
  return best;
}

// Loop corners of a room: its rectangle inset by a quarter of each side (at
// least the planning clearance plus a little), collapsed to the centre line
// where the room is too narrow for a loop.
std::vector<Eigen::Vector2d> LoopCorners(const Room& room, double required, Rng* rng) {
  const Eigen::Vector2d lo = room.min.cast<double>(), hi = room.max.cast<double>();
  const Eigen::Vector2d size = hi - lo, center = 0.5 * (lo + hi);
  Eigen::Vector2d half;
  for (int axis = 0; axis < 2; ++axis) {
    const double inset = std::max(required + 0.2, 0.25 * size[axis]);
    half[axis] = std::max(0.0, 0.5 * size[axis] - inset);
  }
  std::vector<Eigen::Vector2d> corners;
  for (const Eigen::Vector2d& sign :
       {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1), Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1)}) {
    const Eigen::Vector2d jitter(rng->Uniform(-kCornerJitter, kCornerJitter),
                                 rng->Uniform(-kCornerJitter, kCornerJitter));
    const Eigen::Vector2d corner = center + sign.cwiseProduct(half) + jitter;
    if (corners.empty() || (corner - corners.back()).norm() >= kMinGoalSpacing) corners.push_back(corner);
  }
  if (corners.size() > 1 && (corners.front() - corners.back()).norm() < kMinGoalSpacing) corners.pop_back();
  return corners;
}

// Tours assume the flat floor of a procedural scene. Furniture stands on it,
// so the lowest surface seen straight down from a grid of points under the
// ceiling is the floor (the scene's lowest point can be a slab's underside).
double FloorHeight(const CollisionChecker& checker, const Room& room) {
  constexpr int kProbes = 5;
  const double top = checker.bounds().Empty() ? 0.0 : checker.bounds().min.z() + room.wall_height - 0.05;
  double floor_z = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kProbes; ++i) {
    for (int j = 0; j < kProbes; ++j) {
      const Eigen::Vector2d p =
          room.min.cast<double>() +
          (room.max - room.min).cast<double>().cwiseProduct(Eigen::Vector2d(i + 0.5, j + 0.5) / kProbes);
      if (const std::optional<double> z = checker.FloorHeight({p.x(), p.y(), top}))
        floor_z = std::min(floor_z, *z);
    }
  }
  return std::isfinite(floor_z) ? floor_z : 0.0;
}

// Depth-first room order over the door graph, the nearest door first.
std::vector<int> RoomOrder(const Scene& scene, int start, int max_rooms) {
  std::vector<int> order;
  std::vector<bool> seen(scene.rooms.size(), false);
  auto visit = [&](auto&& self, int room) -> void {
    if (max_rooms > 0 && static_cast<int>(order.size()) >= max_rooms) return;
    seen[room] = true;
    order.push_back(room);
    const Eigen::Vector2f center = 0.5f * (scene.rooms[room].min + scene.rooms[room].max);
    std::vector<std::pair<float, int>> next;  // (distance to the door, neighbour)
    for (const Door& door : scene.doors) {
      const int other = door.room_a == room ? door.room_b : (door.room_b == room ? door.room_a : -1);
      if (other >= 0 && other < static_cast<int>(scene.rooms.size())) {
        next.push_back({(door.center - center).norm(), other});
      }
    }
    std::sort(next.begin(), next.end());
    for (const auto& [distance, other] : next) {
      if (!seen[other]) self(self, other);
    }
  };
  visit(visit, start);
  return order;
}

}  // namespace

bool TourOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (max_rooms < 0) return fail("max_rooms must be >= 0 (0 = all)");
  if (!(clearance > 0.0)) return fail("clearance must be > 0 for a tour");
  if (!(margin >= 0.0)) return fail("margin must be >= 0");
  if (!(resolution > 0.0 && resolution <= 0.5 * clearance))
    return fail("resolution must be in (0, clearance / 2]");
  if (!(camera_height >= clearance + margin)) {
    return fail("camera_height must be >= clearance + margin (the floor is a surface too)");
  }
  return true;
}

struct TourGridCache::Impl {
  struct Entry {
    const CollisionChecker* checker;
    double floor_z, clearance, margin, camera_height, resolution;
    std::vector<TourKeepOut> keep_out;
    std::shared_ptr<const FloorGrid> grid;

    bool Matches(const CollisionChecker& c, const TourOptions& o, const std::vector<TourKeepOut>& k,
                 double z) const {
      const auto same = [](const TourKeepOut& a, const TourKeepOut& b) {
        return a.center == b.center && a.radius == b.radius && a.extra_margin == b.extra_margin &&
               a.grid == b.grid;
      };
      return checker == &c && floor_z == z && clearance == o.clearance && margin == o.margin &&
             camera_height == o.camera_height && resolution == o.resolution &&
             std::equal(keep_out.begin(), keep_out.end(), k.begin(), k.end(), same);
    }
  };
  std::vector<Entry> entries;

  std::shared_ptr<const FloorGrid> Get(const Scene& scene, const CollisionChecker& checker,
                                       const TourOptions& options, const std::vector<TourKeepOut>& keep_out,
                                       double floor_z) {
    for (const Entry& e : entries) {
      if (e.Matches(checker, options, keep_out, floor_z)) return e.grid;
    }
    auto grid = std::make_shared<const FloorGrid>(scene, checker, options, keep_out, floor_z);
    entries.push_back({&checker, floor_z, options.clearance, options.margin, options.camera_height,
                       options.resolution, keep_out, grid});
    return grid;
  }
};

TourGridCache::TourGridCache() : impl_(std::make_unique<Impl>()) {}
TourGridCache::~TourGridCache() = default;

TourPlan PlanTour(const Scene& scene, const CollisionChecker& checker, const TourOptions& options,
                  const std::vector<TourKeepOut>& keep_out, TourGridCache* grids) {
  SIMSLAM_CHECK(options.IsValid(nullptr));
  TourPlan plan;
  auto fail = [&plan](const std::string& message) {
    plan.message = message;
    return plan;
  };
  if (scene.rooms.empty()) return fail("a tour needs a scene with rooms and doors (a procedural scene)");
  int start = 0;
  if (!options.start_room.empty()) {
    const auto it = std::find_if(scene.rooms.begin(), scene.rooms.end(),
                                 [&](const Room& r) { return r.name == options.start_room; });
    if (it == scene.rooms.end()) {
      std::string names;
      for (const Room& r : scene.rooms) names += (names.empty() ? "" : ", ") + r.name;
      return fail("no room named '" + options.start_room + "' (rooms: " + names + ")");
    }
    start = static_cast<int>(it - scene.rooms.begin());
  }
  const Room& start_room = scene.rooms[start];

  const double floor_z = FloorHeight(checker, start_room);
  const double required = options.clearance + options.margin;
  const std::shared_ptr<const FloorGrid> shared_grid =
      grids ? grids->impl_->Get(scene, checker, options, keep_out, floor_z)
            : std::make_shared<const FloorGrid>(scene, checker, options, keep_out, floor_z);
  const FloorGrid& grid = *shared_grid;
  const std::vector<int> component = grid.Components();
  const Eigen::Vector2d start_center = 0.5 * (start_room.min + start_room.max).cast<double>();
  // The walkable area is the start room's largest free component.
  std::vector<int> count(grid.size(), 0);
  const Cell lo = grid.CellAt(start_room.min.cast<double>()), hi = grid.CellAt(start_room.max.cast<double>());
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      if (component[grid.Index({x, y})] >= 0) ++count[component[grid.Index({x, y})]];
    }
  }
  const int main = static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin());
  std::ostringstream clearance_text;
  clearance_text.precision(2);
  clearance_text << std::fixed << options.clearance;
  if (count[main] == 0) {
    return fail("room '" + start_room.name + "' has no free floor " + clearance_text.str() +
                " m from walls and furniture");
  }

  // Goals: the start, then each room's loop (beginning at the corner nearest
  // to where the tour stands), then the start again for a closed loop.
  std::vector<Cell> goals{*NearestFreeInRoom(grid, component, main, start_room, start_center)};
  const Rng rng(options.seed);
  for (int room_index : RoomOrder(scene, start, options.max_rooms)) {
    const Room& room = scene.rooms[room_index];
    Rng room_rng = rng.Fork(static_cast<uint64_t>(room_index));
    std::vector<Eigen::Vector2d> corners = LoopCorners(room, required, &room_rng);
    if (room_rng.Bernoulli(0.5)) std::reverse(corners.begin(), corners.end());
    std::vector<Cell> loop;
    for (const Eigen::Vector2d& corner : corners) {
      const std::optional<Cell> cell = NearestFreeInRoom(grid, component, main, room, corner);
      if (!cell) {
        return fail("room '" + room.name + "' cannot be reached keeping " + clearance_text.str() +
                    " m from walls and furniture (door too narrow or blocked)");
      }
      if (loop.empty() || !(loop.back() == *cell)) loop.push_back(*cell);
    }
    const Eigen::Vector2d here = grid.Center(goals.back());
    const auto first = std::min_element(loop.begin(), loop.end(), [&](const Cell& a, const Cell& b) {
      return (grid.Center(a) - here).squaredNorm() < (grid.Center(b) - here).squaredNorm();
    });
    std::rotate(loop.begin(), first, loop.end());
    if (loop.size() > 2) loop.push_back(loop.front());
    goals.insert(goals.end(), loop.begin(), loop.end());
    plan.rooms_visited.push_back(room_index);
  }
  if (options.close_loop) goals.push_back(goals.front());

  // Legs on the grid, each shortened by line of sight; the grid path is kept
  // so that spline segments that come too close can get its points back.
  std::vector<Cell> raw;     // the whole grid route
  std::vector<size_t> keep;  // indices into raw that are waypoints
  for (size_t g = 0; g + 1 < goals.size(); ++g) {
    if (goals[g] == goals[g + 1]) continue;
    const std::vector<Cell> leg = grid.Plan(goals[g], goals[g + 1]);
    SIMSLAM_CHECK(!leg.empty());  // goals share one component
    const size_t offset = raw.empty() ? 0 : raw.size() - 1;
    if (raw.empty()) {
      raw = leg;
      keep.push_back(0);
    } else {
      raw.insert(raw.end(), leg.begin() + 1, leg.end());
    }
    for (size_t i = 0; i + 1 < leg.size();) {
      size_t j = i + 1;
      while (j + 1 < leg.size() && grid.LineOfSight(leg[i], leg[j + 1])) ++j;
      keep.push_back(offset + j);
      i = j;
    }
  }
  if (keep.size() < 2) return fail("room '" + start_room.name + "' is too small for a tour");

  const double camera_z = floor_z + options.camera_height;
  auto to_world = [&](size_t raw_index) {
    const Eigen::Vector2d p = grid.Center(raw[raw_index]);
    return Eigen::Vector3d(p.x(), p.y(), camera_z);
  };
  // Verify at clearance + margin / 2: the other half is left to the motion
  // model's deviation from the spline.
  const auto verify_at = [&](const Eigen::Vector3d& p) {
    return options.clearance + 0.5 * (options.margin + KeepOutMargin(keep_out, p.head<2>(), /*grid=*/false));
  };
  for (int round = 0;; ++round) {
    std::vector<Eigen::Vector3d> waypoints;
    for (size_t k : keep) waypoints.push_back(to_world(k));
    const CatmullRomPath path(waypoints);
    std::vector<size_t> refine;
    for (size_t seg = 0; seg < path.num_segments(); ++seg) {
      const double s0 = path.WaypointArcLength(seg), s1 = path.WaypointArcLength(seg + 1);
      const int steps = std::max(1, static_cast<int>(std::ceil((s1 - s0) / kSplineStep)));
      for (int k = 0; k < steps; ++k) {
        const Eigen::Vector3d a = path.Position(s0 + (s1 - s0) * k / steps);
        const Eigen::Vector3d b = path.Position(s0 + (s1 - s0) * (k + 1) / steps);
        const SegmentClearance c = checker.CheckSegment(a, b, verify_at(0.5 * (a + b)));
        if (!c.clear) {
          refine.push_back(seg);
          break;
        }
      }
    }
    if (refine.empty()) {
      plan.waypoints = std::move(waypoints);
      break;
    }
    std::vector<size_t> refined;
    bool progressed = false;
    for (size_t seg = 0; seg + 1 < keep.size(); ++seg) {
      refined.push_back(keep[seg]);
      const bool split =
          std::binary_search(refine.begin(), refine.end(), seg) && keep[seg + 1] - keep[seg] >= 2;
      if (split) refined.push_back((keep[seg] + keep[seg + 1]) / 2), progressed = true;
    }
    refined.push_back(keep.back());
    keep = std::move(refined);
    if (!progressed || round == kMaxRefinements) {
      return fail("the smoothed route cannot keep " + clearance_text.str() +
                  " m from the mesh (try a smaller clearance or a larger margin)");
    }
  }
  plan.ok = true;
  return plan;
}

}  // namespace simslam
