// The dataset format's one owner: calibration.yaml's writer and reader, and
// the reader and checker of manifest.json and pair.json. generate, slam,
// eval, info, preview and the exports all go through these.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "simslam/core/camera.h"
#include "simslam/core/image.h"

namespace simslam {

// One key of calibration.yaml's depth_sensor: or rgb_sensor: section. Values
// are kept as the YAML text the writer was given (numbers already in their
// shortest round-trip form), so a file reads back to the same entries.
struct CalibrationEntry {
  std::string key;
  std::vector<std::string> values;  // one scalar, or the items of a list when `list`
  bool list = false;
  std::string comment;  // written after the value (not read back)

  bool operator==(const CalibrationEntry& other) const {
    return key == other.key && values == other.values && list == other.list;
  }
};

// Everything SEQ/calibration.yaml holds. Readers need only the intrinsics:
// other keys are optional, and unknown keys are ignored so the file can grow.
struct SequenceCalibration {
  CameraModel camera;
  double depth_scale = kTumDepthScale;    // depth/<t>.png units per metre
  std::optional<double> max_range_m;      // `max_range`, when the file gives the sensor's range
  std::optional<double> camera_height_m;  // `camera_height` above the floor, when known
  std::optional<double> floor_z_m;        // `floor_z`: world z of the floor the GT was made on
  bool has_range = false;                 // `range_kind: euclidean`: range/<t>.exr was written
  bool has_depth_sensor = false;          // `depth_sensor_kind: depth_z`: depth_sensor/<t>.png was written
  std::vector<CalibrationEntry> depth_sensor;  // the depth sensor model's parameters, file order
  std::vector<CalibrationEntry> rgb_sensor;    // the RGB sensor model's parameters, file order
};

// Reads width, height, fx, fy, cx, cy (required), distortion + coeffs,
// depth_scale, max_range, camera_height, floor_z, the kinds and the sensor
// sections (optional). InputError "file:line: key: problem".
SequenceCalibration ReadSequenceCalibration(const std::string& path);
// calibration.yaml's bytes (yaml-cpp's emitter; the same calibration gives
// the same bytes). Numbers are written in their shortest round-trip form.
std::string CalibrationYaml(const SequenceCalibration& calibration);

// The shortest decimal text that reads back as the same double, no exponent.
std::string FormatShortest(double value);

// One file a manifest lists.
struct ManifestFile {
  std::string path;  // relative to the manifest's folder
  uint64_t bytes = 0;
  std::string fnv1a64;  // hex digest of the content (simslam/core/hash.h)
};

// What manifest.json says about a sequence, a pair or a folder of sets.
// Numbers the manifest lacks stay unset (older or foreign writers), and the
// writer leaves unset ones out.
struct DatasetManifest {
  std::string kind;     // "sequence", "pair" or "sets"
  std::string version;  // simslam version that wrote it
  std::string source;   // "simslam generate" unless the manifest names another
  // The config it was made from (`config`): its file name and text, its
  // seeds and --frames.
  std::string config_file;
  std::string config_text;
  std::optional<uint64_t> config_seed;
  std::optional<uint64_t> config_scene_seed;
  std::optional<uint64_t> config_trajectory_seed;
  std::optional<int64_t> config_max_frames;
  std::optional<uint64_t> seed;  // the sequence's own seed (a set's: config seed + set index)
  std::optional<int64_t> sets;   // kind "sets": how many set_<k> folders
  std::optional<uint64_t> scene_seed;
  std::string scene_name;
  std::string scene_hash;  // hex digest of the scene's geometry (Scene::Hash)
  std::optional<int64_t> scene_triangles;
  std::optional<int64_t> frames;
  std::optional<double> length_m;
  std::optional<double> duration_s;
  std::optional<double> camera_height_m;
  std::optional<int64_t> gt_cloud_points;
  std::optional<int64_t> gt_surface_points;
  std::optional<int64_t> grid_occupied_cells;
  std::optional<int64_t> grid_free_cells;
  std::vector<ManifestFile> files;  // sorted by path
};

// DIR/manifest.json; InputError naming the file when it is missing or is
// not a simslam sequence or pair manifest.
DatasetManifest ReadDatasetManifest(const std::string& dir);
// Writes DIR/manifest.json atomically; the one writer of the format, so
// generate, explore --record and the readers agree on every key.
void WriteDatasetManifest(const std::string& dir, const DatasetManifest& manifest);

// What pair.json says about a MAOMaps-like pair.
struct PairSequenceInfo {
  int64_t frames = 0;
  double length_m = 0.0;
  int64_t gt_cloud_points = 0;
  int64_t observed_cells = 0;
};
struct PairInfo {
  double iou = 0.0;  // observed floor cells, rendered
  double iou_estimate = 0.0;
  double iou_min = 0.0;
  double iou_max = 0.0;
  bool iou_in_range = false;
  double iou_resolution_m = 0.0;
  int attempt = 0;
  PairSequenceInfo first;
  PairSequenceInfo second;
  int64_t merged_gt_cloud_points = 0;
};
PairInfo ReadPairInfo(const std::string& dir);

// Whether DIR is a pair folder (pair.json, or first/ and second/ sequences).
bool IsPairFolder(const std::string& dir);

// Checks DIR against its manifest: every listed file exists with the listed
// size and content hash; a pair's sequences are checked too. Returns one
// line per problem ("first/rgb/0.000000.png: missing"); empty = complete.
// `hashes` false checks existence and sizes only (fast on large datasets).
std::vector<std::string> CheckDataset(const std::string& dir, bool hashes = true);

}  // namespace simslam
