// Habitat metadata, pre-assimp format checks and case-insensitive lookup
// (see mesh_files.h).
#include "mesh_files.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/ply.h"

namespace simslam::mesh_files {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr const char* kStageSuffix = ".stage_config.json";
constexpr const char* kDatasetSuffix = ".scene_dataset_config.json";
// Folders above the mesh searched for a dataset config: MP3D keeps
// scene/scene.glb under the config, HM3D split/scene/scene.glb two below.
constexpr int kDatasetLevelsUp = 3;
// Habitat's own defaults for a stage without up/front (y-up, -z front: glTF).
const Eigen::Vector3d kHabitatUp(0, 1, 0);
const Eigen::Vector3d kHabitatFront(0, 0, -1);
// |cos| between up and front above this is not a frame (Habitat wants them orthogonal).
constexpr double kMaxUpFrontCos = 1e-3;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Json ParseJson(const std::string& path) {
  const Json json = Json::parse(ReadFileBytes(path), nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) throw InputError(path + ": not valid JSON");
  if (!json.is_object()) throw InputError(path + ": expected a JSON object");
  return json;
}

// Sorted regular files in `dir` whose names end with `suffix`.
std::vector<fs::path> FilesEndingWith(const fs::path& dir, const std::string& suffix) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir.empty() ? fs::path(".") : dir, ec)) {
    if (entry.is_regular_file(ec) && EndsWith(entry.path().filename().string(), suffix))
      out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

Eigen::Vector3d ReadVector(const Json& json, const char* key, const std::string& source) {
  const Json& v = json[key];
  if (!v.is_array() || v.size() != 3 ||
      !std::all_of(v.begin(), v.end(), [](const Json& x) { return x.is_number(); })) {
    throw InputError(source + ": " + key + ": expected 3 numbers, e.g. [0, 0, 1]");
  }
  const Eigen::Vector3d out(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  if (!out.allFinite() || out.norm() == 0.0)
    throw InputError(source + ": " + key + ": must be a non-zero vector");
  return out;
}

std::string VectorText(const Eigen::Vector3d& v) {
  const auto number = [](double x) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%g", x);
    return std::string(buffer);
  };
  return "[" + number(v.x()) + "," + number(v.y()) + "," + number(v.z()) + "]";
}

struct Attributes {
  std::optional<Eigen::Vector3d> up, front;
  double units_to_meters = 0.0;
  std::vector<std::string> sources;
};

void Apply(const Json& json, const std::string& source, Attributes* out) {
  bool used = false;
  if (json.contains("up")) out->up = ReadVector(json, "up", source), used = true;
  if (json.contains("front")) out->front = ReadVector(json, "front", source), used = true;
  if (json.contains("units_to_meters")) {
    const Json& u = json["units_to_meters"];
    if (!u.is_number() || !(u.get<double>() > 0.0) || !std::isfinite(u.get<double>()))
      throw InputError(source + ": units_to_meters: must be a number > 0");
    out->units_to_meters = u.get<double>();
    used = true;
  }
  if (used) out->sources.push_back(source);
}

}  // namespace

HabitatAxes ReadHabitatAxes(const std::string& mesh_path) {
  const fs::path mesh(mesh_path);
  const fs::path dir = mesh.parent_path();
  Attributes attributes;
  // Dataset defaults first (the nearest config), the stage's own values on top.
  fs::path folder = dir;
  for (int level = 0; level <= kDatasetLevelsUp; ++level) {
    const std::vector<fs::path> configs = FilesEndingWith(folder, kDatasetSuffix);
    if (!configs.empty()) {
      const Json json = ParseJson(configs.front().string());
      if (json.contains("stages") && json["stages"].is_object() &&
          json["stages"].contains("default_attributes") && json["stages"]["default_attributes"].is_object()) {
        Apply(json["stages"]["default_attributes"], configs.front().string() + ": stages.default_attributes",
              &attributes);
      }
      break;
    }
    if (folder.empty() || folder == folder.parent_path()) break;
    folder = folder.parent_path();
  }
  fs::path stage = dir / (mesh.stem().string() + kStageSuffix);
  std::error_code ec;
  if (!fs::is_regular_file(stage, ec)) {
    stage.clear();
    for (const fs::path& candidate : FilesEndingWith(dir, kStageSuffix)) {
      const Json json = ParseJson(candidate.string());
      if (json.contains("render_asset") && json["render_asset"].is_string() &&
          fs::path(json["render_asset"].get<std::string>()).filename() == mesh.filename()) {
        stage = candidate;
        break;
      }
    }
  }
  if (!stage.empty()) Apply(ParseJson(stage.string()), stage.string(), &attributes);

  HabitatAxes out;
  out.units_to_meters = attributes.units_to_meters;
  for (const std::string& s : attributes.sources) out.source += (out.source.empty() ? "" : " + ") + s;
  if (!attributes.up && !attributes.front) return out;
  const std::string& source = attributes.sources.back();
  const Eigen::Vector3d up = attributes.up.value_or(kHabitatUp).normalized();
  Eigen::Vector3d front = attributes.front.value_or(kHabitatFront).normalized();
  if (!attributes.front && std::abs(up.dot(front)) > kMaxUpFrontCos) {
    // Only up given and it is Habitat's default front: any level direction will do.
    front = std::abs(up.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
    front = (front - front.dot(up) * up).normalized();
  }
  if (std::abs(up.dot(front)) > kMaxUpFrontCos) {
    throw InputError(source + ": up " + VectorText(up) + " and front " + VectorText(front) +
                     " must be orthogonal");
  }
  // Rows: the file directions that become world x, y (front) and z (up).
  out.R_world_file.row(0) = front.cross(up).transpose();
  out.R_world_file.row(1) = front.transpose();
  out.R_world_file.row(2) = up.transpose();
  out.has_axes = true;
  out.up_text = VectorText(attributes.up.value_or(kHabitatUp));
  return out;
}

void PrecheckMeshFile(const std::string& path, const std::string& lower_ext) {
  if (lower_ext == ".ply") {
    CheckPlyStructure(path);
    return;
  }
  if (lower_ext != ".obj") return;
  // assimp's MTL reader dereferences the current material on every
  // statement, and there is none before the first newmtl.
  std::ifstream obj(path, std::ios::binary);
  std::string line;
  const fs::path dir = fs::path(path).parent_path();
  while (std::getline(obj, line)) {
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line.compare(start, 6, "mtllib") != 0) continue;
    std::string name = line.substr(std::min(line.size(), start + 6));
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    name.erase(0, name.find_first_not_of(" \t"));
    if (name.empty()) continue;
    const std::string mtl = FindFileIgnoringCase(dir, name);
    if (mtl.empty()) continue;  // assimp warns and uses a default material
    std::ifstream in(mtl, std::ios::binary);
    std::string statement;
    for (int line_number = 1; std::getline(in, statement); ++line_number) {
      const size_t first = statement.find_first_not_of(" \t\r");
      if (first == std::string::npos || statement[first] == '#') continue;
      if (statement.compare(first, 6, "newmtl") == 0) break;
      const std::string keyword = statement.substr(first, statement.find_first_of(" \t\r", first) - first);
      throw InputError(mtl + ":" + std::to_string(line_number) + ": '" + keyword +
                       "' before any newmtl (every material statement needs a material; add 'newmtl NAME' "
                       "above it)");
    }
  }
}

std::string FindFileIgnoringCase(const fs::path& dir, const fs::path& relative) {
  fs::path current = dir.empty() ? fs::path(".") : dir;
  std::error_code ec;
  for (const fs::path& part : relative) {
    if (part.empty() || part == ".") continue;
    if (part == "..") {
      current /= part;
      continue;
    }
    fs::path next = current / part;
    if (!fs::exists(next, ec)) {
      const std::string wanted = Lower(part.string());
      next.clear();
      for (const auto& entry : fs::directory_iterator(current, ec)) {
        if (Lower(entry.path().filename().string()) == wanted) {
          next = entry.path();
          break;
        }
      }
      if (next.empty()) return "";
    }
    current = next;
  }
  return fs::is_regular_file(current, ec) ? current.lexically_normal().string() : "";
}

}  // namespace simslam::mesh_files
