// The Scene: triangle meshes in the z-up metric world frame, materials,
// textures, lights, and per-object instance ids and semantic classes.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "simslam/core/image.h"

namespace simslam {

// Semantic classes, stable numbers (written into instance/class images).
enum class SemanticClass : uint16_t {
  kUnknown = 0,
  kFloor = 1,
  kWall = 2,
  kCeiling = 3,
  kDoorFrame = 4,
  kWindow = 5,
  kTable = 6,
  kChair = 7,
  kBed = 8,
  kSofa = 9,
  kShelf = 10,
  kCabinet = 11,
  kBox = 12,
  kPicture = 13,
  kLamp = 14,
  kObject = 15,  // anything loaded from a mesh file without a class
};
const char* SemanticClassName(SemanticClass c);

// An 8-bit sRGB texture (decoded to linear by the renderers).
struct Texture {
  std::string name;  // file path or procedural name, for export and messages
  ImageRgb8 image;   // 3 channels, sRGB
};

struct Material {
  std::string name;
  Eigen::Vector3f base_color{0.8f, 0.8f, 0.8f};  // linear RGB albedo; multiplies the texture
  int texture = -1;                              // index into Scene::textures, -1 = none
  float roughness = 0.8f;                        // 0 mirror-like .. 1 fully diffuse
  float specular = 0.04f;                        // reflectance at normal incidence (dielectrics ~0.04)
  Eigen::Vector3f emission{0.f, 0.f, 0.f};       // emitted radiance (linear), lamps and windows
};

// One object: an indexed triangle mesh with one material, already in world
// coordinates (no instancing, so renderers and exporters stay simple).
struct Mesh {
  std::string name;
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // empty or one per vertex (unit)
  std::vector<Eigen::Vector2f>
      uvs;  // empty or one per vertex; v = 0 is the texture's bottom row (OpenGL/OBJ)
  std::vector<std::array<uint8_t, 3>> colors;  // empty or one per vertex (sRGB); replace the material colour
  std::vector<Eigen::Vector3i> triangles;
  int material = 0;          // index into Scene::materials
  uint16_t instance_id = 0;  // unique per object, 0 = none (background)
  SemanticClass semantic = SemanticClass::kUnknown;
};

struct Light {
  enum class Type { kPoint, kSpot, kArea, kSun };
  Type type = Type::kPoint;
  Eigen::Vector3f position{0.f, 0.f, 2.5f};   // point, spot, area centre
  Eigen::Vector3f direction{0.f, 0.f, -1.f};  // spot axis, area normal, sun travel direction (unit)
  Eigen::Vector3f color{1.f, 1.f, 1.f};       // linear RGB
  float intensity = 10.f;                     // point/spot: W/sr-like; area: radiance; sun: irradiance
  float spot_inner_rad = 0.5f;                // full intensity inside this half-angle
  float spot_outer_rad = 0.8f;                // zero outside this half-angle
  Eigen::Vector3f area_u{0.5f, 0.f, 0.f};     // area light half-extent vectors (centre +- u +- v)
  Eigen::Vector3f area_v{0.f, 0.5f, 0.f};
};
const char* LightTypeName(Light::Type type);

// Axis-aligned box, used for bounds, rooms and furniture footprints.
struct Box3 {
  Eigen::Vector3f min{std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                      std::numeric_limits<float>::max()};
  Eigen::Vector3f max{std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest(),
                      std::numeric_limits<float>::lowest()};
  void Extend(const Eigen::Vector3f& p) { min = min.cwiseMin(p), max = max.cwiseMax(p); }
  bool Empty() const { return (min.array() > max.array()).any(); }
  Eigen::Vector3f Size() const { return Empty() ? Eigen::Vector3f::Zero() : Eigen::Vector3f(max - min); }
};

// Floor-plan facts of a procedural scene, for statistics, tests and tours.
struct Room {
  std::string name;          // "living", "bedroom_1", "corridor", ...
  Eigen::Vector2f min, max;  // interior rectangle on the floor (inside the walls)
  float wall_height = 2.6f;
};
struct Door {
  int room_a = -1, room_b = -1;  // indices into rooms
  Eigen::Vector2f center;        // on the shared wall's centre line
  bool along_x = true;           // opening spans x (wall is horizontal in plan)
  float width = 0.9f;
  float height = 2.1f;
};

struct Scene {
  std::string name;
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Light> lights;
  std::vector<Room> rooms;  // empty for scenes loaded from a file
  std::vector<Door> doors;
  float ambient = 0.15f;  // ambient/sky radiance, so unlit corners are not black

  size_t TriangleCount() const;
  size_t VertexCount() const;
  Box3 Bounds() const;
  // Floor area in m^2: sum of room rectangles, or the upward-facing area of
  // floor-class triangles for loaded meshes.
  double FloorArea() const;
  // Stable fingerprint of geometry, materials, textures and lights.
  uint64_t Hash() const;
  // Checks indices, finite vertices, material/texture references; false with
  // a reason naming the mesh.
  bool IsValid(std::string* why) const;
};

}  // namespace simslam
