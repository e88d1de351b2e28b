// Per-sequence files, markers and folder state (see dataset_io.h).
#include "dataset_io.h"

#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "simslam/core/dataset_format.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/hash.h"
#include "simslam/core/tum.h"

namespace simslam::sim_internal {
namespace fs = std::filesystem;
namespace {

// Everything generate may write into an output folder, for --force.
const char* const kLayoutNames[] = {"rgb",
                                    "depth",
                                    "depth_sensor",
                                    "range",
                                    "normals",
                                    "instance",
                                    "rgb.txt",
                                    "depth.txt",
                                    "depth_sensor.txt",
                                    "groundtruth.txt",
                                    "associations.txt",
                                    "associations_sensor.txt",
                                    "calibration.yaml",
                                    "scene.ply",
                                    "gt_cloud.ply",
                                    "gt_surface.ply",
                                    "gt_grid.pgm",
                                    "gt_grid.yaml",
                                    "manifest.json",
                                    kWorkDir,
                                    "first",
                                    "second",
                                    "gt_cloud_merged.ply",
                                    "gt_grid_merged.pgm",
                                    "gt_grid_merged.yaml",
                                    "pair.json"};

std::string MarkerPath(const std::string& seq_dir, int index) {
  char name[32];
  std::snprintf(name, sizeof name, "%06d.json", index);
  return (fs::path(seq_dir) / kWorkDir / "frames" / name).string();
}

std::string FileList(const std::vector<StampedPose>& poses, const std::string& title, const char* folder,
                     const char* extension) {
  std::string text = "# " + title + "\n# timestamp filename\n";
  for (const StampedPose& pose : poses) {
    const std::string stamp = StampName(pose.t_ns);
    text += stamp + " " + folder + "/" + stamp + extension + "\n";
  }
  return text;
}

std::string Associations(const std::vector<StampedPose>& poses, const char* depth_folder) {
  std::string text;
  for (const StampedPose& pose : poses) {
    const std::string stamp = StampName(pose.t_ns);
    text += stamp + " rgb/" + stamp + ".png " + stamp + " " + depth_folder + "/" + stamp + ".png\n";
  }
  return text;
}

FileRecord RecordOf(std::string_view bytes) { return {bytes.size(), Fnv1a64(bytes.data(), bytes.size())}; }

}  // namespace

// groundtruth.txt's stamp text (FormatStamp: 6 decimals, 9 when the
// nanoseconds need them), so rgb.txt, depth.txt, associations and the file
// names spell every stamp exactly as the ground truth does.
std::string StampName(int64_t t_ns) { return FormatStamp(t_ns); }

std::string FormatNumber(double value) { return FormatShortest(value); }

FrameLayout FrameLayout::From(const GenerateConfig& config) {
  FrameLayout layout;
  layout.range = config.output.range;
  layout.normals = config.output.normals;
  layout.instance = config.output.instance;
  layout.depth_sensor = config.sensor.depth_enabled();
  return layout;
}

std::vector<std::string> FrameLayout::Files(const std::string& stamp) const {
  std::vector<std::string> files = {"rgb/" + stamp + ".png", "depth/" + stamp + ".png"};
  if (depth_sensor) files.push_back("depth_sensor/" + stamp + ".png");
  if (range) files.push_back("range/" + stamp + ".exr");
  if (normals) files.push_back("normals/" + stamp + ".exr");
  if (instance) files.push_back("instance/" + stamp + ".png");
  return files;
}

FileRecord HashFile(const std::string& path) { return RecordOf(ReadFileBytes(path)); }

DatasetManifest GeneratedManifest(const std::string& kind, const GenerateConfig& config,
                                  const std::string& dir, FileRecords known,
                                  const std::vector<std::string>& names) {
  DatasetManifest manifest;
  manifest.kind = kind;
  manifest.version = SIMSLAM_VERSION;
  manifest.config_file = fs::path(config.path).filename().string();
  manifest.config_text = config.text;
  manifest.config_seed = config.seed;
  manifest.config_scene_seed = config.scene_seed;
  manifest.config_trajectory_seed = config.trajectory.seed;
  manifest.config_max_frames = config.max_frames;
  for (const std::string& name : names) known[name] = HashFile((fs::path(dir) / name).string());
  for (const auto& [path, record] : known)
    manifest.files.push_back({path, record.bytes, HexDigest(record.fnv1a64)});
  return manifest;
}

FileRecord WriteRecorded(const std::string& path, std::string_view bytes) {
  WriteFileAtomic(path, bytes);
  return RecordOf(bytes);
}

void WriteFrameMarker(const std::string& seq_dir, int index, const FileRecords& files) {
  nlohmann::ordered_json json;
  json["frame"] = index;
  for (const auto& [path, record] : files) {
    json["files"][path] = {{"bytes", record.bytes}, {"fnv1a64", HexDigest(record.fnv1a64)}};
  }
  WriteFileAtomic(MarkerPath(seq_dir, index), json.dump(1) + "\n");
}

bool VerifyFrameMarker(const std::string& seq_dir, int index, const std::vector<std::string>& expected,
                       FileRecords* files) {
  const std::string marker = MarkerPath(seq_dir, index);
  std::error_code ec;
  if (!fs::exists(marker, ec)) return false;
  const nlohmann::json json =
      nlohmann::json::parse(ReadFileBytes(marker), nullptr, /*allow_exceptions=*/false);
  if (!json.is_object() || !json.contains("files") || !json["files"].is_object()) return false;
  const nlohmann::json& listed = json["files"];
  if (listed.size() != expected.size()) return false;
  FileRecords records;
  for (const std::string& relative : expected) {
    if (!listed.contains(relative)) return false;
    const std::string path = (fs::path(seq_dir) / relative).string();
    const auto bytes = fs::file_size(path, ec);
    if (ec || bytes != listed[relative].value("bytes", uint64_t{0})) return false;
    const FileRecord record = HashFile(path);
    if (HexDigest(record.fnv1a64) != listed[relative].value("fnv1a64", std::string())) return false;
    records[relative] = record;
  }
  *files = std::move(records);
  return true;
}

FileRecords WriteTextFiles(const std::string& seq_dir, const std::vector<StampedPose>& poses,
                           const FrameLayout& layout) {
  const fs::path dir(seq_dir);
  FileRecords records;
  records["rgb.txt"] =
      WriteRecorded((dir / "rgb.txt").string(), FileList(poses, "color images", "rgb", ".png"));
  records["depth.txt"] = WriteRecorded(
      (dir / "depth.txt").string(),
      FileList(poses, "depth maps (ground truth, depth_z x " + FormatNumber(kTumDepthScale) + ")", "depth",
               ".png"));
  records["associations.txt"] =
      WriteRecorded((dir / "associations.txt").string(), Associations(poses, "depth"));
  if (layout.depth_sensor) {
    records["depth_sensor.txt"] = WriteRecorded(
        (dir / "depth_sensor.txt").string(),
        FileList(poses, "depth maps (sensor model, depth_z x " + FormatNumber(kTumDepthScale) + ")",
                 "depth_sensor", ".png"));
    records["associations_sensor.txt"] =
        WriteRecorded((dir / "associations_sensor.txt").string(), Associations(poses, "depth_sensor"));
  }
  const std::string groundtruth = (dir / "groundtruth.txt").string();
  WriteTumTrajectory(groundtruth, poses, "ground truth T_world_camera (OpenCV camera, z-up world), simslam");
  records["groundtruth.txt"] = HashFile(groundtruth);
  return records;
}

FileRecord WriteCalibration(const std::string& path, const GenerateConfig& config,
                            const SensorOptions& sensor, const CalibrationInfo& info) {
  SequenceCalibration calibration;
  calibration.camera = config.camera;
  calibration.depth_scale = kTumDepthScale;
  calibration.has_range = config.output.range;
  calibration.has_depth_sensor = sensor.depth_enabled();
  calibration.camera_height_m = info.camera_height;
  calibration.floor_z_m = info.floor_z;
  // eval's view metric treats points farther than max_range (Euclidean)
  // as unseen. The sensor model cuts depth_z at max_depth, and every point
  // within that range has depth_z below it, so max_depth is the range the
  // sensor surely covers. Exact depth has no cap to record (its PNGs
  // saturate at 65535 / depth_scale = 13.107 m; range/ does not).
  if (sensor.depth_enabled()) calibration.max_range_m = sensor.depth.max_depth;
  for (const auto& [key, value] : sensor.depth.Describe()) calibration.depth_sensor.push_back({key, {value}});
  std::vector<CalibrationEntry>& y = calibration.rgb_sensor;
  auto flag = [&y](const char* key, bool value) { y.push_back({key, {value ? "true" : "false"}}); };
  auto number = [&y](const char* key, double value, const char* comment = "") {
    y.push_back({key, {FormatNumber(value)}, false, comment});
  };
  const RgbSensorOptions& rgb = sensor.rgb;
  flag("tone_map", rgb.tone_map);
  flag("noise", rgb.noise.enabled);
  if (rgb.noise.enabled) {
    number("shot_gain", rgb.noise.shot_gain);
    number("read_variance", rgb.noise.read_variance);
  }
  y.push_back({"vignetting", {rgb.vignetting.model}});
  if (!rgb.vignetting.coefficients.empty()) {
    CalibrationEntry coefficients{"vignetting_coefficients", {}, true};
    for (double k : rgb.vignetting.coefficients) coefficients.values.push_back(FormatNumber(k));
    y.push_back(std::move(coefficients));
  }
  flag("auto_exposure", rgb.auto_exposure.enabled);
  if (rgb.auto_exposure.enabled) {
    number("auto_exposure_target", rgb.auto_exposure.target_luminance);
    number("auto_exposure_smoothing", rgb.auto_exposure.smoothing);
  }
  const ShutterOptions& shutter = sensor.shutter;
  flag("motion_blur", shutter.blur());
  if (shutter.blur()) {
    number("exposure_time", shutter.exposure_time, "s, centred on the timestamp");
    y.push_back({"motion_blur_samples", {std::to_string(shutter.motion_blur.samples)}});
  }
  flag("rolling_shutter", shutter.rolling());
  if (shutter.rolling()) {
    number("readout_time", shutter.readout_time,
           "s, first row to last row, centred on the timestamp; depth stays global-shutter");
    y.push_back({"rolling_shutter_time_samples", {std::to_string(shutter.rolling_shutter.time_samples)}});
  }
  y.push_back({"seed", {std::to_string(rgb.seed)}});
  return WriteRecorded(path, CalibrationYaml(calibration));
}

void RemoveStaleTemporaries(const std::string& seq_dir) {
  static const std::regex kTemporary(R"(\..*\.tmp[0-9]+(\.[A-Za-z0-9]+)?)");
  std::error_code ec;
  if (!fs::is_directory(seq_dir, ec)) return;
  std::vector<fs::path> stale;
  for (auto it = fs::recursive_directory_iterator(seq_dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file(ec) && std::regex_match(it->path().filename().string(), kTemporary)) {
      stale.push_back(it->path());
    }
  }
  for (const fs::path& p : stale) fs::remove(p, ec);
}

FolderState ClassifyFolder(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return FolderState::kFresh;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": exists and is not a folder");
  if (fs::is_empty(dir, ec)) return FolderState::kFresh;
  const fs::path root(dir);
  if (!fs::exists(root / kWorkDir / "state.json", ec)) return FolderState::kForeign;
  return fs::exists(root / "manifest.json", ec) ? FolderState::kComplete : FolderState::kInProgress;
}

void CleanFolder(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  for (const char* name : kLayoutNames) fs::remove_all(fs::path(dir) / name, ec);
  std::vector<fs::path> sets;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && std::regex_match(name, std::regex("set_[0-9]+")))
      sets.push_back(entry.path());
  }
  for (const fs::path& p : sets) fs::remove_all(p, ec);
}

}  // namespace simslam::sim_internal
