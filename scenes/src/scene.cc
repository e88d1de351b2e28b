// Scene statistics, fingerprint and consistency checks (see scene.h).
#include "simslam/scenes/scene.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "simslam/core/hash.h"

namespace simslam {
namespace {

// Triangles whose unit normal has at least this z component count as floor
// (faces tilted less than ~45 deg from horizontal).
constexpr float kUpwardNormalZ = 0.7f;

uint64_t HashBytes(const void* data, size_t size, uint64_t hash) { return Fnv1a64(data, size, hash); }

template <typename T>
uint64_t HashValue(const T& value, uint64_t hash) {
  return Fnv1a64(&value, sizeof value, hash);
}

uint64_t HashString(const std::string& s, uint64_t hash) {
  hash = HashValue(static_cast<uint64_t>(s.size()), hash);
  return HashBytes(s.data(), s.size(), hash);
}

// Sizes go in first so that moving elements between neighbouring arrays
// changes the hash.
template <typename T>
uint64_t HashArray(const std::vector<T>& values, uint64_t hash) {
  hash = HashValue(static_cast<uint64_t>(values.size()), hash);
  return HashVector(values, hash);
}

uint64_t HashVec3(const Eigen::Vector3f& v, uint64_t hash) {
  return HashBytes(v.data(), 3 * sizeof(float), hash);
}
uint64_t HashVec2(const Eigen::Vector2f& v, uint64_t hash) {
  return HashBytes(v.data(), 2 * sizeof(float), hash);
}

bool AllFinite(const std::vector<Eigen::Vector3f>& values, size_t* bad) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!values[i].allFinite()) {
      *bad = i;
      return false;
    }
  }
  return true;
}

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

}  // namespace

const char* SemanticClassName(SemanticClass c) {
  switch (c) {
    case SemanticClass::kUnknown:
      return "unknown";
    case SemanticClass::kFloor:
      return "floor";
    case SemanticClass::kWall:
      return "wall";
    case SemanticClass::kCeiling:
      return "ceiling";
    case SemanticClass::kDoorFrame:
      return "door_frame";
    case SemanticClass::kWindow:
      return "window";
    case SemanticClass::kTable:
      return "table";
    case SemanticClass::kChair:
      return "chair";
    case SemanticClass::kBed:
      return "bed";
    case SemanticClass::kSofa:
      return "sofa";
    case SemanticClass::kShelf:
      return "shelf";
    case SemanticClass::kCabinet:
      return "cabinet";
    case SemanticClass::kBox:
      return "box";
    case SemanticClass::kPicture:
      return "picture";
    case SemanticClass::kLamp:
      return "lamp";
    case SemanticClass::kObject:
      return "object";
  }
  return "unknown";
}

const char* LightTypeName(Light::Type type) {
  switch (type) {
    case Light::Type::kPoint:
      return "point";
    case Light::Type::kSpot:
      return "spot";
    case Light::Type::kArea:
      return "area";
    case Light::Type::kSun:
      return "sun";
  }
  return "unknown";
}

size_t Scene::TriangleCount() const {
  size_t n = 0;
  for (const Mesh& mesh : meshes) n += mesh.triangles.size();
  return n;
}

size_t Scene::VertexCount() const {
  size_t n = 0;
  for (const Mesh& mesh : meshes) n += mesh.positions.size();
  return n;
}

Box3 Scene::Bounds() const {
  Box3 box;
  for (const Mesh& mesh : meshes) {
    for (const Eigen::Vector3f& p : mesh.positions) box.Extend(p);
  }
  return box;
}

double Scene::FloorArea() const {
  double area = 0.0;
  if (!rooms.empty()) {
    for (const Room& room : rooms) {
      const Eigen::Vector2f size = (room.max - room.min).cwiseMax(0.f);
      area += static_cast<double>(size.x()) * size.y();
    }
    return area;
  }
  // Loaded meshes: the floor's footprint is its upward-facing area projected
  // onto the ground plane, so a floor modelled as a thin slab counts once.
  for (const Mesh& mesh : meshes) {
    if (mesh.semantic != SemanticClass::kFloor) continue;
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>();
      const Eigen::Vector3d b = mesh.positions[t[1]].cast<double>();
      const Eigen::Vector3d c = mesh.positions[t[2]].cast<double>();
      const Eigen::Vector3d n = (b - a).cross(c - a);  // |n| = twice the area
      const double length = n.norm();
      if (length > 0.0 && n.z() >= kUpwardNormalZ * length) area += 0.5 * n.z();
    }
  }
  return area;
}

uint64_t Scene::Hash() const {
  // The scene name is left out: it names the source (a file stem, a config),
  // and the same geometry from two sources must fingerprint the same.
  uint64_t h = kFnvOffset;
  h = HashValue(static_cast<uint64_t>(meshes.size()), h);
  for (const Mesh& mesh : meshes) {
    h = HashString(mesh.name, h);
    h = HashArray(mesh.positions, h);
    h = HashArray(mesh.normals, h);
    h = HashArray(mesh.uvs, h);
    h = HashArray(mesh.colors, h);
    h = HashArray(mesh.triangles, h);
    h = HashValue(mesh.material, h);
    h = HashValue(mesh.instance_id, h);
    h = HashValue(mesh.semantic, h);
  }
  h = HashValue(static_cast<uint64_t>(materials.size()), h);
  for (const Material& m : materials) {
    h = HashString(m.name, h);
    h = HashVec3(m.base_color, h);
    h = HashValue(m.texture, h);
    h = HashValue(m.roughness, h);
    h = HashValue(m.specular, h);
    h = HashVec3(m.emission, h);
  }
  // Texture names are file paths for loaded scenes; the pixels are what count.
  h = HashValue(static_cast<uint64_t>(textures.size()), h);
  for (const Texture& t : textures) {
    h = HashValue(t.image.width, h);
    h = HashValue(t.image.height, h);
    h = HashValue(t.image.channels, h);
    h = HashArray(t.image.data, h);
  }
  h = HashValue(static_cast<uint64_t>(lights.size()), h);
  for (const Light& l : lights) {
    h = HashValue(static_cast<int>(l.type), h);
    h = HashVec3(l.position, h);
    h = HashVec3(l.direction, h);
    h = HashVec3(l.color, h);
    h = HashValue(l.intensity, h);
    h = HashValue(l.spot_inner_rad, h);
    h = HashValue(l.spot_outer_rad, h);
    h = HashVec3(l.area_u, h);
    h = HashVec3(l.area_v, h);
  }
  h = HashValue(static_cast<uint64_t>(rooms.size()), h);
  for (const Room& r : rooms) {
    h = HashString(r.name, h);
    h = HashVec2(r.min, h);
    h = HashVec2(r.max, h);
    h = HashValue(r.wall_height, h);
  }
  h = HashValue(static_cast<uint64_t>(doors.size()), h);
  for (const Door& d : doors) {
    h = HashValue(d.room_a, h);
    h = HashValue(d.room_b, h);
    h = HashVec2(d.center, h);
    h = HashValue(static_cast<uint8_t>(d.along_x), h);
    h = HashValue(d.width, h);
    h = HashValue(d.height, h);
  }
  return HashValue(ambient, h);
}

bool Scene::IsValid(std::string* why) const {
  for (size_t t = 0; t < textures.size(); ++t) {
    const ImageRgb8& image = textures[t].image;
    if (image.width <= 0 || image.height <= 0 || image.channels != 3 ||
        image.data.size() != static_cast<size_t>(image.width) * image.height * 3) {
      return Fail(why, "texture " + std::to_string(t) + " ('" + textures[t].name +
                           "') is not a non-empty 3-channel image");
    }
  }
  for (size_t m = 0; m < materials.size(); ++m) {
    const Material& mat = materials[m];
    const std::string where = "material " + std::to_string(m) + " ('" + mat.name + "')";
    if (mat.texture < -1 || mat.texture >= static_cast<int>(textures.size())) {
      return Fail(why, where + " refers to missing texture " + std::to_string(mat.texture));
    }
    if (!mat.base_color.allFinite() || !mat.emission.allFinite() || !std::isfinite(mat.roughness) ||
        !std::isfinite(mat.specular)) {
      return Fail(why, where + " has a non-finite value");
    }
  }
  for (const Mesh& mesh : meshes) {
    const std::string where = "mesh '" + mesh.name + "'";
    const size_t n = mesh.positions.size();
    if (!mesh.normals.empty() && mesh.normals.size() != n)
      return Fail(why, where + ": normal count != vertex count");
    if (!mesh.uvs.empty() && mesh.uvs.size() != n) return Fail(why, where + ": uv count != vertex count");
    if (!mesh.colors.empty() && mesh.colors.size() != n)
      return Fail(why, where + ": colour count != vertex count");
    if (mesh.material < 0 || mesh.material >= static_cast<int>(materials.size())) {
      return Fail(why, where + " refers to missing material " + std::to_string(mesh.material));
    }
    size_t bad = 0;
    if (!AllFinite(mesh.positions, &bad))
      return Fail(why, where + ": vertex " + std::to_string(bad) + " is not finite");
    if (!AllFinite(mesh.normals, &bad))
      return Fail(why, where + ": normal " + std::to_string(bad) + " is not finite");
    for (size_t i = 0; i < mesh.uvs.size(); ++i) {
      if (!mesh.uvs[i].allFinite()) return Fail(why, where + ": uv " + std::to_string(i) + " is not finite");
    }
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      const Eigen::Vector3i& t = mesh.triangles[i];
      if ((t.array() < 0).any() || (t.array() >= static_cast<int>(n)).any()) {
        return Fail(why, where + ": triangle " + std::to_string(i) + " has a vertex index out of range");
      }
    }
  }
  for (size_t i = 0; i < lights.size(); ++i) {
    const Light& l = lights[i];
    const std::string where = std::string(LightTypeName(l.type)) + " light " + std::to_string(i);
    if (!l.position.allFinite() || !l.direction.allFinite() || !l.color.allFinite() ||
        !l.area_u.allFinite() || !l.area_v.allFinite() || !std::isfinite(l.intensity)) {
      return Fail(why, where + " has a non-finite value");
    }
    if (l.intensity < 0.f || (l.color.array() < 0.f).any()) return Fail(why, where + " has negative power");
  }
  if (!std::isfinite(ambient) || ambient < 0.f) return Fail(why, "ambient must be finite and >= 0");
  return true;
}

}  // namespace simslam
