// Per-sequence files, markers and folder state (see dataset_io.h).
#include "dataset_io.h"

#include <charconv>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/hash.h"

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

std::string FileList(const std::vector<StampedPose>& poses, const char* title, const char* folder,
                     const char* extension) {
  std::string text = std::string("# ") + title + "\n# timestamp filename\n";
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

std::string StampName(int64_t t_ns) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6f", NsToSeconds(t_ns));
  return buffer;
}

std::string FormatNumber(double value) {
  char buffer[400];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::fixed);
  SIMSLAM_CHECK(ec == std::errc());
  return std::string(buffer, end);
}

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
  records["depth.txt"] =
      WriteRecorded((dir / "depth.txt").string(),
                    FileList(poses, "depth maps (ground truth, depth_z x 5000)", "depth", ".png"));
  records["associations.txt"] =
      WriteRecorded((dir / "associations.txt").string(), Associations(poses, "depth"));
  if (layout.depth_sensor) {
    records["depth_sensor.txt"] =
        WriteRecorded((dir / "depth_sensor.txt").string(),
                      FileList(poses, "depth maps (sensor model, depth_z x 5000)", "depth_sensor", ".png"));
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
  const CameraModel& c = config.camera;
  std::string y =
      "# simslam calibration: intrinsics (OpenCV pinhole, pixel centres at integer coordinates),\n"
      "# depth encoding and the sensor models applied.\n";
  y += "width: " + std::to_string(c.width) + "\nheight: " + std::to_string(c.height) + "\n";
  y += "fx: " + FormatNumber(c.fx) + "\nfy: " + FormatNumber(c.fy) + "\n";
  y += "cx: " + FormatNumber(c.cx) + "\ncy: " + FormatNumber(c.cy) + "\n";
  y += std::string("distortion: ") + DistortionModelName(c.distortion) + "\ncoeffs: [";
  for (size_t i = 0; i < c.coeffs.size(); ++i) y += (i ? ", " : "") + FormatNumber(c.coeffs[i]);
  y += "]\n";
  y += "depth_scale: 5000         # depth/<t>.png = depth_z [m] * depth_scale, 0 = no measurement\n";
  y += "depth_kind: depth_z       # distance along the optical axis (ground truth, noise-free)\n";
  if (config.output.range)
    y += "range_kind: euclidean     # range/<t>.exr: float32 metres from the camera centre\n";
  if (sensor.depth_enabled()) {
    y += "depth_sensor_kind: depth_z  # depth_sensor/<t>.png: the depth sensor model's output, same scale\n";
  }
  y += "camera_height: " + FormatNumber(info.camera_height) +
       "  # m, nominal camera height above the floor (configured, not measured)\n";
  y += "floor_z: " + FormatNumber(info.floor_z) + "\n";
  // eval's view metric treats points farther than max_range (Euclidean)
  // as unseen. The sensor model cuts depth_z at max_depth, and every point
  // within that range has depth_z below it, so max_depth is the range the
  // sensor surely covers. Exact depth has no cap to record (its PNGs
  // saturate at 65535 / depth_scale = 13.107 m; range/ does not).
  if (sensor.depth_enabled()) {
    y += "max_range: " + FormatNumber(sensor.depth.max_depth) +
         "  # m, the depth sensor model's max_depth (depth_z beyond it reads 0)\n";
  }
  y += "depth_sensor:\n";
  for (const auto& [key, value] : sensor.depth.Describe()) y += "  " + key + ": " + value + "\n";
  const RgbSensorOptions& rgb = sensor.rgb;
  y += "rgb_sensor:\n";
  y += std::string("  tone_map: ") + (rgb.tone_map ? "true" : "false") + "\n";
  y += std::string("  noise: ") + (rgb.noise.enabled ? "true" : "false") + "\n";
  if (rgb.noise.enabled) {
    y += "  shot_gain: " + FormatNumber(rgb.noise.shot_gain) + "\n";
    y += "  read_variance: " + FormatNumber(rgb.noise.read_variance) + "\n";
  }
  y += "  vignetting: " + rgb.vignetting.model + "\n";
  if (!rgb.vignetting.coefficients.empty()) {
    y += "  vignetting_coefficients: [";
    for (size_t i = 0; i < rgb.vignetting.coefficients.size(); ++i) {
      y += (i ? ", " : "") + FormatNumber(rgb.vignetting.coefficients[i]);
    }
    y += "]\n";
  }
  y += std::string("  auto_exposure: ") + (rgb.auto_exposure.enabled ? "true" : "false") + "\n";
  if (rgb.auto_exposure.enabled) {
    y += "  auto_exposure_target: " + FormatNumber(rgb.auto_exposure.target_luminance) + "\n";
    y += "  auto_exposure_smoothing: " + FormatNumber(rgb.auto_exposure.smoothing) + "\n";
  }
  const ShutterOptions& shutter = sensor.shutter;
  y += std::string("  motion_blur: ") + (shutter.blur() ? "true" : "false") + "\n";
  if (shutter.blur()) {
    y += "  exposure_time: " + FormatNumber(shutter.exposure_time) + "  # s, centred on the timestamp\n";
    y += "  motion_blur_samples: " + std::to_string(shutter.motion_blur.samples) + "\n";
  }
  y += std::string("  rolling_shutter: ") + (shutter.rolling() ? "true" : "false") + "\n";
  if (shutter.rolling()) {
    y += "  readout_time: " + FormatNumber(shutter.readout_time) +
         "  # s, first row to last row, centred on the timestamp; depth stays global-shutter\n";
    y += "  rolling_shutter_time_samples: " + std::to_string(shutter.rolling_shutter.time_samples) + "\n";
  }
  y += "  seed: " + std::to_string(rgb.seed) + "\n";
  return WriteRecorded(path, y);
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
