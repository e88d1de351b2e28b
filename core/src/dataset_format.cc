// calibration.yaml, manifest.json and pair.json: the one writer and reader
// (see dataset_format.h).
#include "simslam/core/dataset_format.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <type_traits>

#include "simslam/core/config.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/hash.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;
using Json = nlohmann::json;

const char* const kHeader =
    "simslam calibration: intrinsics (OpenCV pinhole, pixel centres at integer coordinates),\n"
    "depth encoding and the sensor models applied.";

void EmitNumber(YAML::Emitter& out, const char* key, double value, const char* comment = nullptr) {
  out << YAML::Key << key << YAML::Value << FormatShortest(value);
  if (comment) out << YAML::Comment(comment);
}

void EmitSection(YAML::Emitter& out, const char* key, const std::vector<CalibrationEntry>& entries) {
  if (entries.empty()) return;
  out << YAML::Key << key << YAML::Value << YAML::BeginMap;
  for (const CalibrationEntry& entry : entries) {
    out << YAML::Key << entry.key << YAML::Value;
    if (entry.list) {
      out << YAML::Flow << YAML::BeginSeq;
      for (const std::string& value : entry.values) out << value;
      out << YAML::EndSeq;
    } else {
      SIMSLAM_CHECK(entry.values.size() == 1);
      out << entry.values[0];
    }
    if (!entry.comment.empty()) out << YAML::Comment(entry.comment);
  }
  out << YAML::EndMap;
}

std::vector<CalibrationEntry> ReadSection(const ConfigNode& root, const char* key) {
  std::vector<CalibrationEntry> entries;
  if (!root.Has(key)) return entries;
  const ConfigNode section = root[key];
  section.ExpectMap();
  for (const std::string& name : section.Keys()) {
    const ConfigNode value = section[name];
    CalibrationEntry entry;
    entry.key = name;
    if (value.IsSequence()) {
      entry.list = true;
      for (size_t i = 0; i < value.size(); ++i) entry.values.push_back(value[i].As<std::string>());
    } else {
      entry.values = {value.As<std::string>()};
    }
    entries.push_back(std::move(entry));
  }
  return entries;
}

const Json& Field(const Json& json, const char* key) {
  static const Json kNull;
  return json.is_object() && json.contains(key) ? json[key] : kNull;
}

template <typename T>
std::optional<T> Number(const Json& json, const char* key) {
  const Json& value = Field(json, key);
  if (!value.is_number()) return std::nullopt;
  return value.get<T>();
}

std::string Text(const Json& json, const char* key) {
  const Json& value = Field(json, key);
  return value.is_string() ? value.get<std::string>() : std::string();
}

Json ReadJson(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": missing");
  Json json = Json::parse(ReadFileBytes(path), nullptr, /*allow_exceptions=*/false);
  if (!json.is_object()) throw InputError(path + ": not a JSON object (damaged file?)");
  return json;
}

void CheckManifestFiles(const std::string& dir, const std::string& prefix, bool hashes,
                        std::vector<std::string>* problems) {
  const fs::path root(dir);
  const std::string manifest_path = (root / "manifest.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(manifest_path, ec)) {
    const bool in_progress = fs::exists(root / ".simslam" / "state.json", ec);
    problems->push_back(prefix + "manifest.json: missing (" +
                        (in_progress ? "generate has not finished: rerun it with --resume"
                                     : "not a complete simslam dataset") +
                        ")");
    return;
  }
  DatasetManifest manifest;
  try {
    manifest = ReadDatasetManifest(dir);
  } catch (const InputError& e) {
    problems->push_back(prefix + "manifest.json: " + e.what());
    return;
  }
  for (const ManifestFile& file : manifest.files) {
    const fs::path path = root / file.path;
    const std::string name = prefix + file.path;
    if (!fs::is_regular_file(path, ec)) {
      problems->push_back(name + ": missing");
      continue;
    }
    const uintmax_t bytes = fs::file_size(path, ec);
    if (ec || bytes != file.bytes) {
      problems->push_back(name + ": " + std::to_string(bytes) + " bytes, the manifest says " +
                          std::to_string(file.bytes));
      continue;
    }
    if (!hashes) continue;
    const std::string content = ReadFileBytes(path.string());
    const std::string digest = HexDigest(Fnv1a64(content.data(), content.size()));
    if (digest != file.fnv1a64) {
      problems->push_back(name + ": content differs from the manifest (fnv1a64 " + digest + ", listed " +
                          file.fnv1a64 + ")");
    }
  }
  if (manifest.kind == "pair") {
    for (const char* sequence : {"first", "second"}) {
      CheckManifestFiles((root / sequence).string(), prefix + sequence + "/", hashes, problems);
    }
  }
}

}  // namespace

std::string FormatShortest(double value) {
  char buffer[400];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::fixed);
  SIMSLAM_CHECK(ec == std::errc());
  return std::string(buffer, end);
}

std::string CalibrationYaml(const SequenceCalibration& calibration) {
  const CameraModel& c = calibration.camera;
  YAML::Emitter out;
  out << YAML::Comment(kHeader) << YAML::Newline << YAML::BeginMap;
  out << YAML::Key << "width" << YAML::Value << c.width;
  out << YAML::Key << "height" << YAML::Value << c.height;
  EmitNumber(out, "fx", c.fx);
  EmitNumber(out, "fy", c.fy);
  EmitNumber(out, "cx", c.cx);
  EmitNumber(out, "cy", c.cy);
  out << YAML::Key << "distortion" << YAML::Value << DistortionModelName(c.distortion);
  out << YAML::Key << "coeffs" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double k : c.coeffs) out << FormatShortest(k);
  out << YAML::EndSeq;
  EmitNumber(out, "depth_scale", calibration.depth_scale,
             "depth/<t>.png = depth_z [m] * depth_scale, 0 = no measurement");
  out << YAML::Key << "depth_kind" << YAML::Value << "depth_z"
      << YAML::Comment("distance along the optical axis (ground truth, noise-free)");
  if (calibration.has_range) {
    out << YAML::Key << "range_kind" << YAML::Value << "euclidean"
        << YAML::Comment("range/<t>.exr: float32 metres from the camera centre");
  }
  if (calibration.has_depth_sensor) {
    out << YAML::Key << "depth_sensor_kind" << YAML::Value << "depth_z"
        << YAML::Comment("depth_sensor/<t>.png: the depth sensor model's output, same scale");
  }
  if (calibration.camera_height_m) {
    EmitNumber(out, "camera_height", *calibration.camera_height_m,
               "m, nominal camera height above the floor (configured, not measured)");
  }
  if (calibration.floor_z_m) EmitNumber(out, "floor_z", *calibration.floor_z_m);
  if (calibration.max_range_m) {
    EmitNumber(out, "max_range", *calibration.max_range_m,
               "m, the depth sensor model's max_depth (depth_z beyond it reads 0)");
  }
  EmitSection(out, "depth_sensor", calibration.depth_sensor);
  EmitSection(out, "rgb_sensor", calibration.rgb_sensor);
  out << YAML::EndMap;
  SIMSLAM_CHECK(out.good());
  return std::string(out.c_str()) + "\n";
}

SequenceCalibration ReadSequenceCalibration(const std::string& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectMap();
  SequenceCalibration calibration;
  CameraModel& camera = calibration.camera;
  camera.width = root.Require<int>("width");
  camera.height = root.Require<int>("height");
  camera.fx = root.Require<double>("fx");
  camera.fy = root.Require<double>("fy");
  camera.cx = root.Require<double>("cx");
  camera.cy = root.Require<double>("cy");
  if (root.Has("distortion")) {
    const std::string name = root["distortion"].As<std::string>();
    const std::optional<DistortionModel> model = ParseDistortionModel(name);
    if (!model) root["distortion"].Fail("unknown model '" + name + "' (none, radtan or equidistant)");
    camera.distortion = *model;
  }
  if (root.Has("coeffs")) camera.coeffs = root["coeffs"].As<std::vector<double>>();
  std::string why;
  if (!camera.IsValid(&why)) root.Fail(why);
  calibration.depth_scale = root.Get<double>("depth_scale", calibration.depth_scale);
  if (!(calibration.depth_scale > 0.0) || !std::isfinite(calibration.depth_scale))
    root["depth_scale"].Fail("must be > 0");
  auto positive = [&](const char* key) -> std::optional<double> {
    if (!root.Has(key)) return std::nullopt;
    const double value = root[key].As<double>();
    if (!(value > 0.0) || !std::isfinite(value)) root[key].Fail("must be > 0");
    return value;
  };
  calibration.max_range_m = positive("max_range");
  calibration.camera_height_m = positive("camera_height");
  if (root.Has("floor_z")) {
    calibration.floor_z_m = root["floor_z"].As<double>();
    if (!std::isfinite(*calibration.floor_z_m)) root["floor_z"].Fail("must be finite");
  }
  calibration.has_range = root.Has("range_kind");
  calibration.has_depth_sensor = root.Has("depth_sensor_kind");
  calibration.depth_sensor = ReadSection(root, "depth_sensor");
  calibration.rgb_sensor = ReadSection(root, "rgb_sensor");
  return calibration;
}

DatasetManifest ReadDatasetManifest(const std::string& dir) {
  const std::string path = (fs::path(dir) / "manifest.json").string();
  const Json json = ReadJson(path);
  if (Text(json, "format") != "simslam-dataset") {
    throw InputError(path + ": format: not 'simslam-dataset' (not a simslam manifest)");
  }
  DatasetManifest manifest;
  manifest.kind = Text(json, "kind");
  if (manifest.kind != "sequence" && manifest.kind != "pair") {
    throw InputError(path + ": kind: '" + manifest.kind + "' is neither 'sequence' nor 'pair'");
  }
  manifest.version = Text(json, "version");
  manifest.source = json.contains("source") ? Text(json, "source") : "simslam generate";
  const Json& config = Field(json, "config");
  manifest.config_file = Text(config, "file");
  manifest.config_text = Text(config, "text");
  manifest.config_seed = Number<uint64_t>(config, "seed");
  manifest.config_scene_seed = Number<uint64_t>(config, "scene_seed");
  manifest.config_trajectory_seed = Number<uint64_t>(config, "trajectory_seed");
  manifest.config_max_frames = Number<int64_t>(config, "max_frames");
  manifest.seed = Number<uint64_t>(json, "seed");
  if (!manifest.seed) manifest.seed = manifest.config_seed;
  const Json& scene = Field(json, "scene");
  manifest.scene_name = Text(scene, "name");
  manifest.scene_seed = Number<uint64_t>(scene, "seed");
  manifest.scene_hash = Text(scene, "hash");
  manifest.scene_triangles = Number<int64_t>(scene, "triangles");
  const Json& trajectory = Field(json, "trajectory");
  manifest.frames = Number<int64_t>(trajectory, "frames");
  manifest.length_m = Number<double>(trajectory, "length_m");
  manifest.duration_s = Number<double>(trajectory, "duration_s");
  manifest.camera_height_m = Number<double>(trajectory, "camera_height_m");
  const Json& counts = Field(json, "counts");
  if (!manifest.frames) manifest.frames = Number<int64_t>(counts, "frames");
  manifest.gt_cloud_points = Number<int64_t>(counts, "gt_cloud_points");
  manifest.gt_surface_points = Number<int64_t>(counts, "gt_surface_points");
  manifest.grid_occupied_cells = Number<int64_t>(counts, "grid_occupied_cells");
  manifest.grid_free_cells = Number<int64_t>(counts, "grid_free_cells");
  const Json& files = Field(json, "files");
  if (!files.is_object()) throw InputError(path + ": files: missing (the manifest lists no files)");
  for (const auto& [name, record] : files.items()) {
    const std::optional<uint64_t> bytes = Number<uint64_t>(record, "bytes");
    const std::string digest = Text(record, "fnv1a64");
    if (!bytes || digest.empty()) throw InputError(path + ": files: " + name + ": needs bytes and fnv1a64");
    manifest.files.push_back({name, *bytes, digest});
  }
  return manifest;  // nlohmann's objects iterate sorted by key
}

void WriteDatasetManifest(const std::string& dir, const DatasetManifest& manifest) {
  SIMSLAM_CHECK(manifest.kind == "sequence" || manifest.kind == "pair" || manifest.kind == "sets");
  // Keys in a fixed, readable order (format first, files last), not sorted.
  using OrderedJson = nlohmann::ordered_json;
  OrderedJson json;
  const auto put = [](OrderedJson& object, const char* key, const auto& value) {
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, std::string>) {
      if (!value.empty()) object[key] = value;
    } else {
      if (value) object[key] = *value;
    }
  };
  json["format"] = "simslam-dataset";
  json["kind"] = manifest.kind;
  json["version"] = manifest.version;
  if (manifest.source != "simslam generate") put(json, "source", manifest.source);
  OrderedJson& config = json["config"];
  config["file"] = manifest.config_file;
  config["text"] = manifest.config_text;
  put(config, "seed", manifest.config_seed);
  put(config, "scene_seed", manifest.config_scene_seed);
  put(config, "trajectory_seed", manifest.config_trajectory_seed);
  put(config, "max_frames", manifest.config_max_frames);
  put(json, "seed", manifest.seed);
  put(json, "sets", manifest.sets);
  if (manifest.kind == "sequence") {
    OrderedJson& scene = json["scene"];
    scene["name"] = manifest.scene_name;
    put(scene, "seed", manifest.scene_seed);
    put(scene, "hash", manifest.scene_hash);
    put(scene, "triangles", manifest.scene_triangles);
    OrderedJson& trajectory = json["trajectory"];
    put(trajectory, "frames", manifest.frames);
    put(trajectory, "length_m", manifest.length_m);
    put(trajectory, "duration_s", manifest.duration_s);
    put(trajectory, "camera_height_m", manifest.camera_height_m);
    OrderedJson& counts = json["counts"];
    put(counts, "frames", manifest.frames);
    put(counts, "gt_cloud_points", manifest.gt_cloud_points);
    put(counts, "gt_surface_points", manifest.gt_surface_points);
    put(counts, "grid_occupied_cells", manifest.grid_occupied_cells);
    put(counts, "grid_free_cells", manifest.grid_free_cells);
  }
  OrderedJson& files = json["files"] = OrderedJson::object();
  for (const ManifestFile& file : manifest.files)
    files[file.path] = {{"bytes", file.bytes}, {"fnv1a64", file.fnv1a64}};
  WriteFileAtomic((fs::path(dir) / "manifest.json").string(), json.dump(1) + "\n");
}

PairInfo ReadPairInfo(const std::string& dir) {
  const std::string path = (fs::path(dir) / "pair.json").string();
  const Json json = ReadJson(path);
  PairInfo pair;
  auto need = [&](const Json& object, const char* key, const std::string& where) {
    const std::optional<double> value = Number<double>(object, key);
    if (!value) throw InputError(path + ": " + where + key + ": missing or not a number");
    return *value;
  };
  pair.iou = need(json, "iou", "");
  pair.iou_estimate = Number<double>(json, "iou_estimate").value_or(0.0);
  pair.iou_min = Number<double>(json, "iou_min").value_or(0.0);
  pair.iou_max = Number<double>(json, "iou_max").value_or(1.0);
  pair.iou_in_range = Field(json, "iou_in_range").is_boolean() && json["iou_in_range"].get<bool>();
  pair.iou_resolution_m = Number<double>(json, "iou_resolution_m").value_or(0.0);
  pair.attempt = Number<int>(json, "attempt").value_or(0);
  for (const char* name : {"first", "second"}) {
    const Json& sequence = Field(json, name);
    PairSequenceInfo& info = std::string(name) == "first" ? pair.first : pair.second;
    const std::string where = std::string(name) + ".";
    info.frames = static_cast<int64_t>(need(sequence, "frames", where));
    info.length_m = need(sequence, "length_m", where);
    info.gt_cloud_points = Number<int64_t>(sequence, "gt_cloud_points").value_or(0);
    info.observed_cells = Number<int64_t>(sequence, "observed_cells").value_or(0);
  }
  pair.merged_gt_cloud_points = Number<int64_t>(Field(json, "merged"), "gt_cloud_points").value_or(0);
  return pair;
}

bool IsPairFolder(const std::string& dir) {
  std::error_code ec;
  const fs::path root(dir);
  return fs::is_regular_file(root / "pair.json", ec) ||
         (fs::is_directory(root / "first", ec) && fs::is_directory(root / "second", ec));
}

std::vector<std::string> CheckDataset(const std::string& dir, bool hashes) {
  std::vector<std::string> problems;
  CheckManifestFiles(dir, "", hashes, &problems);
  return problems;
}

}  // namespace simslam
