// Floor plans of the procedural generator: rooms tiling a rectangle on both
// sides of a hall or corridor, doors along a spanning tree of the room
// adjacency, windows in outer walls, and the wall centre lines with their
// openings, ready to be turned into geometry.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "simslam/core/rng.h"
#include "simslam/scenes/procedural.h"
#include "simslam/scenes/scene.h"

namespace simslam::procedural {

// Axis-aligned rectangle in plan (x, y), metres.
struct Rect {
  Eigen::Vector2f min = Eigen::Vector2f::Zero();
  Eigen::Vector2f max = Eigen::Vector2f::Zero();

  float Width() const { return max.x() - min.x(); }
  float Depth() const { return max.y() - min.y(); }
  float Area() const { return Width() * Depth(); }
  Eigen::Vector2f Center() const { return 0.5f * (min + max); }
  Rect Inflated(float d) const {
    return {min - Eigen::Vector2f::Constant(d), max + Eigen::Vector2f::Constant(d)};
  }
  // Open-interval overlap: rectangles that only touch do not intersect.
  bool Intersects(const Rect& o) const {
    return min.x() < o.max.x() && o.min.x() < max.x() && min.y() < o.max.y() && o.min.y() < max.y();
  }
  bool Contains(const Rect& o) const {
    return o.min.x() >= min.x() && o.max.x() <= max.x() && o.min.y() >= min.y() && o.max.y() <= max.y();
  }
};

// The four walls of a room, named by the direction their face looks from
// inside: kSouth is the wall at min.y, its face looking at -y.
enum class Side { kSouth = 0, kNorth = 1, kWest = 2, kEast = 3 };
inline constexpr Side kSides[] = {Side::kSouth, Side::kNorth, Side::kWest, Side::kEast};
// Walls of kSouth/kNorth run along x.
inline bool RunsAlongX(Side side) { return side == Side::kSouth || side == Side::kNorth; }

struct Window {
  int room = -1;
  Side side = Side::kSouth;  // wall of `room` the window is in
  Eigen::Vector2f center;    // on the wall centre line
  float width = 1.f;         // opening along the wall
  float sill = 0.9f;         // bottom of the opening above the floor
  float top = 2.1f;          // top of the opening
};

// A straight wall along one centre line: a box of thickness t spanning
// [lo, hi] along the line, with openings cut through it.
struct WallLine {
  struct Opening {
    float lo, hi;       // along the line
    float bottom, top;  // heights; bottom = 0 for doors
  };
  bool along_x = true;  // runs along x at y = coord, else along y at x = coord
  float coord = 0.f;
  float lo = 0.f, hi = 0.f;
  bool outer = false;             // on the building outline
  std::vector<Opening> openings;  // sorted by lo, disjoint
};

struct FloorPlan {
  std::vector<Room> rooms;  // interior rectangles; rooms[0] is the hall or corridor
  std::vector<Rect> cells;  // centre-line rectangles, same order as rooms
  std::vector<Door> doors;
  std::vector<Window> windows;
  std::vector<WallLine> walls;
  Rect outline;  // centre-line rectangle of the building
  float wall_height = 2.6f;
};

// Interior rectangle of room `r` as a Rect.
Rect Interior(const Room& room);

// Lays out `options.num_rooms` rooms plus the hall/corridor so that the
// interiors add up to `options.total_area`; `options` must be valid.
FloorPlan MakeFloorPlan(const ProceduralOptions& options, float wall_height, Rng rng);

}  // namespace simslam::procedural
