// Tests of the procedural indoor generator: determinism, floor-plan facts
// (area, heights, corridor), connectivity through doors and around furniture,
// non-overlapping furniture, well-formed meshes, lights and textures.
#include "simslam/scenes/procedural.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "simslam/scenes/scene_config.h"

namespace simslam {
namespace {

// Robot footprint for walkability: a 0.25 m radius disc, as a square.
constexpr float kRobotRadius = 0.25f;
constexpr float kCell = 0.1f;
// Objects whose box reaches below this height block the robot.
constexpr float kObstacleHeight = 0.6f;
// Boxes may touch (a box standing on a desk) but not overlap by more.
constexpr float kContactTolerance = 1e-3f;
constexpr float kNormalTolerance = 1e-4f;
constexpr float kHeightTolerance = 1e-5f;
constexpr double kAreaTolerance = 0.02;  // relative to total_area
// Ceiling lights hang at most this far below the ceiling.
constexpr float kCeilingBand = 0.3f;
// Irradiance from a room's own lights at the centre of its floor (1/d^2,
// no occlusion): bright enough to see, not blinding.
constexpr double kMinFloorIrradiance = 1.0;
constexpr double kMaxFloorIrradiance = 30.0;
constexpr float kMinOfficeCorridor = 15.f;
constexpr double kPlainToRichVariance = 0.05;
// Mean colour step between the last and first column of a tileable texture,
// relative to the largest such step between neighbouring columns inside it
// (pattern edges such as grout lines or stripes are allowed at the seam).
constexpr double kSeamToNeighbourStep = 1.5;
constexpr size_t kMaxTriangles = 50000;

// The options of configs/scenes/{small_apartment,large_apartment,office}.yaml
// (ShippedConfigsGenerateTheTestedScenes keeps them in step).
ProceduralOptions SmallApartment() { return {}; }
ProceduralOptions LargeApartment() {
  ProceduralOptions o;
  o.num_rooms = 9;
  o.total_area = 140.0;
  o.seed = 2;
  return o;
}
ProceduralOptions Office() {
  ProceduralOptions o;
  o.layout = "office";
  o.num_rooms = 10;
  o.total_area = 180.0;
  o.wall_height_min = 2.6;
  o.wall_height_max = 3.0;
  o.seed = 3;
  return o;
}

const std::map<std::string, ProceduralOptions>& Configs() {
  static const std::map<std::string, ProceduralOptions> configs = [] {
    std::map<std::string, ProceduralOptions> c;
    c["small_apartment"] = SmallApartment();
    c["large_apartment"] = LargeApartment();
    c["office"] = Office();
    ProceduralOptions dense = LargeApartment();
    dense.furniture_density = 1.0;
    dense.seed = 11;
    c["dense_apartment"] = dense;
    ProceduralOptions dense_office = Office();
    dense_office.furniture_density = 1.0;
    dense_office.seed = 12;
    c["dense_office"] = dense_office;
    ProceduralOptions one_room;
    one_room.num_rooms = 1;
    one_room.total_area = 20.0;
    one_room.seed = 5;
    c["one_room"] = one_room;
    return c;
  }();
  return configs;
}

const Scene& Generated(const std::string& name) {
  static std::map<std::string, Scene> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, GenerateProceduralScene(Configs().at(name))).first;
  return it->second;
}

Box3 BoundsOf(const Mesh& mesh) {
  Box3 box;
  for (const Eigen::Vector3f& p : mesh.positions) box.Extend(p);
  return box;
}

bool IsFurniture(SemanticClass c) {
  switch (c) {
    case SemanticClass::kTable:
    case SemanticClass::kChair:
    case SemanticClass::kBed:
    case SemanticClass::kSofa:
    case SemanticClass::kShelf:
    case SemanticClass::kCabinet:
    case SemanticClass::kBox:
    case SemanticClass::kPicture:
    case SemanticClass::kLamp:
      return true;
    default:
      return false;
  }
}

bool Overlap(const Box3& a, const Box3& b, float tolerance) {
  for (int k = 0; k < 3; ++k) {
    if (std::min(a.max[k], b.max[k]) - std::max(a.min[k], b.min[k]) <= tolerance) return false;
  }
  return true;
}

bool Contains(const Box3& outer, const Box3& inner, float tolerance) {
  return (inner.min.array() >= outer.min.array() - tolerance).all() &&
         (inner.max.array() <= outer.max.array() + tolerance).all();
}

// Möller-Trumbore: does segment a->b cross the triangle?
bool SegmentHitsTriangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& v0,
                         const Eigen::Vector3f& v1, const Eigen::Vector3f& v2) {
  const Eigen::Vector3f d = b - a, e1 = v1 - v0, e2 = v2 - v0;
  const Eigen::Vector3f p = d.cross(e2);
  const float det = e1.dot(p);
  if (std::abs(det) < 1e-12f) return false;
  const Eigen::Vector3f s = a - v0;
  const float u = s.dot(p) / det;
  if (u < 0.f || u > 1.f) return false;
  const Eigen::Vector3f q = s.cross(e1);
  const float v = d.dot(q) / det;
  if (v < 0.f || u + v > 1.f) return false;
  const float t = e2.dot(q) / det;
  return t >= 0.f && t <= 1.f;
}

bool SegmentHitsWall(const Scene& scene, const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  for (const Mesh& mesh : scene.meshes) {
    if (mesh.semantic != SemanticClass::kWall) continue;
    for (const Eigen::Vector3i& t : mesh.triangles) {
      if (SegmentHitsTriangle(a, b, mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]))
        return true;
    }
  }
  return false;
}

bool Inside(const Room& room, const Eigen::Vector2f& p, float margin = 0.f) {
  return p.x() > room.min.x() + margin && p.x() < room.max.x() - margin && p.y() > room.min.y() + margin &&
         p.y() < room.max.y() - margin;
}

class ProceduralSceneTest : public ::testing::TestWithParam<std::string> {
 protected:
  const Scene& scene() const { return Generated(GetParam()); }
  const ProceduralOptions& options() const { return Configs().at(GetParam()); }
};

TEST_P(ProceduralSceneTest, MeshesAreWellFormed) {
  std::string why;
  ASSERT_TRUE(scene().IsValid(&why)) << why;
  std::set<uint16_t> ids;
  for (const Mesh& mesh : scene().meshes) {
    SCOPED_TRACE(mesh.name);
    EXPECT_GT(mesh.instance_id, 0);
    EXPECT_TRUE(ids.insert(mesh.instance_id).second) << "duplicate instance id " << mesh.instance_id;
    EXPECT_NE(mesh.semantic, SemanticClass::kUnknown);
    ASSERT_FALSE(mesh.triangles.empty());
    ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
    ASSERT_EQ(mesh.uvs.size(), mesh.positions.size());
    for (const Eigen::Vector3f& p : mesh.positions) ASSERT_TRUE(p.allFinite());
    for (const Eigen::Vector3f& n : mesh.normals) ASSERT_NEAR(n.norm(), 1.f, kNormalTolerance);
    for (const Eigen::Vector2f& uv : mesh.uvs) ASSERT_TRUE(uv.allFinite());
    const int n = static_cast<int>(mesh.positions.size());
    for (const Eigen::Vector3i& t : mesh.triangles) {
      ASSERT_TRUE((t.array() >= 0).all() && (t.array() < n).all());
      // Counter-clockwise seen from the side the normals point to.
      const Eigen::Vector3f face =
          (mesh.positions[t[1]] - mesh.positions[t[0]]).cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
      ASSERT_GT(face.norm(), 0.f) << "degenerate triangle";
      for (int k = 0; k < 3; ++k) ASSERT_GT(face.dot(mesh.normals[t[k]]), 0.f) << "clockwise triangle";
    }
  }
  EXPECT_LT(scene().TriangleCount(), kMaxTriangles);
}

TEST_P(ProceduralSceneTest, FloorAreaMatchesTarget) {
  EXPECT_NEAR(scene().FloorArea(), options().total_area, kAreaTolerance * options().total_area);
  EXPECT_EQ(static_cast<int>(scene().rooms.size()), options().num_rooms + 1);  // plus the hall or corridor
}

TEST_P(ProceduralSceneTest, WallHeightsWithinRangeAndWallsReachThem) {
  for (const Room& room : scene().rooms) {
    EXPECT_GE(room.wall_height, options().wall_height_min);
    EXPECT_LE(room.wall_height, options().wall_height_max);
  }
  const float h = scene().rooms.front().wall_height;
  for (const Mesh& mesh : scene().meshes) {
    if (mesh.semantic != SemanticClass::kWall) continue;
    const Box3 box = BoundsOf(mesh);
    EXPECT_NEAR(box.min.z(), 0.f, kHeightTolerance) << mesh.name;
    EXPECT_NEAR(box.max.z(), h, kHeightTolerance) << mesh.name;
  }
}

TEST_P(ProceduralSceneTest, EveryRoomHasACeilingLightAndLamp) {
  for (const Room& room : scene().rooms) {
    SCOPED_TRACE(room.name);
    double irradiance = 0.0;
    int lights = 0;
    const Eigen::Vector3f floor_center(0.5f * (room.min.x() + room.max.x()),
                                       0.5f * (room.min.y() + room.max.y()), 0.f);
    for (const Light& light : scene().lights) {
      if (!Inside(room, light.position.head<2>())) continue;
      const bool ceiling =
          light.position.z() < room.wall_height && light.position.z() > room.wall_height - kCeilingBand;
      if (!ceiling) continue;
      ++lights;
      const Eigen::Vector3f to_floor = floor_center - light.position;
      const double d2 = to_floor.squaredNorm();
      const double cos_floor = -to_floor.z() / std::sqrt(d2);
      if (light.type == Light::Type::kArea) {
        EXPECT_LT(light.direction.z(), -0.99f) << "area light not facing down";
        const double area = 4.0 * light.area_u.cross(light.area_v).norm();
        const double cos_light = light.direction.dot(to_floor.normalized());
        irradiance += light.intensity * area * std::max(0.0, cos_light) * cos_floor / d2;
      } else {
        irradiance += light.intensity * cos_floor / d2;
      }
      // A lamp mesh right above the light.
      bool lamp = false;
      for (const Mesh& mesh : scene().meshes) {
        if (mesh.semantic != SemanticClass::kLamp) continue;
        const Box3 box = BoundsOf(mesh);
        lamp |= light.position.x() > box.min.x() && light.position.x() < box.max.x() &&
                light.position.y() > box.min.y() && light.position.y() < box.max.y() &&
                box.min.z() >= light.position.z() && box.max.z() <= room.wall_height + kHeightTolerance;
      }
      EXPECT_TRUE(lamp);
    }
    EXPECT_GE(lights, 1);
    EXPECT_GE(irradiance, kMinFloorIrradiance);
    EXPECT_LE(irradiance, kMaxFloorIrradiance);
  }
}

TEST_P(ProceduralSceneTest, DoorsConnectEveryRoom) {
  const size_t n = scene().rooms.size();
  std::vector<std::vector<int>> adjacent(n);
  for (const Door& d : scene().doors) {
    ASSERT_GE(d.room_a, 0);
    ASSERT_LT(d.room_a, static_cast<int>(n));
    ASSERT_GE(d.room_b, 0);
    ASSERT_LT(d.room_b, static_cast<int>(n));
    EXPECT_FLOAT_EQ(d.width, static_cast<float>(options().door_width));
    EXPECT_FLOAT_EQ(d.height, static_cast<float>(options().door_height));
    adjacent[static_cast<size_t>(d.room_a)].push_back(d.room_b);
    adjacent[static_cast<size_t>(d.room_b)].push_back(d.room_a);
  }
  std::vector<bool> seen(n, false);
  std::vector<int> queue = {0};
  seen[0] = true;
  for (size_t head = 0; head < queue.size(); ++head) {
    for (int next : adjacent[static_cast<size_t>(queue[head])]) {
      if (!seen[static_cast<size_t>(next)]) {
        seen[static_cast<size_t>(next)] = true;
        queue.push_back(next);
      }
    }
  }
  EXPECT_EQ(queue.size(), n);
}

TEST_P(ProceduralSceneTest, DoorOpeningsAreCutThroughWalls) {
  const float t = static_cast<float>(options().wall_thickness);
  for (const Door& d : scene().doors) {
    const Eigen::Vector3f across = d.along_x ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitX();
    const Eigen::Vector3f along = d.along_x ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
    const Eigen::Vector3f c(d.center.x(), d.center.y(), 0.f);
    const float reach = 0.5f * t + 0.1f;
    for (float offset : {0.f, 0.5f * d.width - 0.05f, -0.5f * d.width + 0.05f}) {
      for (float z : {0.1f, 1.0f, d.height - 0.1f}) {
        const Eigen::Vector3f p = c + offset * along + z * Eigen::Vector3f::UnitZ();
        EXPECT_FALSE(SegmentHitsWall(scene(), p - reach * across, p + reach * across))
            << "door " << d.room_a << "-" << d.room_b << " blocked at offset " << offset << " z " << z;
      }
    }
    // Beside the opening and above it the wall is solid.
    const Eigen::Vector3f beside = c + (0.5f * d.width + 0.1f) * along + Eigen::Vector3f::UnitZ();
    EXPECT_TRUE(SegmentHitsWall(scene(), beside - reach * across, beside + reach * across));
    const Eigen::Vector3f above = c + (d.height + 0.1f) * Eigen::Vector3f::UnitZ();
    EXPECT_TRUE(SegmentHitsWall(scene(), above - reach * across, above + reach * across));
  }
}

// Free floor: inside a room (or a door passage) by the robot radius, and
// outside every low obstacle's footprint grown by the robot radius. A BFS
// from the hall must reach free floor in every room.
TEST_P(ProceduralSceneTest, WalkableFloorConnectsEveryRoom) {
  const float t = static_cast<float>(options().wall_thickness);
  std::vector<Box3> obstacles;
  for (const Mesh& mesh : scene().meshes) {
    if (!IsFurniture(mesh.semantic)) continue;
    const Box3 box = BoundsOf(mesh);
    if (box.min.z() < kObstacleHeight) obstacles.push_back(box);
  }
  Eigen::Vector2f lo = scene().rooms.front().min, hi = scene().rooms.front().max;
  for (const Room& room : scene().rooms) lo = lo.cwiseMin(room.min), hi = hi.cwiseMax(room.max);
  lo -= Eigen::Vector2f::Constant(1.f);
  hi += Eigen::Vector2f::Constant(1.f);
  const int nx = static_cast<int>((hi.x() - lo.x()) / kCell),
            ny = static_cast<int>((hi.y() - lo.y()) / kCell);
  auto center = [&](int i, int j) {
    return Eigen::Vector2f(lo + kCell * Eigen::Vector2f(i + 0.5f, j + 0.5f));
  };
  auto free = [&](const Eigen::Vector2f& p) {
    bool floor = false;
    for (const Room& room : scene().rooms) floor |= Inside(room, p, kRobotRadius);
    for (const Door& d : scene().doors) {
      const Eigen::Vector2f q = p - d.center;
      const float a = d.along_x ? q.x() : q.y(), c = d.along_x ? q.y() : q.x();
      floor |=
          std::abs(a) < 0.5f * d.width - kRobotRadius && std::abs(c) < 0.5f * t + kRobotRadius + 2.f * kCell;
    }
    if (!floor) return false;
    for (const Box3& b : obstacles) {
      if (p.x() > b.min.x() - kRobotRadius && p.x() < b.max.x() + kRobotRadius &&
          p.y() > b.min.y() - kRobotRadius && p.y() < b.max.y() + kRobotRadius) {
        return false;
      }
    }
    return true;
  };
  std::vector<uint8_t> state(static_cast<size_t>(nx) * ny, 0);  // 0 blocked, 1 free, 2 reached
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) state[static_cast<size_t>(j) * nx + i] = free(center(i, j)) ? 1 : 0;
  }
  auto room_cells = [&](const Room& room) {
    std::vector<size_t> cells;
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const size_t k = static_cast<size_t>(j) * nx + i;
        if (state[k] != 0 && Inside(room, center(i, j))) cells.push_back(k);
      }
    }
    return cells;
  };
  const std::vector<size_t> start = room_cells(scene().rooms.front());
  ASSERT_FALSE(start.empty());
  std::vector<size_t> queue = {start.front()};
  state[start.front()] = 2;
  for (size_t head = 0; head < queue.size(); ++head) {
    const int i = static_cast<int>(queue[head] % nx), j = static_cast<int>(queue[head] / nx);
    const int next[4][2] = {{i + 1, j}, {i - 1, j}, {i, j + 1}, {i, j - 1}};
    for (const auto& [a, b] : next) {
      if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
      const size_t k = static_cast<size_t>(b) * nx + a;
      if (state[k] == 1) {
        state[k] = 2;
        queue.push_back(k);
      }
    }
  }
  for (const Room& room : scene().rooms) {
    const std::vector<size_t> cells = room_cells(room);
    EXPECT_FALSE(cells.empty()) << room.name << " has no free floor";
    EXPECT_TRUE(std::any_of(cells.begin(), cells.end(), [&](size_t k) { return state[k] == 2; }))
        << room.name << " cannot be walked to from " << scene().rooms.front().name;
  }
}

TEST_P(ProceduralSceneTest, FurnitureDoesNotOverlapFurnitureOrWalls) {
  std::vector<const Mesh*> furniture, walls;
  for (const Mesh& mesh : scene().meshes) {
    if (IsFurniture(mesh.semantic)) furniture.push_back(&mesh);
    if (mesh.semantic == SemanticClass::kWall) walls.push_back(&mesh);
  }
  ASSERT_FALSE(walls.empty());
  for (size_t i = 0; i < furniture.size(); ++i) {
    const Box3 a = BoundsOf(*furniture[i]);
    for (size_t j = i + 1; j < furniture.size(); ++j) {
      const Box3 b = BoundsOf(*furniture[j]);
      // Boxes stand on shelf boards, inside the shelf's box.
      const bool shelved =
          (furniture[i]->semantic == SemanticClass::kShelf && furniture[j]->semantic == SemanticClass::kBox &&
           Contains(a, b, kContactTolerance)) ||
          (furniture[j]->semantic == SemanticClass::kShelf && furniture[i]->semantic == SemanticClass::kBox &&
           Contains(b, a, kContactTolerance));
      EXPECT_TRUE(shelved || !Overlap(a, b, kContactTolerance))
          << furniture[i]->name << " overlaps " << furniture[j]->name;
    }
    for (const Mesh* wall : walls) {
      EXPECT_FALSE(Overlap(a, BoundsOf(*wall), kContactTolerance))
          << furniture[i]->name << " is in " << wall->name;
    }
  }
}

TEST_P(ProceduralSceneTest, WindowPanesGlowIntoRooms) {
  int panes = 0;
  for (const Mesh& mesh : scene().meshes) {
    if (mesh.semantic != SemanticClass::kWindow ||
        scene().materials[static_cast<size_t>(mesh.material)].emission.isZero()) {
      continue;
    }
    ++panes;
    const Box3 box = BoundsOf(mesh);
    const Eigen::Vector3f c = 0.5f * (box.min + box.max);
    const Eigen::Vector2f inside = (c + 0.3f * mesh.normals.front()).head<2>();
    EXPECT_TRUE(std::any_of(scene().rooms.begin(), scene().rooms.end(),
                            [&](const Room& r) { return Inside(r, inside); }))
        << mesh.name << " does not face a room";
  }
  // Every room but the hall has an outer wall, and so a window.
  EXPECT_GE(panes, options().num_rooms);
}

TEST_P(ProceduralSceneTest, TileableTexturesWrapSeamlessly) {
  for (const Texture& texture : scene().textures) {
    if (texture.name.find("poster") != std::string::npos) continue;
    SCOPED_TRACE(texture.name);
    const ImageRgb8& im = texture.image;
    ASSERT_EQ(im.width, options().texture_resolution);
    ASSERT_EQ(im.height, options().texture_resolution);
    auto step = [&](int x0, int x1) {
      double sum = 0.0;
      for (int y = 0; y < im.height; ++y) {
        for (int c = 0; c < 3; ++c) sum += std::abs(int(im.at(x0, y, c)) - int(im.at(x1, y, c)));
      }
      return sum / im.height;
    };
    double neighbour = 0.0;
    for (int x = 0; x + 1 < im.width; ++x) neighbour = std::max(neighbour, step(x, x + 1));
    EXPECT_LE(step(im.width - 1, 0), kSeamToNeighbourStep * neighbour);
  }
}

INSTANTIATE_TEST_SUITE_P(Configs, ProceduralSceneTest,
                         ::testing::Values("small_apartment", "large_apartment", "office", "dense_apartment",
                                           "dense_office", "one_room"));

TEST(ProceduralOptionsTest, DefaultsAreValid) {
  std::string why;
  EXPECT_TRUE(ProceduralOptions{}.IsValid(&why)) << why;
  EXPECT_TRUE(LargeApartment().IsValid(&why)) << why;
  EXPECT_TRUE(Office().IsValid(&why)) << why;
}

TEST(ProceduralOptionsTest, RejectsBadOptions) {
  auto rejected = [](ProceduralOptions o) {
    std::string why;
    const bool valid = o.IsValid(&why);
    return !valid && !why.empty();
  };
  ProceduralOptions o;
  o.num_rooms = 0;
  EXPECT_TRUE(rejected(o));
  o = {};
  o.total_area = -10.0;
  EXPECT_TRUE(rejected(o));
  o = {};
  o.total_area = 10.0;  // 4 rooms cannot fit
  EXPECT_TRUE(rejected(o));
  o = {};
  o.furniture_density = 1.5;
  EXPECT_TRUE(rejected(o));
  o = {};
  o.furniture_density = -0.1;
  EXPECT_TRUE(rejected(o));
  o = {};
  o.wall_height_min = 3.0;
  o.wall_height_max = 2.6;
  EXPECT_TRUE(rejected(o));
  o = {};
  o.layout = "castle";
  EXPECT_TRUE(rejected(o));
  o = {};
  o.texture_set = "shiny";
  EXPECT_TRUE(rejected(o));
  o = {};
  o.door_height = 2.5;  // taller than the lowest wall allows
  EXPECT_TRUE(rejected(o));
  o = {};
  o.texture_resolution = 0;
  EXPECT_TRUE(rejected(o));
  EXPECT_THROW(GenerateProceduralScene(o), std::exception);
}

TEST(ProceduralSceneTest, SameSeedSameSceneDifferentSeedDifferentScene) {
  const Scene a = GenerateProceduralScene(SmallApartment());
  const Scene b = GenerateProceduralScene(SmallApartment());
  EXPECT_EQ(a.Hash(), b.Hash());
  EXPECT_EQ(a.name, "apartment_seed1");
  ProceduralOptions other = SmallApartment();
  other.seed = 2;
  EXPECT_NE(GenerateProceduralScene(other).Hash(), a.Hash());
}

// Sub-tasks draw from forked generators, so furnishing more does not move
// the walls.
TEST(ProceduralSceneTest, FloorPlanDoesNotDependOnFurnitureDensity) {
  ProceduralOptions sparse = LargeApartment(), dense = LargeApartment();
  sparse.furniture_density = 0.1;
  dense.furniture_density = 0.9;
  const Scene a = GenerateProceduralScene(sparse), b = GenerateProceduralScene(dense);
  ASSERT_EQ(a.rooms.size(), b.rooms.size());
  for (size_t r = 0; r < a.rooms.size(); ++r) {
    EXPECT_EQ(a.rooms[r].min, b.rooms[r].min);
    EXPECT_EQ(a.rooms[r].max, b.rooms[r].max);
  }
  ASSERT_EQ(a.doors.size(), b.doors.size());
  for (size_t d = 0; d < a.doors.size(); ++d) EXPECT_EQ(a.doors[d].center, b.doors[d].center);
}

TEST(ProceduralSceneTest, FurnitureDensityScalesItemCount) {
  auto furniture = [](double density) {
    ProceduralOptions o = LargeApartment();
    o.furniture_density = density;
    const Scene s = GenerateProceduralScene(o);
    return std::count_if(s.meshes.begin(), s.meshes.end(), [](const Mesh& m) {
      return IsFurniture(m.semantic) && m.semantic != SemanticClass::kLamp;
    });
  };
  EXPECT_EQ(furniture(0.0), 0);
  const auto sparse = furniture(0.2), dense = furniture(1.0);
  EXPECT_GT(sparse, 0);
  EXPECT_GT(dense, 2 * sparse);
}

TEST(ProceduralSceneTest, WindowsCanBeTurnedOff) {
  ProceduralOptions o = SmallApartment();
  o.windows = false;
  const Scene s = GenerateProceduralScene(o);
  EXPECT_TRUE(std::none_of(s.meshes.begin(), s.meshes.end(),
                           [](const Mesh& m) { return m.semantic == SemanticClass::kWindow; }));
}

TEST(ProceduralSceneTest, FixedWallHeightIsHonoured) {
  ProceduralOptions o = SmallApartment();
  o.wall_height_min = o.wall_height_max = 3.0;
  for (uint64_t seed : {1u, 2u, 3u}) {
    o.seed = seed;
    for (const Room& room : GenerateProceduralScene(o).rooms) EXPECT_FLOAT_EQ(room.wall_height, 3.f);
  }
}

TEST(ProceduralSceneTest, OfficeHasALongCorridorEveryRoomOpensOnto) {
  const Scene& s = Generated("office");
  const Room& corridor = s.rooms.front();
  EXPECT_EQ(corridor.name, "corridor");
  const Eigen::Vector2f size = corridor.max - corridor.min;
  EXPECT_GE(size.maxCoeff(), kMinOfficeCorridor);
  std::set<int> opens;
  for (const Door& d : s.doors) {
    if (d.room_a == 0) opens.insert(d.room_b);
    if (d.room_b == 0) opens.insert(d.room_a);
  }
  EXPECT_EQ(static_cast<int>(opens.size()), Office().num_rooms);
}

TEST(ProceduralSceneTest, ShippedConfigsGenerateTheTestedScenes) {
  const std::string dir = std::string(SIMSLAM_SOURCE_DIR) + "/configs/scenes/";
  EXPECT_EQ(LoadSceneFromPath(dir + "small_apartment.yaml").Hash(), Generated("small_apartment").Hash());
  EXPECT_EQ(LoadSceneFromPath(dir + "large_apartment.yaml").Hash(), Generated("large_apartment").Hash());
  EXPECT_EQ(LoadSceneFromPath(dir + "office.yaml").Hash(), Generated("office").Hash());
}

TEST(ProceduralSceneTest, PlainTexturesHaveFarLessVarianceThanRich) {
  auto mean_variance = [](const std::string& set) {
    ProceduralOptions o = SmallApartment();
    o.texture_set = set;
    o.texture_resolution = 64;
    const Scene s = GenerateProceduralScene(o);
    // Per channel, so a uniform brown counts as no texture at all.
    double total = 0.0;
    for (const Texture& t : s.textures) {
      const size_t pixels = t.image.data.size() / 3;
      for (int c = 0; c < 3; ++c) {
        double sum = 0.0, sum2 = 0.0;
        for (size_t i = 0; i < pixels; ++i) {
          const double v = t.image.data[i * 3 + static_cast<size_t>(c)];
          sum += v;
          sum2 += v * v;
        }
        total += sum2 / pixels - (sum / pixels) * (sum / pixels);
      }
    }
    return total / (3.0 * s.textures.size());
  };
  const double plain = mean_variance("plain"), mixed = mean_variance("mixed"), rich = mean_variance("rich");
  EXPECT_LT(plain, kPlainToRichVariance * rich);
  EXPECT_LT(plain, mixed);
  EXPECT_LT(mixed, rich);
}

}  // namespace
}  // namespace simslam
