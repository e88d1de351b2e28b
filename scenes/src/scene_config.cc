// The `scene:` config section: procedural or mesh-file scenes plus lights,
// every value checked and reported at its file:line (see scene_config.h).
#include "simslam/scenes/scene_config.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/scenes/mesh_loader.h"
#include "simslam/scenes/procedural.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

constexpr double kDegToRad = std::numbers::pi / 180.0;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Typed reads with range checks; each failure points at the offending key.
double ReadNumber(const ConfigNode& parent, const std::string& key, double fallback) {
  if (!parent.Has(key)) return fallback;
  const double value = parent[key].As<double>();
  if (!std::isfinite(value)) parent[key].Fail("must be finite");
  return value;
}

Eigen::Vector3d ReadVector3(const ConfigNode& parent, const std::string& key,
                            const Eigen::Vector3d& fallback) {
  if (!parent.Has(key)) return fallback;
  const Eigen::Vector3d v = parent[key].As<Eigen::Vector3d>();
  if (!v.allFinite()) parent[key].Fail("must be finite");
  return v;
}

// Positions in the world: finite and within kMaxWorldCoordinate of the origin.
Eigen::Vector3d ReadWorldPoint(const ConfigNode& parent, const std::string& key,
                               const Eigen::Vector3d& fallback) {
  const Eigen::Vector3d v = ReadVector3(parent, key, fallback);
  if (v.cwiseAbs().maxCoeff() > kMaxWorldCoordinate)
    parent[key].Fail("coordinates must be in [-1e+05, 1e+05] m");
  return v;
}

// Upper bounds the options' IsValid does not have (docs/configs.md): a
// procedural floor plan past 1e4 m^2 overflowed its grids (2^31 m^2 aborted).
constexpr NumberRange kTotalAreaM2{0.0, 10000.0, true};
constexpr NumberRange kIntensity{0.0, 1e6};
constexpr NumberRange kUnitScale{0.0, 1e3};
constexpr NumberRange kScale{0.0, 1e4, true};
constexpr double kMaxAreaLightSideM = 100.0;

// Ranges and cross-field rules live in the options' IsValid, whose message
// reads "key: problem". It is pinned to the first key it names that the
// config sets, so a rule broken against a default (door_height set,
// wall_height_min not) still points at the line that broke it.
template <typename Options>
void CheckOptions(const ConfigNode& node, const Options& options, std::initializer_list<const char*> keys) {
  std::string why;
  if (options.IsValid(&why)) return;
  size_t best_pos = std::string::npos;
  std::string best_key;
  for (const std::string key : keys) {
    const size_t pos = why.find(key);
    if (!node.Has(key) || pos == std::string::npos) continue;
    if (pos < best_pos || (pos == best_pos && key.size() > best_key.size())) {
      best_pos = pos;
      best_key = key;
    }
  }
  if (best_key.empty()) node.Fail(why);
  const std::string prefix = best_key + ": ";
  node[best_key].Fail(why.compare(0, prefix.size(), prefix) == 0 ? why.substr(prefix.size()) : why);
}

// Half-extent vectors of a w x h rectangle facing `normal`: u along the
// horizontal projection of world x (or y for a vertical-x normal).
void SetAreaExtent(const Eigen::Vector3f& normal, double width, double height, Light* light) {
  Eigen::Vector3f axis = std::abs(normal.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
  const Eigen::Vector3f u = (axis - normal * normal.dot(axis)).normalized();
  const Eigen::Vector3f v = normal.cross(u).normalized();
  light->area_u = u * static_cast<float>(0.5 * width);
  light->area_v = v * static_cast<float>(0.5 * height);
}

Light ParseLight(const ConfigNode& node) {
  node.ExpectKeys(
      {"type", "position", "direction", "color", "intensity", "inner_angle_deg", "outer_angle_deg", "size"});
  if (!node.IsMap()) node.Fail("expected a map with a light 'type'");
  const std::string type = node.Require<std::string>("type");
  Light light;
  if (type == "point") {
    light.type = Light::Type::kPoint;
  } else if (type == "spot") {
    light.type = Light::Type::kSpot;
  } else if (type == "area") {
    light.type = Light::Type::kArea;
  } else if (type == "sun") {
    light.type = Light::Type::kSun;
  } else {
    node["type"].Fail("unknown light type '" + type + "' (expected point, spot, area or sun)");
  }
  const auto only_for = [&](const std::string& key, bool allowed, const std::string& kinds) {
    if (node.Has(key) && !allowed) {
      node[key].Fail("only " + kinds + " lights have a " + key + ", not " + type);
    }
  };
  only_for("position", light.type != Light::Type::kSun, "point, spot and area");
  only_for("direction", light.type != Light::Type::kPoint, "spot, area and sun");
  only_for("inner_angle_deg", light.type == Light::Type::kSpot, "spot");
  only_for("outer_angle_deg", light.type == Light::Type::kSpot, "spot");
  only_for("size", light.type == Light::Type::kArea, "area");

  light.position = ReadWorldPoint(node, "position", light.position.cast<double>()).cast<float>();
  const Eigen::Vector3d direction = ReadVector3(node, "direction", light.direction.cast<double>());
  if (direction.norm() < 1e-9) node["direction"].Fail("must not be the zero vector");
  light.direction = direction.normalized().cast<float>();
  const Eigen::Vector3d color = ReadVector3(node, "color", light.color.cast<double>());
  if ((color.array() < 0.0).any() || (color.array() > 1e3).any())
    node["color"].Fail("components must be in [0, 1000]");
  light.color = color.cast<float>();
  light.intensity = static_cast<float>(GetNumberInRange(node, "intensity", light.intensity, kIntensity));

  if (light.type == Light::Type::kSpot) {
    // Either angle alone moves the other's default out of its way.
    const double default_inner = light.spot_inner_rad / kDegToRad;
    double inner = ReadNumber(node, "inner_angle_deg", default_inner);
    const double outer =
        ReadNumber(node, "outer_angle_deg", std::max<double>(light.spot_outer_rad / kDegToRad, inner));
    if (outer <= 0.0 || outer > 90.0) node["outer_angle_deg"].Fail("must be in (0, 90]");
    if (!node.Has("inner_angle_deg")) inner = std::min(default_inner, outer);
    if (inner < 0.0 || inner > outer) node["inner_angle_deg"].Fail("must be in [0, outer_angle_deg]");
    light.spot_inner_rad = static_cast<float>(inner * kDegToRad);
    light.spot_outer_rad = static_cast<float>(outer * kDegToRad);
  }
  if (light.type == Light::Type::kArea) {
    Eigen::Vector2d size(1.0, 1.0);
    if (node.Has("size")) {
      size = node["size"].As<Eigen::Vector2d>();
      if (!size.allFinite() || (size.array() <= 0.0).any() || (size.array() > kMaxAreaLightSideM).any())
        node["size"].Fail("width and height must be in (0, 100] m");
    }
    SetAreaExtent(light.direction, size.x(), size.y(), &light);
  }
  return light;
}

// `lights:` and `ambient:`, parsed before the (slow) scene is built so that
// a typo fails at once; applied to the built scene afterwards.
struct LightingOverrides {
  std::optional<std::vector<Light>> lights;  // set: replaces the scene's lights
  std::optional<float> ambient;

  explicit LightingOverrides(const ConfigNode& node) {
    if (node.Has("lights")) {
      const ConfigNode list = node["lights"];
      if (!list.IsSequence()) list.Fail("expected a list of lights");
      lights.emplace();
      for (size_t i = 0; i < list.size(); ++i) lights->push_back(ParseLight(list[i]));
    }
    if (node.Has("ambient")) ambient = static_cast<float>(GetNumberInRange(node, "ambient", 0.0, {0.0, 1e3}));
  }
  void ApplyTo(Scene* scene) const {
    if (lights) scene->lights = *lights;
    if (ambient) scene->ambient = *ambient;
  }
};

Scene LoadProcedural(const ConfigNode& node) {
  node.ExpectKeys({"type", "layout", "num_rooms", "total_area", "furniture_density", "texture_set",
                   "wall_height_min", "wall_height_max", "wall_thickness", "door_width", "door_height",
                   "windows", "texture_resolution", "seed", "lights", "ambient"});
  // Types here; ranges and cross-field rules in ProceduralOptions::IsValid.
  ProceduralOptions o;
  o.layout = node.Get<std::string>("layout", o.layout);
  o.num_rooms = node.Get<int>("num_rooms", o.num_rooms);
  o.total_area = GetNumberInRange(node, "total_area", o.total_area, kTotalAreaM2, "m^2");
  o.furniture_density = ReadNumber(node, "furniture_density", o.furniture_density);
  o.texture_set = node.Get<std::string>("texture_set", o.texture_set);
  o.wall_height_min = ReadNumber(node, "wall_height_min", o.wall_height_min);
  // A raised minimum alone lifts the default maximum with it.
  o.wall_height_max = ReadNumber(node, "wall_height_max", std::max(o.wall_height_max, o.wall_height_min));
  o.wall_thickness = ReadNumber(node, "wall_thickness", o.wall_thickness);
  o.door_width = ReadNumber(node, "door_width", o.door_width);
  o.door_height = ReadNumber(node, "door_height", o.door_height);
  o.windows = node.Get<bool>("windows", o.windows);
  o.texture_resolution = node.Get<int>("texture_resolution", o.texture_resolution);
  o.seed = node.Get<uint64_t>("seed", o.seed);
  CheckOptions(node, o,
               {"layout", "num_rooms", "total_area", "furniture_density", "texture_set", "wall_height_min",
                "wall_height_max", "wall_thickness", "door_width", "door_height", "windows",
                "texture_resolution", "seed"});
  const LightingOverrides lighting(node);
  Scene scene = GenerateProceduralScene(o);
  lighting.ApplyTo(&scene);
  return scene;
}

Scene LoadFile(const ConfigNode& node) {
  node.ExpectKeys({"type", "file", "up_axis", "unit_scale", "scale", "offset", "lights", "ambient"});
  const std::string file = node.Require<std::string>("file");
  const std::string path = node.ResolvePath(file);
  std::error_code ec;
  if (!fs::exists(path, ec)) node["file"].Fail("no such file '" + path + "'");
  MeshLoadOptions o;
  o.up_axis = node.Get<std::string>("up_axis", o.up_axis);
  o.unit_scale = GetNumberInRange(node, "unit_scale", o.unit_scale, kUnitScale, "m per file unit");
  o.scale = GetNumberInRange(node, "scale", o.scale, kScale);
  o.offset = ReadWorldPoint(node, "offset", o.offset);
  const LightingOverrides lighting(node);
  // Lights given in the config replace the defaults, so do not add them.
  o.add_default_lights = !lighting.lights;
  CheckOptions(node, o, {"up_axis", "unit_scale", "scale", "offset"});
  Scene scene;
  try {
    scene = LoadMeshFile(path, o);
  } catch (const InputError& e) {
    node["file"].Fail(e.what());  // the mesh's own message, with where the config names it
  }
  lighting.ApplyTo(&scene);
  return scene;
}

}  // namespace

Scene LoadScene(const ConfigNode& scene_node) {
  if (!scene_node.IsMap()) scene_node.Fail("expected a map with a scene 'type'");
  const std::string type = scene_node.Require<std::string>("type");
  Scene scene;
  if (type == "procedural") {
    scene = LoadProcedural(scene_node);
  } else if (type == "file") {
    scene = LoadFile(scene_node);
  } else {
    scene_node["type"].Fail("unknown scene type '" + type + "' (expected procedural or file)");
  }
  scene.name = fs::path(scene_node.file()).stem().string();
  return scene;
}

Scene LoadSceneFromPath(const std::string& path) {
  const std::string ext = Lower(fs::path(path).extension().string());
  if (ext != ".yaml" && ext != ".yml") return LoadMeshFile(path);
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectKeys({"scene"});
  if (!root.Has("scene")) root.Fail("missing required key 'scene'");
  return LoadScene(root["scene"]);
}

Scene DefaultScene() {
  // ProceduralOptions' defaults are the small apartment of
  // configs/scenes/small_apartment.yaml (a test keeps the two equal).
  Scene scene = GenerateProceduralScene(ProceduralOptions{});
  scene.name = "small_apartment";
  return scene;
}

}  // namespace simslam
