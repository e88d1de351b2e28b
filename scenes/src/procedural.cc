// The procedural indoor generator: floor plan -> walls, floors, ceilings,
// windows and door frames; furniture from boxes placed without overlap and
// with a walkable path between doors; ceiling lights and window light;
// procedural textures on every surface.
#include "simslam/scenes/procedural.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "floor_plan.h"
#include "procedural_textures.h"
#include "simslam/core/error.h"
#include "simslam/core/rng.h"

namespace simslam {
namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;
using procedural::FloorPlan;
using procedural::Rect;
using procedural::Side;
using procedural::TextureKind;
using procedural::WallLine;

// Room counts and areas the layout can honour: every room needs space for a
// door with clear jambs and a robot turning circle.
constexpr double kMinAreaPerRoom = 9.0;
constexpr int kMaxRooms = 100;

// Walkability: furniture footprints grown by this radius must leave the
// doors of a room connected on a grid of kGridCell cells. Larger than the
// 0.25 m robot of the tests, and cells count as blocked when any part of them
// is, so a path found here survives any grid offset.
constexpr float kRobotRadius = 0.3f;
constexpr float kGridCell = 0.1f;
constexpr float kDoorClearDepth = 0.9f;    // free floor in front of each door
constexpr float kWindowClearDepth = 0.6f;  // no tall furniture in front of windows
constexpr float kWallGap = 0.02f;          // furniture stands off the wall face
constexpr float kItemGap = 0.05f;          // between furniture footprints
constexpr int kPlacementAttempts = 30;
constexpr float kAreaPerItem = 2.5f;  // m^2 of floor per item at density 1
constexpr int kMaxItemsPerRoom = 14;
constexpr float kPictureWallGap = 0.005f;
constexpr float kPictureDepth = 0.025f;
constexpr float kPictureClearance = 0.15f;  // along the wall from doors, windows, tall items
constexpr float kPictureNearWall = 0.1f;    // furniture this close to a wall shares it with pictures

// Lighting for a renderer with 1/d^2 falloff: ceiling lights give about
// kTargetIrradiance straight below them on the floor (a 0.5 albedo floor
// then has radiance ~0.6, mid-grey after exposure), one per kLightSpacing.
constexpr float kTargetIrradiance = 4.f;
constexpr float kLightSpacing = 3.5f;
constexpr float kLampThickness = 0.04f;
constexpr float kLampGlow = 4.f;     // lamp mesh radiance as the camera sees it (saturates)
constexpr float kSkyRadiance = 2.f;  // window panes and their area lights
constexpr float kPaneInset = 0.02f;  // pane behind the outer wall face
constexpr float kCasingWidth = 0.06f;
constexpr float kCasingDepth = 0.015f;
constexpr int kPosterCount = 8;

float U(Rng* rng, double lo, double hi) { return static_cast<float>(rng->Uniform(lo, hi)); }
bool StartsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// ----------------------------------------------------------------- meshes

enum Face : unsigned { kPosX = 1, kNegX = 2, kPosY = 4, kNegY = 8, kPosZ = 16, kNegZ = 32, kAllFaces = 63 };

// Quad p0, p0+eu, p0+eu+ev, p0+ev, counter-clockwise seen from eu x ev.
// World-anchored uvs (metres along eu and ev times uv_scale) keep the texture
// continuous across neighbouring pieces; unit uvs map it once.
void AddQuad(Mesh* mesh, const Vector3f& p0, const Vector3f& eu, const Vector3f& ev, float uv_scale,
             bool unit_uv) {
  const Vector3f n = eu.cross(ev).normalized();
  const Vector3f tu = eu.normalized(), tv = ev.normalized();
  const int base = static_cast<int>(mesh->positions.size());
  const Vector3f corners[4] = {p0, p0 + eu, p0 + eu + ev, p0 + ev};
  const Vector2f unit[4] = {{0.f, 0.f}, {1.f, 0.f}, {1.f, 1.f}, {0.f, 1.f}};
  for (int i = 0; i < 4; ++i) {
    mesh->positions.push_back(corners[i]);
    mesh->normals.push_back(n);
    mesh->uvs.push_back(unit_uv ? unit[i] : Vector2f(corners[i].dot(tu), corners[i].dot(tv)) * uv_scale);
  }
  mesh->triangles.emplace_back(base, base + 1, base + 2);
  mesh->triangles.emplace_back(base, base + 2, base + 3);
}

// Axis-aligned box with outward normals; `faces` picks the sides to emit
// (hidden ones are left out). Vertical faces have u horizontal as seen from
// the front and v up.
void AddBox(Mesh* mesh, const Vector3f& lo, const Vector3f& hi, float uv_scale, unsigned faces = kAllFaces,
            bool unit_uv = false) {
  const Vector3f d = hi - lo;
  const Vector3f ex(d.x(), 0.f, 0.f), ey(0.f, d.y(), 0.f), ez(0.f, 0.f, d.z());
  if (faces & kPosX) AddQuad(mesh, {hi.x(), lo.y(), lo.z()}, ey, ez, uv_scale, unit_uv);
  if (faces & kNegX) AddQuad(mesh, {lo.x(), hi.y(), lo.z()}, -ey, ez, uv_scale, unit_uv);
  if (faces & kPosY) AddQuad(mesh, {hi.x(), hi.y(), lo.z()}, -ex, ez, uv_scale, unit_uv);
  if (faces & kNegY) AddQuad(mesh, {lo.x(), lo.y(), lo.z()}, ex, ez, uv_scale, unit_uv);
  if (faces & kPosZ) AddQuad(mesh, {lo.x(), lo.y(), hi.z()}, ex, ey, uv_scale, unit_uv);
  if (faces & kNegZ) AddQuad(mesh, {lo.x(), hi.y(), lo.z()}, ex, -ey, uv_scale, unit_uv);
}

// Vertical cylinder with smooth sides and flat caps.
void AddCylinder(Mesh* mesh, const Vector2f& c, float z0, float z1, float r, int segments, float uv_scale) {
  const int ring = static_cast<int>(mesh->positions.size());
  for (int i = 0; i <= segments; ++i) {
    const float a = 2.f * std::numbers::pi_v<float> * i / segments;
    const Vector3f radial(std::cos(a), std::sin(a), 0.f);
    for (float z : {z0, z1}) {
      mesh->positions.push_back(Vector3f(c.x(), c.y(), z) + r * radial);
      mesh->normals.push_back(radial);
      mesh->uvs.emplace_back(a * r * uv_scale, z * uv_scale);
    }
  }
  for (int i = 0; i < segments; ++i) {
    const int b0 = ring + 2 * i, t0 = b0 + 1, b1 = b0 + 2, t1 = b0 + 3;
    mesh->triangles.emplace_back(b0, b1, t1);
    mesh->triangles.emplace_back(b0, t1, t0);
  }
  for (const auto& [z, up] : {std::pair(z1, 1.f), std::pair(z0, -1.f)}) {
    const int center = static_cast<int>(mesh->positions.size());
    mesh->positions.emplace_back(c.x(), c.y(), z);
    mesh->normals.emplace_back(0.f, 0.f, up);
    mesh->uvs.emplace_back(c.x() * uv_scale, c.y() * uv_scale);
    for (int i = 0; i < segments; ++i) {
      const float a = 2.f * std::numbers::pi_v<float> * i / segments;
      mesh->positions.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a), z);
      mesh->normals.emplace_back(0.f, 0.f, up);
      mesh->uvs.push_back(mesh->positions.back().head<2>() * uv_scale);
    }
    for (int i = 0; i < segments; ++i) {
      const int p = center + 1 + i, q = center + 1 + (i + 1) % segments;
      if (up > 0.f) {
        mesh->triangles.emplace_back(center, p, q);
      } else {
        mesh->triangles.emplace_back(center, q, p);
      }
    }
  }
}

// -------------------------------------------------------------- furniture

// Which way an object's front looks; its back is on the opposite side.
enum class Facing { kPosY, kNegY, kPosX, kNegX };

// A furniture box in the object's own frame: x along its front, y from the
// back (0) to the front, z up from the floor.
struct Part {
  Vector3f lo, hi;
};

// Maps a box from an object's frame (front toward +y, footprint at the
// origin) into `target`, its footprint in the parent frame, with the front
// toward `facing`. Quarter turns keep boxes axis-aligned.
Part Transform(const Part& p, const Rect& target, Facing facing) {
  auto map = [&](float x, float y) -> Vector2f {
    switch (facing) {
      case Facing::kPosY:
        return {target.min.x() + x, target.min.y() + y};
      case Facing::kNegY:
        return {target.max.x() - x, target.max.y() - y};
      case Facing::kPosX:
        return {target.min.x() + y, target.max.y() - x};
      case Facing::kNegX:
        return {target.max.x() - y, target.min.y() + x};
    }
    return {x, y};
  };
  const Vector2f a = map(p.lo.x(), p.lo.y()), b = map(p.hi.x(), p.hi.y());
  return {{std::min(a.x(), b.x()), std::min(a.y(), b.y()), p.lo.z()},
          {std::max(a.x(), b.x()), std::max(a.y(), b.y()), p.hi.z()}};
}

// Footprint size of a w x d object turned to `facing`.
Vector2f TurnedSize(float w, float d, Facing facing) {
  return facing == Facing::kPosY || facing == Facing::kNegY ? Vector2f(w, d) : Vector2f(d, w);
}

// One object of an item: becomes one mesh with its own instance id.
struct Piece {
  std::string name;
  SemanticClass semantic;
  int material;
  std::vector<Part> parts;
};

// Something placed as a unit (a table with its chairs, a shelf with its
// boxes) in a w x d local frame, front toward +y.
struct Item {
  float w = 1.f, d = 1.f, h = 1.f;
  bool against_wall = true;
  std::vector<Piece> pieces;
};

enum class ItemKind { kSofa, kCoffeeTable, kDining, kDesk, kBed, kWardrobe, kLowCabinet, kShelf, kBox };

// Furniture per room (by name prefix), most characteristic first, so low
// densities still make a bedroom a bedroom; the last entry fits any room.
std::vector<ItemKind> Recipe(const std::string& room) {
  using K = ItemKind;
  static const std::vector<std::pair<const char*, std::vector<ItemKind>>> kRecipes = {
      {"living", {K::kSofa, K::kCoffeeTable, K::kShelf, K::kLowCabinet, K::kDining, K::kBox}},
      {"bedroom", {K::kBed, K::kWardrobe, K::kDesk, K::kShelf, K::kLowCabinet, K::kBox}},
      {"kitchen", {K::kDining, K::kLowCabinet, K::kLowCabinet, K::kShelf, K::kBox}},
      {"bathroom", {K::kLowCabinet, K::kShelf, K::kBox}},
      {"study", {K::kDesk, K::kShelf, K::kShelf, K::kLowCabinet, K::kBox, K::kSofa}},
      {"storage", {K::kShelf, K::kShelf, K::kBox, K::kBox, K::kWardrobe, K::kBox}},
      {"office", {K::kDesk, K::kDesk, K::kShelf, K::kLowCabinet, K::kBox, K::kDesk}},
      {"meeting", {K::kDining, K::kShelf, K::kLowCabinet, K::kBox}},
      {"hall", {K::kLowCabinet, K::kShelf, K::kBox}},
      {"corridor", {K::kLowCabinet, K::kShelf, K::kBox}},
      {"", {K::kShelf, K::kBox, K::kLowCabinet, K::kBox}},
  };
  for (const auto& [prefix, items] : kRecipes) {
    if (StartsWith(room, prefix)) return items;
  }
  return kRecipes.back().second;
}

// Indices of the scene's materials, by use.
struct Palette {
  std::vector<int> plaster;  // tinted wall paints
  int wallpaper = 0, brick = 0, ceiling = 0;
  int wood_floor[2] = {0, 0}, tiles[2] = {0, 0}, carpet = 0;
  int wood[2] = {0, 0}, paint_white = 0, paint_colour = 0;
  std::vector<int> fabric;
  int cardboard = 0;
  std::vector<int> posters;
  int lamp = 0, window_pane = 0, window_frame = 0;
};

void TableParts(float w, float d, float h, std::vector<Part>* parts) {
  constexpr float kTop = 0.04f, kLeg = 0.05f, kInset = 0.03f;
  parts->push_back({{0.f, 0.f, h - kTop}, {w, d, h}});
  for (float x : {kInset, w - kInset - kLeg}) {
    for (float y : {kInset, d - kInset - kLeg}) {
      parts->push_back({{x, y, 0.f}, {x + kLeg, y + kLeg, h - kTop}});
    }
  }
}

constexpr float kChairWidth = 0.45f, kChairDepth = 0.45f, kChairHeight = 0.9f;

std::vector<Part> ChairParts() {
  constexpr float kSeat = 0.43f, kLeg = 0.035f;
  std::vector<Part> parts;
  for (float x : {0.f, kChairWidth - kLeg}) {
    for (float y : {0.f, kChairDepth - kLeg}) parts.push_back({{x, y, 0.f}, {x + kLeg, y + kLeg, kSeat}});
  }
  parts.push_back({{0.f, 0.f, kSeat}, {kChairWidth, kChairDepth, kSeat + 0.04f}});
  parts.push_back({{0.f, 0.f, kSeat + 0.04f}, {kChairWidth, 0.04f, kChairHeight}});
  return parts;
}

// A chair inside an item's frame, occupying `target` and facing `facing`.
Piece Chair(const Rect& target, Facing facing, int material) {
  Piece chair{"chair", SemanticClass::kChair, material, {}};
  for (const Part& p : ChairParts()) chair.parts.push_back(Transform(p, target, facing));
  return chair;
}

class ItemMaker {
 public:
  ItemMaker(const Palette& palette, float wall_height, float room_area, bool meeting_room)
      : palette_(palette),
        max_height_(wall_height - 0.3f),
        room_area_(room_area),
        meeting_room_(meeting_room) {}

  Item Make(ItemKind kind, Rng* rng) const {
    switch (kind) {
      case ItemKind::kSofa:
        return Sofa(rng);
      case ItemKind::kCoffeeTable:
        return CoffeeTable(rng);
      case ItemKind::kDining:
        return Dining(rng);
      case ItemKind::kDesk:
        return Desk(rng);
      case ItemKind::kBed:
        return Bed(rng);
      case ItemKind::kWardrobe:
        return Cabinet(rng, true);
      case ItemKind::kLowCabinet:
        return Cabinet(rng, false);
      case ItemKind::kShelf:
        return Shelf(rng);
      case ItemKind::kBox:
        return FloorBox(rng);
    }
    return FloorBox(rng);
  }

 private:
  int Fabric(Rng* rng) const {
    return palette_
        .fabric[static_cast<size_t>(rng->UniformInt(0, static_cast<int64_t>(palette_.fabric.size()) - 1))];
  }
  int Wood(Rng* rng) const { return palette_.wood[rng->UniformInt(0, 1)]; }
  int BoxMaterial(Rng* rng) const {
    const double r = rng->Uniform();
    return r < 0.5 ? palette_.cardboard : r < 0.75 ? palette_.paint_colour : Fabric(rng);
  }

  Item Sofa(Rng* rng) const {
    Item item;
    item.w = U(rng, 1.6, 2.3);
    item.d = U(rng, 0.8, 0.95);
    item.h = 0.85f;
    const float w = item.w, d = item.d;
    Piece sofa{"sofa", SemanticClass::kSofa, Fabric(rng), {}};
    for (float x : {0.05f, w - 0.1f}) {
      for (float y : {0.05f, d - 0.1f}) sofa.parts.push_back({{x, y, 0.f}, {x + 0.05f, y + 0.05f, 0.08f}});
    }
    sofa.parts.push_back({{0.f, 0.f, 0.08f}, {w, d, 0.4f}});
    sofa.parts.push_back({{0.f, 0.f, 0.4f}, {w, 0.2f, item.h}});
    sofa.parts.push_back({{0.f, 0.2f, 0.4f}, {0.18f, d, 0.62f}});
    sofa.parts.push_back({{w - 0.18f, 0.2f, 0.4f}, {w, d, 0.62f}});
    const int cushions = w > 1.9f ? 3 : 2;
    const float cw = (w - 0.36f) / cushions;
    for (int k = 0; k < cushions; ++k) {
      const float x0 = 0.18f + k * cw + 0.01f, x1 = 0.18f + (k + 1) * cw - 0.01f;
      sofa.parts.push_back({{x0, 0.2f, 0.4f}, {x1, d - 0.02f, 0.5f}});
      sofa.parts.push_back({{x0, 0.2f, 0.5f}, {x1, 0.34f, 0.8f}});
    }
    item.pieces.push_back(std::move(sofa));
    return item;
  }

  Item CoffeeTable(Rng* rng) const {
    Item item;
    item.against_wall = false;
    item.w = U(rng, 0.8, 1.2);
    item.d = U(rng, 0.45, 0.6);
    item.h = U(rng, 0.4, 0.48);
    Piece table{"coffee_table", SemanticClass::kTable, Wood(rng), {}};
    TableParts(item.w, item.d, item.h, &table.parts);
    item.pieces.push_back(std::move(table));
    return item;
  }

  Item Dining(Rng* rng) const {
    const bool meeting = meeting_room_;
    const float wt = meeting ? U(rng, 2.0, 3.2) : U(rng, 1.2, 1.8);
    const float dt = meeting ? U(rng, 1.0, 1.2) : U(rng, 0.8, 1.0);
    const bool ends = meeting || rng->Bernoulli(0.4);
    constexpr float kGap = 0.08f;
    const float reach = kChairDepth + kGap;
    Item item;
    item.against_wall = false;
    item.w = wt + (ends ? 2.f * reach : 0.f);
    item.d = dt + 2.f * reach;
    item.h = 0.75f;
    const float x0 = ends ? reach : 0.f;
    Piece table{"table", SemanticClass::kTable, Wood(rng), {}};
    std::vector<Part> top;
    TableParts(wt, dt, item.h, &top);
    const Rect table_rect{{x0, reach}, {x0 + wt, reach + dt}};
    for (const Part& p : top) table.parts.push_back(Transform(p, table_rect, Facing::kPosY));
    item.pieces.push_back(std::move(table));
    const int chair_material = rng->Bernoulli(0.5) ? Wood(rng) : Fabric(rng);
    const int per_side = std::clamp(static_cast<int>(wt / 0.65f), 1, 5);
    for (int k = 0; k < per_side; ++k) {
      const float cx = x0 + (k + 0.5f) * wt / per_side - 0.5f * kChairWidth;
      item.pieces.push_back(
          Chair({{cx, 0.f}, {cx + kChairWidth, kChairDepth}}, Facing::kPosY, chair_material));
      item.pieces.push_back(
          Chair({{cx, item.d - kChairDepth}, {cx + kChairWidth, item.d}}, Facing::kNegY, chair_material));
    }
    if (ends) {
      const float cy = 0.5f * item.d - 0.5f * kChairWidth;
      item.pieces.push_back(
          Chair({{0.f, cy}, {kChairDepth, cy + kChairWidth}}, Facing::kPosX, chair_material));
      item.pieces.push_back(
          Chair({{item.w - kChairDepth, cy}, {item.w, cy + kChairWidth}}, Facing::kNegX, chair_material));
    }
    return item;
  }

  Item Desk(Rng* rng) const {
    const float wt = U(rng, 1.1, 1.6), dt = U(rng, 0.6, 0.75), h = 0.74f;
    constexpr float kChairGap = 0.12f, kPanel = 0.03f;
    Item item;
    item.w = wt;
    item.d = dt + kChairGap + kChairDepth;
    item.h = h;
    Piece desk{"desk", SemanticClass::kTable, Wood(rng), {}};
    desk.parts.push_back({{0.f, 0.f, h - kPanel}, {wt, dt, h}});
    desk.parts.push_back({{0.f, 0.02f, 0.f}, {kPanel, dt - 0.02f, h - kPanel}});
    desk.parts.push_back({{wt - kPanel, 0.02f, 0.f}, {wt, dt - 0.02f, h - kPanel}});
    desk.parts.push_back({{kPanel, 0.02f, 0.3f}, {wt - kPanel, 0.04f, h - kPanel}});
    desk.parts.push_back({{wt - 0.45f, 0.04f, h - 0.2f}, {wt - kPanel, dt - 0.04f, h - kPanel}});
    item.pieces.push_back(std::move(desk));
    if (rng->Bernoulli(0.6)) {
      // Something on the desk: it stands on the top, so its box only touches the desk's.
      const float bw = U(rng, 0.2, 0.4), bd = U(rng, 0.15, 0.3), bh = U(rng, 0.05, 0.3);
      const float bx = U(rng, 0.05, wt - 0.5 - bw);
      item.pieces.push_back(
          {"box", SemanticClass::kBox, BoxMaterial(rng), {{{bx, 0.05f, h}, {bx + bw, 0.05f + bd, h + bh}}}});
      item.h = h + bh;
    }
    const float cx = U(rng, 0.1, wt - 0.1 - kChairWidth);
    item.pieces.push_back(Chair({{cx, dt + kChairGap}, {cx + kChairWidth, item.d}}, Facing::kNegY,
                                rng->Bernoulli(0.5) ? Fabric(rng) : Wood(rng)));
    return item;
  }

  Item Bed(Rng* rng) const {
    const bool double_bed = room_area_ > 10.f && rng->Bernoulli(0.75);
    Item item;
    item.w = double_bed ? U(rng, 1.4, 1.8) : U(rng, 0.9, 1.0);
    item.d = U(rng, 1.95, 2.1);
    item.h = 0.95f;
    const float w = item.w, l = item.d;
    Piece bed{"bed", SemanticClass::kBed, Fabric(rng), {}};
    bed.parts.push_back({{0.f, 0.f, 0.f}, {w, 0.06f, item.h}});
    bed.parts.push_back({{0.f, 0.06f, 0.05f}, {w, l, 0.3f}});
    bed.parts.push_back({{0.f, l - 0.04f, 0.f}, {w, l, 0.45f}});
    bed.parts.push_back({{0.03f, 0.06f, 0.3f}, {w - 0.03f, l - 0.04f, 0.52f}});
    bed.parts.push_back({{0.02f, 0.7f, 0.52f}, {w - 0.02f, l - 0.06f, 0.56f}});
    if (double_bed) {
      bed.parts.push_back({{0.1f, 0.1f, 0.52f}, {0.5f * w - 0.05f, 0.45f, 0.64f}});
      bed.parts.push_back({{0.5f * w + 0.05f, 0.1f, 0.52f}, {w - 0.1f, 0.45f, 0.64f}});
    } else {
      bed.parts.push_back({{0.1f, 0.1f, 0.52f}, {w - 0.1f, 0.45f, 0.64f}});
    }
    item.pieces.push_back(std::move(bed));
    return item;
  }

  Item Cabinet(Rng* rng, bool tall) const {
    Item item;
    item.w = tall ? U(rng, 0.9, 1.6) : U(rng, 0.6, 1.4);
    item.d = tall ? U(rng, 0.55, 0.62) : U(rng, 0.4, 0.55);
    item.h = tall ? std::min(U(rng, 1.9, 2.1), max_height_) : U(rng, 0.7, 0.85);
    const float w = item.w, d = item.d, h = item.h;
    const double paint = rng->Uniform();
    Piece cabinet{tall ? "wardrobe" : "cabinet",
                  SemanticClass::kCabinet,
                  paint < 0.5   ? Wood(rng)
                  : paint < 0.8 ? palette_.paint_white
                                : palette_.paint_colour,
                  {}};
    constexpr float kPlinth = 0.06f, kFront = 0.02f, kHandle = 0.015f;
    const float body = d - kFront - kHandle;
    cabinet.parts.push_back({{0.02f, 0.02f, 0.f}, {w - 0.02f, body - 0.02f, kPlinth}});
    cabinet.parts.push_back({{0.f, 0.f, kPlinth}, {w, body, h}});
    if (tall) {
      // Side-by-side doors with vertical handles.
      const int doors = w > 1.2f ? 3 : 2;
      const float dw = w / doors;
      for (int k = 0; k < doors; ++k) {
        const float x0 = k * dw + 0.004f, x1 = (k + 1) * dw - 0.004f;
        cabinet.parts.push_back({{x0, body, kPlinth + 0.01f}, {x1, body + kFront, h - 0.01f}});
        const float hx = k % 2 ? x0 + 0.04f : x1 - 0.06f;
        cabinet.parts.push_back({{hx, body + kFront, 0.5f * h - 0.15f}, {hx + 0.02f, d, 0.5f * h + 0.15f}});
      }
    } else {
      // Stacked drawers with horizontal handles.
      const int drawers = static_cast<int>(rng->UniformInt(2, 3));
      const float dh = (h - kPlinth) / drawers;
      for (int k = 0; k < drawers; ++k) {
        const float z0 = kPlinth + k * dh + 0.004f, z1 = kPlinth + (k + 1) * dh - 0.004f;
        cabinet.parts.push_back({{0.01f, body, z0}, {w - 0.01f, body + kFront, z1}});
        cabinet.parts.push_back(
            {{0.5f * w - 0.1f, body + kFront, z1 - 0.06f}, {0.5f * w + 0.1f, d, z1 - 0.04f}});
      }
    }
    item.pieces.push_back(std::move(cabinet));
    return item;
  }

  Item Shelf(Rng* rng) const {
    Item item;
    item.w = U(rng, 0.6, 1.2);
    item.d = U(rng, 0.28, 0.38);
    item.h = std::min(U(rng, 1.4, 2.0), max_height_);
    const float w = item.w, d = item.d, h = item.h;
    constexpr float kBoard = 0.02f;
    Piece shelf{"shelf", SemanticClass::kShelf, Wood(rng), {}};
    shelf.parts.push_back({{0.f, 0.f, 0.f}, {kBoard, d, h}});
    shelf.parts.push_back({{w - kBoard, 0.f, 0.f}, {w, d, h}});
    shelf.parts.push_back({{kBoard, 0.f, 0.f}, {w - kBoard, 0.01f, h}});
    const int levels = std::max(2, static_cast<int>(h / 0.38f));
    const float pitch = (h - kBoard) / levels;
    for (int k = 0; k <= levels; ++k) {
      const float z = k * pitch;
      shelf.parts.push_back({{kBoard, 0.01f, z}, {w - kBoard, d, z + kBoard}});
    }
    item.pieces.push_back(std::move(shelf));
    // Boxes on the boards, each its own object, inside the shelf's box.
    for (int k = 0; k < levels; ++k) {
      const float z = k * pitch + kBoard, space = pitch - kBoard;
      float x = kBoard + 0.01f;
      while (x < w - kBoard - 0.09f) {
        if (!rng->Bernoulli(0.65)) {
          x += U(rng, 0.1, 0.25);
          continue;
        }
        const float bw = std::min(U(rng, 0.1, 0.32), w - kBoard - 0.01f - x);
        if (bw < 0.08f) break;
        const float bd = U(rng, 0.15, d - 0.04f), bh = U(rng, 0.08, space - 0.04f);
        item.pieces.push_back(
            {"box", SemanticClass::kBox, BoxMaterial(rng), {{{x, 0.02f, z}, {x + bw, 0.02f + bd, z + bh}}}});
        x += bw + U(rng, 0.02, 0.1);
      }
    }
    return item;
  }

  Item FloorBox(Rng* rng) const {
    Item item;
    item.against_wall = rng->Bernoulli(0.6);
    item.w = U(rng, 0.3, 0.6);
    item.d = U(rng, 0.3, 0.6);
    item.h = U(rng, 0.25, 0.6);
    item.pieces.push_back(
        {"box", SemanticClass::kBox, BoxMaterial(rng), {{{0.f, 0.f, 0.f}, {item.w, item.d, item.h}}}});
    return item;
  }

  const Palette& palette_;
  float max_height_;  // tall furniture stays clear of the ceiling lamps
  float room_area_;
  bool meeting_room_;  // a long conference table instead of a dining table
};

// Something on a wall along [lo, hi] up to height `top`, which pictures keep clear of.
struct WallSpan {
  float lo, hi, top;
};

// Furniture placement in one room: footprints inside the room, apart, off
// the door and window zones, and never cutting the doors off each other.
class RoomPlanner {
 public:
  RoomPlanner(const Rect& interior, std::vector<Rect> door_zones,
              std::vector<std::pair<Rect, float>> window_zones)
      : interior_(interior),
        doors_(std::move(door_zones)),
        windows_(std::move(window_zones)),
        nx_(static_cast<int>(interior.Width() / kGridCell)),
        ny_(static_cast<int>(interior.Depth() / kGridCell)) {}

  bool TryPlace(const Rect& footprint, float height) {
    if (!interior_.Inflated(-kWallGap).Contains(footprint)) return false;
    for (const Rect& p : placed_) {
      if (footprint.Inflated(kItemGap).Intersects(p)) return false;
    }
    for (const Rect& z : doors_) {
      if (footprint.Inflated(kRobotRadius).Intersects(z)) return false;
    }
    for (const auto& [zone, sill] : windows_) {
      if (height > sill && footprint.Intersects(zone)) return false;
    }
    placed_.push_back(footprint);
    if (!DoorsConnected()) {
      placed_.pop_back();
      return false;
    }
    return true;
  }

 private:
  // BFS over free cells from the first door's zone; every door zone must be
  // reached.
  bool DoorsConnected() const {
    if (doors_.empty() || nx_ <= 0 || ny_ <= 0) return true;
    const Rect walkable = interior_.Inflated(-kRobotRadius);
    std::vector<uint8_t> state(static_cast<size_t>(nx_) * ny_, 0);  // 0 blocked, 1 free, 2 reached
    auto cell = [&](int i, int j) {
      const Vector2f lo = interior_.min + kGridCell * Vector2f(static_cast<float>(i), static_cast<float>(j));
      return Rect{lo, lo + Vector2f::Constant(kGridCell)};
    };
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const Rect c = cell(i, j);
        bool free = walkable.Contains(c);
        for (size_t k = 0; free && k < placed_.size(); ++k) {
          free = !c.Intersects(placed_[k].Inflated(kRobotRadius));
        }
        state[static_cast<size_t>(j) * nx_ + i] = free ? 1 : 0;
      }
    }
    auto in_zone = [&](int i, int j, const Rect& zone) {
      const Vector2f center = cell(i, j).Center();
      return center.x() > zone.min.x() && center.x() < zone.max.x() && center.y() > zone.min.y() &&
             center.y() < zone.max.y();
    };
    std::vector<int> queue;
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const size_t k = static_cast<size_t>(j) * nx_ + i;
        if (state[k] == 1 && in_zone(i, j, doors_.front())) {
          state[k] = 2;
          queue.push_back(static_cast<int>(k));
        }
      }
    }
    for (size_t head = 0; head < queue.size(); ++head) {
      const int i = queue[head] % nx_, j = queue[head] / nx_;
      const int next[4][2] = {{i + 1, j}, {i - 1, j}, {i, j + 1}, {i, j - 1}};
      for (const auto& [a, b] : next) {
        if (a < 0 || b < 0 || a >= nx_ || b >= ny_) continue;
        const size_t k = static_cast<size_t>(b) * nx_ + a;
        if (state[k] == 1) {
          state[k] = 2;
          queue.push_back(static_cast<int>(k));
        }
      }
    }
    for (const Rect& zone : doors_) {
      bool reached = false;
      for (int j = 0; j < ny_ && !reached; ++j) {
        for (int i = 0; i < nx_ && !reached; ++i) {
          reached = state[static_cast<size_t>(j) * nx_ + i] == 2 && in_zone(i, j, zone);
        }
      }
      if (!reached) return false;
    }
    return true;
  }

  Rect interior_;
  std::vector<Rect> doors_;
  std::vector<std::pair<Rect, float>> windows_;  // zone in front, sill height
  std::vector<Rect> placed_;
  int nx_, ny_;
};

// ---------------------------------------------------------------- builder

class Builder {
 public:
  Builder(const ProceduralOptions& options, const Rng& rng) : options_(options), rng_(rng) {}

  Scene Build() {
    Rng height_rng = rng_.Fork(1);
    const float wall_height =
        static_cast<float>(height_rng.Uniform(options_.wall_height_min, options_.wall_height_max));
    plan_ = procedural::MakeFloorPlan(options_, wall_height, rng_.Fork(2));
    scene_.name = options_.layout + "_seed" + std::to_string(options_.seed);
    scene_.rooms = plan_.rooms;
    scene_.doors = plan_.doors;
    MakeMaterials();
    AddFloorsAndCeilings();
    AddWalls();
    AddDoorFrames();
    AddWindows();
    AddCeilingLights();
    for (int r = 0; r < static_cast<int>(plan_.rooms.size()); ++r) {
      Furnish(r, rng_.Fork(1000 + static_cast<uint64_t>(r)));
    }
    return std::move(scene_);
  }

 private:
  int AddTexture(TextureKind kind) {
    const int index = static_cast<int>(scene_.textures.size());
    Texture texture;
    texture.name =
        std::string("procedural/") + procedural::TextureKindName(kind) + "_" + std::to_string(index);
    texture.image = procedural::MakeTexture(kind, options_.texture_resolution,
                                            procedural::TextureContrast(options_.texture_set),
                                            rng_.Fork(100 + static_cast<uint64_t>(index)));
    scene_.textures.push_back(std::move(texture));
    texture_tile_.push_back(procedural::TileMetres(kind));
    return index;
  }

  int AddMaterial(const std::string& name, const Vector3f& base, int texture, float roughness, float specular,
                  const Vector3f& emission = Vector3f::Zero()) {
    Material m;
    m.name = name;
    m.base_color = base;
    m.texture = texture;
    m.roughness = roughness;
    m.specular = specular;
    m.emission = emission;
    scene_.materials.push_back(m);
    return static_cast<int>(scene_.materials.size()) - 1;
  }

  float UvScale(int material) const {
    const int t = scene_.materials[static_cast<size_t>(material)].texture;
    return t < 0 ? 1.f : 1.f / texture_tile_[static_cast<size_t>(t)];
  }

  Mesh& NewMesh(const std::string& name, int material, SemanticClass semantic) {
    SIMSLAM_CHECK(scene_.meshes.size() < std::numeric_limits<uint16_t>::max());
    Mesh mesh;
    mesh.name = name;
    mesh.material = material;
    mesh.semantic = semantic;
    mesh.instance_id = static_cast<uint16_t>(scene_.meshes.size() + 1);
    scene_.meshes.push_back(std::move(mesh));
    return scene_.meshes.back();
  }

  void MakeMaterials() {
    Rng rng = rng_.Fork(3);
    auto jitter = [&](Vector3f c, double s) {
      for (int k = 0; k < 3; ++k) {
        c[k] = std::clamp(c[k] * static_cast<float>(rng.Normal(1.0, s)), 0.02f, 0.98f);
      }
      return c;
    };
    const int plaster = AddTexture(TextureKind::kPlaster);
    const int wallpaper = AddTexture(TextureKind::kWallpaper);
    const int brick = AddTexture(TextureKind::kBrick);
    const int planks[2] = {AddTexture(TextureKind::kWoodPlanks), AddTexture(TextureKind::kWoodPlanks)};
    const int tiles[2] = {AddTexture(TextureKind::kTiles), AddTexture(TextureKind::kTiles)};
    const int carpet = AddTexture(TextureKind::kCarpet);
    const int grain[2] = {AddTexture(TextureKind::kWoodGrain), AddTexture(TextureKind::kWoodGrain)};
    const int fabric = AddTexture(TextureKind::kFabric);
    const int cardboard = AddTexture(TextureKind::kCardboard);

    // Albedos are linear and multiply the (sRGB-decoded) texture.
    const Vector3f paints[] = {{0.95f, 0.92f, 0.85f},
                               {0.85f, 0.87f, 0.9f},
                               {0.72f, 0.85f, 0.72f},
                               {0.7f, 0.8f, 0.95f},
                               {0.95f, 0.8f, 0.62f}};
    for (const Vector3f& p : paints) {
      palette_.plaster.push_back(AddMaterial("wall_paint", jitter(p, 0.04), plaster, 0.9f, 0.03f));
    }
    palette_.wallpaper = AddMaterial("wallpaper", jitter({0.85f, 0.8f, 0.7f}, 0.1), wallpaper, 0.85f, 0.03f);
    palette_.brick = AddMaterial("brick", Vector3f::Ones(), brick, 0.95f, 0.03f);
    palette_.ceiling = AddMaterial("ceiling", {0.95f, 0.95f, 0.95f}, plaster, 0.95f, 0.02f);
    for (int k = 0; k < 2; ++k) {
      palette_.wood_floor[k] = AddMaterial("wood_floor", Vector3f::Ones(), planks[k], 0.5f, 0.05f);
      palette_.tiles[k] = AddMaterial("tiles", Vector3f::Ones(), tiles[k], 0.25f, 0.06f);
      palette_.wood[k] = AddMaterial("wood", Vector3f::Ones(), grain[k], 0.55f, 0.04f);
    }
    palette_.carpet = AddMaterial("carpet", jitter({0.6f, 0.6f, 0.65f}, 0.2), carpet, 1.0f, 0.02f);
    palette_.paint_white = AddMaterial("paint_white", {0.92f, 0.92f, 0.9f}, plaster, 0.6f, 0.04f);
    palette_.paint_colour = AddMaterial("paint", jitter({0.35f, 0.5f, 0.6f}, 0.3), plaster, 0.6f, 0.04f);
    const Vector3f cloths[] = {{0.15f, 0.2f, 0.45f}, {0.6f, 0.15f, 0.12f}, {0.25f, 0.45f, 0.25f},
                               {0.5f, 0.5f, 0.5f},   {0.75f, 0.6f, 0.25f}, {0.8f, 0.75f, 0.65f}};
    for (const Vector3f& c : cloths) {
      palette_.fabric.push_back(AddMaterial("fabric", jitter(c, 0.1), fabric, 0.95f, 0.02f));
    }
    palette_.cardboard = AddMaterial("cardboard", Vector3f::Ones(), cardboard, 0.9f, 0.03f);
    for (int k = 0; k < kPosterCount; ++k) {
      palette_.posters.push_back(
          AddMaterial("poster", Vector3f::Ones(), AddTexture(TextureKind::kPoster), 0.4f, 0.05f));
    }
    palette_.lamp = AddMaterial("lamp", Vector3f::Ones(), -1, 0.5f, 0.04f, Vector3f::Constant(kLampGlow));
    palette_.window_pane = AddMaterial("window_pane", {0.9f, 0.95f, 1.f}, -1, 0.05f, 0.04f,
                                       kSkyRadiance * Vector3f(0.85f, 0.92f, 1.f));
    palette_.window_frame = AddMaterial("window_frame", {0.9f, 0.9f, 0.9f}, plaster, 0.5f, 0.04f);
  }

  int FloorMaterial(const std::string& room, Rng* rng) const {
    const int wood = palette_.wood_floor[rng->UniformInt(0, 1)];
    const int tiles = palette_.tiles[rng->UniformInt(0, 1)];
    if (StartsWith(room, "kitchen") || StartsWith(room, "bathroom") || StartsWith(room, "storage")) {
      return tiles;
    }
    if (StartsWith(room, "office") || StartsWith(room, "meeting")) {
      return rng->Bernoulli(0.7) ? palette_.carpet : wood;
    }
    if (StartsWith(room, "hall") || StartsWith(room, "corridor")) return rng->Bernoulli(0.5) ? tiles : wood;
    if (StartsWith(room, "bedroom")) return rng->Bernoulli(0.4) ? palette_.carpet : wood;
    return wood;
  }

  void AddFloorsAndCeilings() {
    Rng rng = rng_.Fork(4);
    const float h = plan_.wall_height, t = static_cast<float>(options_.wall_thickness);
    for (int r = 0; r < static_cast<int>(plan_.rooms.size()); ++r) {
      const Room& room = plan_.rooms[static_cast<size_t>(r)];
      const Vector2f size = room.max - room.min;
      const int floor_material = FloorMaterial(room.name, &rng);
      Mesh& floor = NewMesh(room.name + "_floor", floor_material, SemanticClass::kFloor);
      const float s = UvScale(floor_material);
      AddQuad(&floor, {room.min.x(), room.min.y(), 0.f}, {size.x(), 0.f, 0.f}, {0.f, size.y(), 0.f}, s,
              false);
      // The floor under each door, so the threshold is not a hole.
      for (const Door& d : plan_.doors) {
        if (d.room_a != r) continue;
        const Vector2f half =
            d.along_x ? Vector2f(0.5f * d.width, 0.5f * t) : Vector2f(0.5f * t, 0.5f * d.width);
        const Vector2f lo = d.center - half;
        AddQuad(&floor, {lo.x(), lo.y(), 0.f}, {2.f * half.x(), 0.f, 0.f}, {0.f, 2.f * half.y(), 0.f}, s,
                false);
      }
      Mesh& ceiling = NewMesh(room.name + "_ceiling", palette_.ceiling, SemanticClass::kCeiling);
      AddQuad(&ceiling, {room.min.x(), room.max.y(), h}, {size.x(), 0.f, 0.f}, {0.f, -size.y(), 0.f},
              UvScale(palette_.ceiling), false);
    }
  }

  int WallMaterial(bool outer, Rng* rng) const {
    const int paint = palette_.plaster[static_cast<size_t>(
        rng->UniformInt(0, static_cast<int64_t>(palette_.plaster.size()) - 1))];
    const double r = rng->Uniform();
    if (options_.texture_set == "plain") return paint;
    const double wallpaper = options_.texture_set == "rich" ? 0.3 : 0.15;
    const double brick = options_.texture_set == "rich" ? 0.25 : 0.1;
    if (r < brick) return palette_.brick;
    if (!outer && r < brick + wallpaper) return palette_.wallpaper;
    return paint;
  }

  // One mesh per wall line: full-height boxes between openings, and below
  // (sill) and above (lintel) each opening. Tops and bottoms that meet the
  // ceiling and floor are left out.
  void AddWalls() {
    Rng rng = rng_.Fork(5);
    const float h = plan_.wall_height, t = static_cast<float>(options_.wall_thickness);
    int k = 0;
    for (const WallLine& line : plan_.walls) {
      const int material = WallMaterial(line.outer, &rng);
      const float s = UvScale(material);
      Mesh& wall = NewMesh("wall_" + std::to_string(k++), material, SemanticClass::kWall);
      const unsigned faces_across = line.along_x ? kPosY | kNegY : kPosX | kNegX;
      const unsigned faces_ends = line.along_x ? kPosX | kNegX : kPosY | kNegY;
      const float c0 = line.coord - 0.5f * t, c1 = line.coord + 0.5f * t;
      auto box = [&](float a0, float a1, float z0, float z1, unsigned extra_faces) {
        if (a1 - a0 <= 0.f || z1 - z0 <= 0.f) return;
        const unsigned faces = faces_across | extra_faces;
        if (line.along_x) {
          AddBox(&wall, {a0, c0, z0}, {a1, c1, z1}, s, faces);
        } else {
          AddBox(&wall, {c0, a0, z0}, {c1, a1, z1}, s, faces);
        }
      };
      float cursor = line.lo;
      for (const WallLine::Opening& o : line.openings) {
        box(cursor, o.lo, 0.f, h, faces_ends);
        box(o.lo, o.hi, 0.f, o.bottom, kPosZ);
        box(o.lo, o.hi, o.top, h, kNegZ);
        cursor = o.hi;
      }
      box(cursor, line.hi, 0.f, h, faces_ends);
    }
  }

  // Wall face of room `r` a door or window on its centre line `center` lies
  // on, and the direction into the room.
  Side SideOf(int r, bool along_x, const Vector2f& center) const {
    const Room& room = plan_.rooms[static_cast<size_t>(r)];
    if (along_x) return center.y() < room.min.y() ? Side::kSouth : Side::kNorth;
    return center.x() < room.min.x() ? Side::kWest : Side::kEast;
  }
  static Vector2f Inward(Side side) {
    switch (side) {
      case Side::kSouth:
        return {0.f, 1.f};
      case Side::kNorth:
        return {0.f, -1.f};
      case Side::kWest:
        return {1.f, 0.f};
      case Side::kEast:
        return {-1.f, 0.f};
    }
    return {0.f, 1.f};
  }

  // A box given in wall terms: along [a0, a1] the wall, across [c0, c1]
  // from the centre line toward the room (`inward`), heights [z0, z1].
  static void AddWallBox(Mesh* mesh, bool along_x, const Vector2f& center, const Vector2f& inward, float a0,
                         float a1, float c0, float c1, float z0, float z1, float uv_scale) {
    const float a_base = along_x ? center.x() : center.y();
    const float c_base = along_x ? center.y() : center.x();
    const float sign = along_x ? inward.y() : inward.x();
    const float p0 = c_base + sign * c0, p1 = c_base + sign * c1;
    const float lo_c = std::min(p0, p1), hi_c = std::max(p0, p1);
    if (along_x) {
      AddBox(mesh, {a_base + a0, lo_c, z0}, {a_base + a1, hi_c, z1}, uv_scale);
    } else {
      AddBox(mesh, {lo_c, a_base + a0, z0}, {hi_c, a_base + a1, z1}, uv_scale);
    }
  }

  // Casings around each door on both faces of the wall.
  void AddDoorFrames() {
    Rng rng = rng_.Fork(6);
    const float t = static_cast<float>(options_.wall_thickness);
    for (const Door& d : plan_.doors) {
      const int material = rng.Bernoulli(0.5) ? palette_.paint_white : palette_.wood[rng.UniformInt(0, 1)];
      Mesh& frame = NewMesh("door_frame", material, SemanticClass::kDoorFrame);
      const float s = UvScale(material), hw = 0.5f * d.width;
      for (int r : {d.room_a, d.room_b}) {
        const Vector2f inward = Inward(SideOf(r, d.along_x, d.center));
        const float c0 = 0.5f * t, c1 = 0.5f * t + kCasingDepth;
        AddWallBox(&frame, d.along_x, d.center, inward, -hw - kCasingWidth, -hw, c0, c1, 0.f, d.height, s);
        AddWallBox(&frame, d.along_x, d.center, inward, hw, hw + kCasingWidth, c0, c1, 0.f, d.height, s);
        AddWallBox(&frame, d.along_x, d.center, inward, -hw - kCasingWidth, hw + kCasingWidth, c0, c1,
                   d.height, d.height + kCasingWidth, s);
      }
    }
  }

  // An emissive pane set back in the opening, a frame with a cross of bars
  // in front of it, and an area light so renderers that light from
  // Scene::lights see the daylight too.
  void AddWindows() {
    const float t = static_cast<float>(options_.wall_thickness);
    for (const procedural::Window& w : plan_.windows) {
      const Vector2f inward = Inward(w.side);
      const bool along_x = procedural::RunsAlongX(w.side);
      const float hw = 0.5f * w.width, pane_c = -0.5f * t + kPaneInset;
      Mesh& pane = NewMesh("window_pane", palette_.window_pane, SemanticClass::kWindow);
      const Vector3f normal(inward.x(), inward.y(), 0.f);
      const Vector3f along = along_x ? Vector3f::UnitX() : Vector3f::UnitY();
      const Vector3f center(w.center.x(), w.center.y(), 0.5f * (w.sill + w.top));
      const Vector3f pane_center = center + pane_c * normal;
      // eu x ev must point into the room.
      const Vector3f eu = (Vector3f::UnitZ().cross(normal)) * w.width;
      const Vector3f ev = Vector3f::UnitZ() * (w.top - w.sill);
      AddQuad(&pane, pane_center - 0.5f * eu - 0.5f * ev, eu, ev, 1.f, true);

      const float s = UvScale(palette_.window_frame);
      Mesh& frame = NewMesh("window_frame", palette_.window_frame, SemanticClass::kWindow);
      constexpr float kBar = 0.05f, kBarDepth = 0.04f;
      const float c0 = pane_c + 0.001f, c1 = c0 + kBarDepth;
      AddWallBox(&frame, along_x, w.center, inward, -kBar / 2, kBar / 2, c0, c1, w.sill, w.top, s);
      const float mid = 0.5f * (w.sill + w.top);
      AddWallBox(&frame, along_x, w.center, inward, -hw, -kBar / 2, c0, c1, mid - kBar / 2, mid + kBar / 2,
                 s);
      AddWallBox(&frame, along_x, w.center, inward, kBar / 2, hw, c0, c1, mid - kBar / 2, mid + kBar / 2, s);

      Light light;
      light.type = Light::Type::kArea;
      light.position = pane_center + (kBarDepth + 0.01f) * normal;
      light.direction = normal;
      light.color = {0.85f, 0.92f, 1.f};
      light.intensity = kSkyRadiance;
      light.area_u = along * hw;
      light.area_v = Vector3f::UnitZ() * (0.5f * (w.top - w.sill));
      scene_.lights.push_back(light);
    }
  }

  // A grid of downward area lights, one per kLightSpacing, each with a lamp
  // mesh just above it against the ceiling.
  void AddCeilingLights() {
    const bool office = options_.layout == "office";
    const float h = plan_.wall_height;
    const float half = office ? 0.3f : 0.16f;  // office panels, round apartment lamps
    for (const Room& room : plan_.rooms) {
      const Vector2f size = room.max - room.min;
      const int nx = std::max(1, static_cast<int>(std::lround(size.x() / kLightSpacing)));
      const int ny = std::max(1, static_cast<int>(std::lround(size.y() / kLightSpacing)));
      for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
          const Vector2f c = room.min + Vector2f((i + 0.5f) * size.x() / nx, (j + 0.5f) * size.y() / ny);
          Mesh& lamp = NewMesh(room.name + "_lamp", palette_.lamp, SemanticClass::kLamp);
          if (office) {
            AddBox(&lamp, {c.x() - half, c.y() - half, h - kLampThickness}, {c.x() + half, c.y() + half, h},
                   1.f, kAllFaces & ~kPosZ);
          } else {
            AddCylinder(&lamp, c, h - kLampThickness, h, half * 1.13f, 24, 1.f);
          }
          Light light;
          light.type = Light::Type::kArea;
          light.position = {c.x(), c.y(), h - kLampThickness - 0.005f};
          light.direction = -Vector3f::UnitZ();
          light.color = office ? Vector3f(0.95f, 0.97f, 1.f) : Vector3f(1.f, 0.93f, 0.82f);
          const float area = 4.f * half * half;
          light.intensity = kTargetIrradiance * light.position.z() * light.position.z() / area;
          light.area_u = {half, 0.f, 0.f};
          light.area_v = {0.f, half, 0.f};
          scene_.lights.push_back(light);
        }
      }
    }
  }

  void Furnish(int r, Rng rng) {
    const Room& room = plan_.rooms[static_cast<size_t>(r)];
    const Rect interior = procedural::Interior(room);
    std::vector<WallSpan> spans[4];
    std::vector<Rect> door_zones;
    for (const Door& d : plan_.doors) {
      if (d.room_a != r && d.room_b != r) continue;
      const Side side = SideOf(r, d.along_x, d.center);
      door_zones.push_back(
          Zone(interior, side, d.along_x ? d.center.x() : d.center.y(), 0.5f * d.width, kDoorClearDepth));
      const float a = d.along_x ? d.center.x() : d.center.y();
      spans[static_cast<int>(side)].push_back({a - 0.5f * d.width - kCasingWidth,
                                               a + 0.5f * d.width + kCasingWidth,
                                               std::numeric_limits<float>::max()});
    }
    std::vector<std::pair<Rect, float>> window_zones;
    for (const procedural::Window& w : plan_.windows) {
      if (w.room != r) continue;
      const float a = procedural::RunsAlongX(w.side) ? w.center.x() : w.center.y();
      window_zones.emplace_back(Zone(interior, w.side, a, 0.5f * w.width + 0.05f, kWindowClearDepth), w.sill);
      spans[static_cast<int>(w.side)].push_back(
          {a - 0.5f * w.width, a + 0.5f * w.width, std::numeric_limits<float>::max()});
    }
    RoomPlanner planner(interior, door_zones, window_zones);
    const ItemMaker maker(palette_, room.wall_height, interior.Area(), StartsWith(room.name, "meeting"));

    const std::vector<ItemKind> recipe = Recipe(room.name);
    const int capacity = std::clamp(static_cast<int>(interior.Area() / kAreaPerItem), 1, kMaxItemsPerRoom);
    int count = static_cast<int>(std::lround(options_.furniture_density * capacity));
    if (options_.furniture_density > 0.0) count = std::max(count, 1);
    for (int k = 0; k < count; ++k) {
      const ItemKind kind = k < static_cast<int>(recipe.size()) ? recipe[static_cast<size_t>(k)]
                            : k % 2                             ? ItemKind::kBox
                                                                : ItemKind::kShelf;
      const Item item = maker.Make(kind, &rng);
      for (int attempt = 0; attempt < kPlacementAttempts; ++attempt) {
        Rect target;
        Facing facing;
        if (item.against_wall) {
          const Side side = procedural::kSides[rng.UniformInt(0, 3)];
          facing = side == Side::kSouth   ? Facing::kPosY
                   : side == Side::kNorth ? Facing::kNegY
                   : side == Side::kWest  ? Facing::kPosX
                                          : Facing::kNegX;
          target = AgainstWall(interior, side, item.w, item.d, &rng);
        } else {
          facing = static_cast<Facing>(rng.UniformInt(0, 3));
          const Vector2f size = TurnedSize(item.w, item.d, facing);
          const Vector2f lo(U(&rng, interior.min.x() + kWallGap, interior.max.x() - kWallGap - size.x()),
                            U(&rng, interior.min.y() + kWallGap, interior.max.y() - kWallGap - size.y()));
          target = {lo, lo + size};
        }
        if (!planner.TryPlace(target, item.h)) continue;
        for (const Piece& piece : item.pieces) {
          Mesh& mesh = NewMesh(room.name + "_" + piece.name, piece.material, piece.semantic);
          const float s = UvScale(piece.material);
          for (const Part& p : piece.parts) {
            const Part world = Transform(p, target, facing);
            AddBox(&mesh, world.lo, world.hi, s);
          }
        }
        // Pictures keep clear of it on every wall it stands near, also the
        // wall beside it in a corner.
        for (Side wall : procedural::kSides) {
          if (DistanceToWall(interior, target, wall) > kPictureNearWall) continue;
          const bool along_x = procedural::RunsAlongX(wall);
          spans[static_cast<int>(wall)].push_back(
              {along_x ? target.min.x() : target.min.y(), along_x ? target.max.x() : target.max.y(), item.h});
        }
        break;
      }
    }
    AddPictures(r, interior, spans, &rng);
  }

  // A rectangle on the floor against wall `side`, centred at `a` along it,
  // `half` wide either side and `depth` into the room.
  static Rect Zone(const Rect& interior, Side side, float a, float half, float depth) {
    switch (side) {
      case Side::kSouth:
        return {{a - half, interior.min.y()}, {a + half, interior.min.y() + depth}};
      case Side::kNorth:
        return {{a - half, interior.max.y() - depth}, {a + half, interior.max.y()}};
      case Side::kWest:
        return {{interior.min.x(), a - half}, {interior.min.x() + depth, a + half}};
      case Side::kEast:
        return {{interior.max.x() - depth, a - half}, {interior.max.x(), a + half}};
    }
    return {};
  }

  static float DistanceToWall(const Rect& interior, const Rect& footprint, Side side) {
    switch (side) {
      case Side::kSouth:
        return footprint.min.y() - interior.min.y();
      case Side::kNorth:
        return interior.max.y() - footprint.max.y();
      case Side::kWest:
        return footprint.min.x() - interior.min.x();
      case Side::kEast:
        return interior.max.x() - footprint.max.x();
    }
    return 0.f;
  }

  static Rect AgainstWall(const Rect& interior, Side side, float w, float d, Rng* rng) {
    const bool along_x = procedural::RunsAlongX(side);
    const float lo = (along_x ? interior.min.x() : interior.min.y()) + kWallGap;
    const float hi = (along_x ? interior.max.x() : interior.max.y()) - kWallGap - w;
    const float a = U(rng, lo, std::max(lo, hi));
    switch (side) {
      case Side::kSouth:
        return {{a, interior.min.y() + kWallGap}, {a + w, interior.min.y() + kWallGap + d}};
      case Side::kNorth:
        return {{a, interior.max.y() - kWallGap - d}, {a + w, interior.max.y() - kWallGap}};
      case Side::kWest:
        return {{interior.min.x() + kWallGap, a}, {interior.min.x() + kWallGap + d, a + w}};
      case Side::kEast:
        return {{interior.max.x() - kWallGap - d, a}, {interior.max.x() - kWallGap, a + w}};
    }
    return {};
  }

  // Posters on the walls, clear of doors, windows, tall furniture and each
  // other, between 1 m and just under the ceiling.
  void AddPictures(int r, const Rect& interior, std::vector<WallSpan> (&spans)[4], Rng* rng) {
    const Room& room = plan_.rooms[static_cast<size_t>(r)];
    const float perimeter = 2.f * (interior.Width() + interior.Depth());
    const int count = static_cast<int>(std::lround(options_.furniture_density * perimeter / 4.f));
    for (int k = 0; k < count; ++k) {
      for (int attempt = 0; attempt < kPlacementAttempts; ++attempt) {
        const Side side = procedural::kSides[rng->UniformInt(0, 3)];
        const bool along_x = procedural::RunsAlongX(side);
        const float length = along_x ? interior.Width() : interior.Depth();
        if (length < 1.2f) continue;
        const float pw = U(rng, 0.4, std::min(1.2f, length - 0.6f));
        const float ph = std::min(U(rng, 0.3, 0.9), 1.5f * pw);
        const float bottom = std::max(1.0f, U(rng, 1.35, 1.65) - 0.5f * ph);
        const float top = bottom + ph;
        if (top > room.wall_height - 0.25f) continue;
        const float lo = (along_x ? interior.min.x() : interior.min.y()) + 0.3f;
        const float a0 = U(rng, lo, lo + length - 0.6f - pw), a1 = a0 + pw;
        bool clear = true;
        for (const WallSpan& s : spans[static_cast<int>(side)]) {
          if (s.top > bottom - 0.1f && a0 < s.hi + kPictureClearance && s.lo - kPictureClearance < a1)
            clear = false;
        }
        if (!clear) continue;
        spans[static_cast<int>(side)].push_back({a0, a1, std::numeric_limits<float>::max()});
        const int material = palette_.posters[static_cast<size_t>(
            rng->UniformInt(0, static_cast<int64_t>(palette_.posters.size()) - 1))];
        Mesh& picture = NewMesh(room.name + "_picture", material, SemanticClass::kPicture);
        const Rect foot = Zone(interior, side, 0.5f * (a0 + a1), 0.5f * pw, kPictureWallGap + kPictureDepth);
        Rect box = foot;
        // Leave the gap between the wall face and the picture's back.
        switch (side) {
          case Side::kSouth:
            box.min.y() += kPictureWallGap;
            break;
          case Side::kNorth:
            box.max.y() -= kPictureWallGap;
            break;
          case Side::kWest:
            box.min.x() += kPictureWallGap;
            break;
          case Side::kEast:
            box.max.x() -= kPictureWallGap;
            break;
        }
        AddBox(&picture, {box.min.x(), box.min.y(), bottom}, {box.max.x(), box.max.y(), top}, 1.f, kAllFaces,
               true);
        break;
      }
    }
  }

  const ProceduralOptions& options_;
  Rng rng_;
  Scene scene_;
  FloorPlan plan_;
  Palette palette_;
  std::vector<float> texture_tile_;  // metres per repeat, per texture
};

}  // namespace

bool ProceduralOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (layout != "apartment" && layout != "office") {
    return fail("layout: must be apartment or office, not '" + layout + "'");
  }
  if (num_rooms < 1 || num_rooms > kMaxRooms) {
    return fail("num_rooms: must be in [1, " + std::to_string(kMaxRooms) + "]");
  }
  if (!(total_area > 0.0)) return fail("total_area: must be > 0");
  if (total_area < kMinAreaPerRoom * num_rooms) {
    return fail("total_area: must be at least " + std::to_string(static_cast<int>(kMinAreaPerRoom)) +
                " m^2 per room");
  }
  if (!(furniture_density >= 0.0 && furniture_density <= 1.0)) {
    return fail("furniture_density: must be in [0, 1]");
  }
  if (procedural::TextureContrast(texture_set) < 0.f) {
    return fail("texture_set: must be mixed, plain or rich, not '" + texture_set + "'");
  }
  if (!(wall_height_min <= wall_height_max)) return fail("wall_height_min: must be <= wall_height_max");
  if (!(wall_height_max <= 10.0)) return fail("wall_height_max: must be <= 10 m");
  if (!(wall_thickness >= 0.02 && wall_thickness <= 0.5)) {
    return fail("wall_thickness: must be in [0.02, 0.5]");
  }
  if (!(door_width >= 0.6 && door_width <= 1.6)) return fail("door_width: must be in [0.6, 1.6]");
  if (!(door_height >= 1.5)) return fail("door_height: must be >= 1.5");
  if (!(door_height <= wall_height_min - 0.2)) {
    return fail("door_height: must be <= wall_height_min - 0.2 (a lintel above every door)");
  }
  if (texture_resolution < 8 || texture_resolution > 4096) {
    return fail("texture_resolution: must be in [8, 4096]");
  }
  return true;
}

Scene GenerateProceduralScene(const ProceduralOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("procedural scene: " + why);
  return Builder(options, Rng(options.seed)).Build();
}

}  // namespace simslam
