// Floor-plan layout for procedural scenes: two bands of rooms on either side
// of a hall (apartment) or corridor (office), sized so the interiors add up
// to the requested area, connected by doors along a random spanning tree.
#include "floor_plan.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <string>
#include <utility>

#include "simslam/core/error.h"

namespace simslam::procedural {
namespace {

// Centre-line width of the narrowest room: a door with clear jambs, a bed or
// a desk with its chair still fit.
constexpr float kMinRoomWidth = 2.4f;
constexpr float kMinRoomDepth = 2.5f;
constexpr float kMaxRoomDepth = 6.0f;
// Door and window edges keep this far from the face of a perpendicular
// wall, so furniture and the robot can pass beside the jamb.
constexpr float kJambClearance = 0.3f;
// Interior wall length below which no window is cut.
constexpr float kMinWindowWall = 1.6f;
constexpr float kMinWindowWidth = 0.6f;
constexpr float kMaxWindowWidth = 1.8f;
constexpr float kWindowHeadroom = 0.25f;  // window top below the ceiling

// A wall two rooms share, a candidate for a door.
struct Adjacency {
  int a, b;
  bool along_x;
  float coord, lo, hi;  // centre line and the shared extent along it
  double key;           // spanning-tree order
};

int Find(std::vector<int>* parent, int i) {
  while ((*parent)[static_cast<size_t>(i)] != i) {
    (*parent)[static_cast<size_t>(i)] = (*parent)[static_cast<size_t>((*parent)[static_cast<size_t>(i)])];
    i = (*parent)[static_cast<size_t>(i)];
  }
  return i;
}

// `k` widths summing to `length`, each at least kMinRoomWidth where the
// length allows, varied by +-jitter.
std::vector<float> Partition(float length, int k, double jitter, Rng* rng) {
  std::vector<double> weights(static_cast<size_t>(k));
  for (double& w : weights) w = rng->Uniform(1.0 - jitter, 1.0 + jitter);
  const double sum = std::accumulate(weights.begin(), weights.end(), 0.0);
  const float spare = std::max(0.f, length - k * kMinRoomWidth);
  const float base = std::min(kMinRoomWidth, length / static_cast<float>(k));
  std::vector<float> cuts(static_cast<size_t>(k) + 1, 0.f);
  for (int i = 0; i < k; ++i) {
    cuts[static_cast<size_t>(i) + 1] = cuts[static_cast<size_t>(i)] + base +
                                       spare * static_cast<float>(weights[static_cast<size_t>(i)] / sum);
  }
  cuts.back() = length;  // exact, so both bands end on the same outer wall
  return cuts;
}

// Merged [lo, hi] intervals per centre-line coordinate; ordered containers
// keep the wall order (and so the scene) deterministic.
using IntervalMap = std::map<float, std::vector<std::pair<float, float>>>;

std::vector<std::pair<float, float>> Merge(std::vector<std::pair<float, float>> intervals) {
  std::sort(intervals.begin(), intervals.end());
  std::vector<std::pair<float, float>> merged;
  for (const auto& iv : intervals) {
    if (!merged.empty() && iv.first <= merged.back().second) {
      merged.back().second = std::max(merged.back().second, iv.second);
    } else {
      merged.push_back(iv);
    }
  }
  return merged;
}

void NameRooms(bool office, FloorPlan* plan) {
  const int n = static_cast<int>(plan->rooms.size()) - 1;
  std::vector<int> by_area(static_cast<size_t>(n));
  std::iota(by_area.begin(), by_area.end(), 1);
  std::stable_sort(by_area.begin(), by_area.end(), [&](int a, int b) {
    return plan->cells[static_cast<size_t>(a)].Area() > plan->cells[static_cast<size_t>(b)].Area();
  });
  if (office) {
    plan->rooms[0].name = "corridor";
    if (n >= 3) plan->rooms[static_cast<size_t>(by_area.front())].name = "meeting";
    if (n >= 6) plan->rooms[static_cast<size_t>(by_area.back())].name = "kitchen";
    int k = 0;
    for (int r = 1; r <= n; ++r) {
      if (plan->rooms[static_cast<size_t>(r)].name.empty()) {
        plan->rooms[static_cast<size_t>(r)].name = "office_" + std::to_string(++k);
      }
    }
    return;
  }
  plan->rooms[0].name = "hall";
  static const char* const kNames[] = {"living",   "bedroom_1", "kitchen", "bedroom_2", "study",
                                       "bathroom", "bedroom_3", "storage", "bedroom_4", "study_2"};
  constexpr int kNamed = static_cast<int>(sizeof kNames / sizeof kNames[0]);
  for (int i = 0; i < n; ++i) {
    plan->rooms[static_cast<size_t>(by_area[static_cast<size_t>(i)])].name =
        i < kNamed ? kNames[i] : "room_" + std::to_string(i + 1);
  }
}

void AddWindows(const ProceduralOptions& options, Rng* rng, FloorPlan* plan) {
  const float t = static_cast<float>(options.wall_thickness);
  for (int r = 0; r < static_cast<int>(plan->cells.size()); ++r) {
    const Rect& cell = plan->cells[static_cast<size_t>(r)];
    // Outer sides of this room, longest first.
    std::vector<std::pair<float, Side>> outer;
    if (cell.min.y() == plan->outline.min.y()) outer.emplace_back(cell.Width(), Side::kSouth);
    if (cell.max.y() == plan->outline.max.y()) outer.emplace_back(cell.Width(), Side::kNorth);
    if (cell.min.x() == plan->outline.min.x()) outer.emplace_back(cell.Depth(), Side::kWest);
    if (cell.max.x() == plan->outline.max.x()) outer.emplace_back(cell.Depth(), Side::kEast);
    std::stable_sort(outer.begin(), outer.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    for (size_t k = 0; k < outer.size(); ++k) {
      // Every room gets a window on its longest outer wall; halls and the
      // other walls only sometimes.
      const bool wanted = (r > 0 && k == 0) || rng->Bernoulli(r == 0 ? 0.6 : 0.35);
      const Side side = outer[k].second;
      const float inner_length = outer[k].first - t;
      if (!wanted || inner_length < kMinWindowWall) continue;
      const float width = static_cast<float>(
          rng->Uniform(0.8, std::min(kMaxWindowWidth, inner_length - 2.f * kJambClearance)));
      const float sill = static_cast<float>(rng->Uniform(0.85, 1.0));
      const float top =
          std::min(plan->wall_height - kWindowHeadroom, static_cast<float>(rng->Uniform(2.0, 2.2)));
      if (width < kMinWindowWidth || top - sill < kMinWindowWidth) continue;
      const bool along_x = RunsAlongX(side);
      const float lo = (along_x ? cell.min.x() : cell.min.y()) + 0.5f * t + kJambClearance + 0.5f * width;
      const float hi = (along_x ? cell.max.x() : cell.max.y()) - 0.5f * t - kJambClearance - 0.5f * width;
      const float a = static_cast<float>(rng->Uniform(lo, std::max(lo, hi)));
      Window w;
      w.room = r;
      w.side = side;
      w.width = width;
      w.sill = sill;
      w.top = top;
      switch (side) {
        case Side::kSouth:
          w.center = {a, cell.min.y()};
          break;
        case Side::kNorth:
          w.center = {a, cell.max.y()};
          break;
        case Side::kWest:
          w.center = {cell.min.x(), a};
          break;
        case Side::kEast:
          w.center = {cell.max.x(), a};
          break;
      }
      plan->windows.push_back(w);
    }
  }
}

void AddWallLines(const ProceduralOptions& options, FloorPlan* plan) {
  const float t = static_cast<float>(options.wall_thickness);
  IntervalMap horizontal, vertical;
  for (const Rect& c : plan->cells) {
    horizontal[c.min.y()].emplace_back(c.min.x(), c.max.x());
    horizontal[c.max.y()].emplace_back(c.min.x(), c.max.x());
    vertical[c.min.x()].emplace_back(c.min.y(), c.max.y());
    vertical[c.max.x()].emplace_back(c.min.y(), c.max.y());
  }
  // Lines along x reach over the corners; lines along y stop at the faces of
  // the lines along x, so wall boxes never overlap in a visible face.
  for (auto& [y, intervals] : horizontal) {
    for (const auto& [lo, hi] : Merge(intervals)) {
      plan->walls.push_back({true,
                             y,
                             lo - 0.5f * t,
                             hi + 0.5f * t,
                             y == plan->outline.min.y() || y == plan->outline.max.y(),
                             {}});
    }
  }
  for (auto& [x, intervals] : vertical) {
    for (const auto& [lo, hi] : Merge(intervals)) {
      plan->walls.push_back({false,
                             x,
                             lo + 0.5f * t,
                             hi - 0.5f * t,
                             x == plan->outline.min.x() || x == plan->outline.max.x(),
                             {}});
    }
  }
  auto cut = [&](bool along_x, const Eigen::Vector2f& center, WallLine::Opening opening) {
    const float coord = along_x ? center.y() : center.x();
    const float a = along_x ? center.x() : center.y();
    bool found = false;
    for (WallLine& line : plan->walls) {
      if (line.along_x == along_x && line.coord == coord && line.lo <= a && a <= line.hi) {
        line.openings.push_back(opening);
        found = true;
        break;
      }
    }
    SIMSLAM_CHECK(found);
  };
  for (const Door& d : plan->doors) {
    const float a = d.along_x ? d.center.x() : d.center.y();
    cut(d.along_x, d.center, {a - 0.5f * d.width, a + 0.5f * d.width, 0.f, d.height});
  }
  for (const Window& w : plan->windows) {
    const bool along_x = RunsAlongX(w.side);
    const float a = along_x ? w.center.x() : w.center.y();
    cut(along_x, w.center, {a - 0.5f * w.width, a + 0.5f * w.width, w.sill, w.top});
  }
  for (WallLine& line : plan->walls) {
    std::sort(line.openings.begin(), line.openings.end(),
              [](const WallLine::Opening& a, const WallLine::Opening& b) { return a.lo < b.lo; });
  }
}

}  // namespace

Rect Interior(const Room& room) { return {room.min, room.max}; }

FloorPlan MakeFloorPlan(const ProceduralOptions& options, float wall_height, Rng rng) {
  const bool office = options.layout == "office";
  const float t = static_cast<float>(options.wall_thickness);
  const float area = static_cast<float>(options.total_area);
  const int n = options.num_rooms;
  const int k_top = (n + 1) / 2, k_bot = n / 2;

  // Centre-line sizes. Rooms aim at a square of the mean room area; the
  // building width then follows exactly from the area, because a band of k
  // rooms of depth d has interior (W - k t)(d - t), linear in W.
  const float hall = static_cast<float>(office ? rng.Uniform(1.8, 2.2) : rng.Uniform(1.3, 1.7));
  const double side = std::sqrt(area * (office ? 0.8 : 0.85) / n);
  auto draw_depth = [&] {
    return static_cast<float>(std::clamp(side * (office ? rng.Uniform(0.9, 1.15) : rng.Uniform(0.8, 1.25)),
                                         static_cast<double>(kMinRoomDepth),
                                         static_cast<double>(kMaxRoomDepth)));
  };
  float d_top = draw_depth();
  float d_bot = k_bot > 0 ? draw_depth() : 0.f;
  auto bands = [&] { return (hall - t) + (d_top - t) + (k_bot > 0 ? d_bot - t : 0.f); };
  auto losses = [&] {
    return t * ((hall - t) + k_top * (d_top - t) + (k_bot > 0 ? k_bot * (d_bot - t) : 0.f));
  };
  float width = (area + losses()) / bands();
  if (width < k_top * kMinRoomWidth) {
    // Too little area for square rooms side by side: keep the rooms wide
    // enough for a door and shrink the bands' depth to meet the area.
    width = k_top * kMinRoomWidth;
    const float hall_area = (width - t) * (hall - t);
    const float per_depth =
        (width - k_top * t) * (d_top - t) + (k_bot > 0 ? (width - k_bot * t) * (d_bot - t) : 0.f);
    const float scale = std::max(0.1f, (area - hall_area) / per_depth);
    d_top = t + scale * (d_top - t);
    if (k_bot > 0) d_bot = t + scale * (d_bot - t);
  }

  const double jitter = office ? 0.15 : 0.4;
  const std::vector<float> top_cuts = Partition(width, k_top, jitter, &rng);
  const std::vector<float> bot_cuts =
      k_bot > 0 ? Partition(width, k_bot, jitter, &rng) : std::vector<float>{};
  const float y_hall0 = d_bot, y_hall1 = d_bot + hall, y_top = y_hall1 + d_top;

  FloorPlan plan;
  plan.wall_height = wall_height;
  plan.outline = {{0.f, 0.f}, {width, y_top}};
  plan.cells.push_back({{0.f, y_hall0}, {width, y_hall1}});
  for (int i = 0; i < k_top; ++i) {
    plan.cells.push_back(
        {{top_cuts[static_cast<size_t>(i)], y_hall1}, {top_cuts[static_cast<size_t>(i) + 1], y_top}});
  }
  for (int i = 0; i < k_bot; ++i) {
    plan.cells.push_back(
        {{bot_cuts[static_cast<size_t>(i)], 0.f}, {bot_cuts[static_cast<size_t>(i) + 1], y_hall0}});
  }
  for (const Rect& c : plan.cells) {
    Room room;
    room.min = c.min + Eigen::Vector2f::Constant(0.5f * t);
    room.max = c.max - Eigen::Vector2f::Constant(0.5f * t);
    room.wall_height = wall_height;
    plan.rooms.push_back(room);
  }
  NameRooms(office, &plan);

  // Adjacencies: every room opens onto the hall; neighbours in a band share
  // a wall. Offices connect through the corridor first (side keys sort last).
  std::vector<Adjacency> adjacency;
  for (int r = 1; r < static_cast<int>(plan.cells.size()); ++r) {
    const Rect& c = plan.cells[static_cast<size_t>(r)];
    const bool top = r <= k_top;
    adjacency.push_back({0, r, true, top ? y_hall1 : y_hall0, c.min.x(), c.max.x(), rng.Uniform()});
    const bool last_in_band = r == k_top || r == n;
    if (!last_in_band) {
      adjacency.push_back({r, r + 1, false, c.max.x(), c.min.y(), c.max.y(),
                           office ? 2.0 + rng.Uniform() : rng.Uniform(0.35, 1.35)});
    }
  }
  std::stable_sort(adjacency.begin(), adjacency.end(),
                   [](const Adjacency& a, const Adjacency& b) { return a.key < b.key; });
  std::vector<int> parent(plan.cells.size());
  std::iota(parent.begin(), parent.end(), 0);
  const float w = static_cast<float>(options.door_width);
  for (const Adjacency& e : adjacency) {
    const int ra = Find(&parent, e.a), rb = Find(&parent, e.b);
    const bool tree = ra != rb;
    // Extra doors between neighbours make loops, as real flats have.
    const bool loop = !tree && e.a != 0 && rng.Bernoulli(office ? 0.1 : 0.25);
    if (!tree && !loop) continue;
    if (tree) parent[static_cast<size_t>(ra)] = rb;
    const float lo = e.lo + 0.5f * t + kJambClearance + 0.5f * w;
    const float hi = e.hi - 0.5f * t - kJambClearance - 0.5f * w;
    const float a = hi > lo ? static_cast<float>(rng.Uniform(lo, hi)) : 0.5f * (e.lo + e.hi);
    Door door;
    door.room_a = e.a;
    door.room_b = e.b;
    door.along_x = e.along_x;
    door.center = e.along_x ? Eigen::Vector2f(a, e.coord) : Eigen::Vector2f(e.coord, a);
    door.width = w;
    door.height = static_cast<float>(options.door_height);
    plan.doors.push_back(door);
  }
  std::stable_sort(plan.doors.begin(), plan.doors.end(), [](const Door& a, const Door& b) {
    return std::pair(a.room_a, a.room_b) < std::pair(b.room_a, b.room_b);
  });

  if (options.windows) AddWindows(options, &rng, &plan);
  AddWallLines(options, &plan);
  return plan;
}

}  // namespace simslam::procedural
