// Files of one generated sequence: per-frame names, hashes and completion
// markers, the TUM text files, calibration.yaml, and the output-folder state
// that resume, shards and merge agree on.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "simslam/core/dataset_format.h"
#include "simslam/core/tum.h"
#include "simslam/sim/generate_config.h"

namespace simslam::sim_internal {

// Hidden work folder in every output folder: state and per-frame markers.
inline constexpr const char* kWorkDir = ".simslam";

// The TUM file stem of a frame: FormatStamp, as groundtruth.txt writes it.
std::string StampName(int64_t t_ns);

// Which per-frame channels a config writes.
struct FrameLayout {
  bool range = true;
  bool normals = false;
  bool instance = false;
  bool depth_sensor = false;

  static FrameLayout From(const GenerateConfig& config);
  // Paths relative to the sequence folder, in a fixed order.
  std::vector<std::string> Files(const std::string& stamp) const;
};

struct FileRecord {
  uint64_t bytes = 0;
  uint64_t fnv1a64 = 0;
};
using FileRecords = std::map<std::string, FileRecord>;  // relative path -> record, sorted

FileRecord HashFile(const std::string& path);
// A manifest of `kind` made from `config` (its file, text, seeds, --frames),
// listing `known` plus `names` hashed from disk (paths relative to `dir`).
// The caller fills in the rest and writes it with WriteDatasetManifest.
DatasetManifest GeneratedManifest(const std::string& kind, const GenerateConfig& config,
                                  const std::string& dir, FileRecords known,
                                  const std::vector<std::string>& names);
// Writes `bytes` atomically and records them, without reading the file back.
FileRecord WriteRecorded(const std::string& path, std::string_view bytes);

// .simslam/frames/<index>.json, written after every file of the frame is
// committed: a frame counts as done only with its marker.
void WriteFrameMarker(const std::string& seq_dir, int index, const FileRecords& files);
// The marker's records when the marker exists, lists exactly `expected`, and
// every file still has its size and hash; false otherwise.
bool VerifyFrameMarker(const std::string& seq_dir, int index, const std::vector<std::string>& expected,
                       FileRecords* files);

// rgb.txt, depth.txt, groundtruth.txt, associations.txt (+ depth_sensor.txt,
// associations_sensor.txt); returns their records.
FileRecords WriteTextFiles(const std::string& seq_dir, const std::vector<StampedPose>& poses,
                           const FrameLayout& layout);

struct CalibrationInfo {
  double camera_height = 0.0;  // the configured (nominal) camera height above the floor, never the GT's
  double floor_z = 0.0;
};
FileRecord WriteCalibration(const std::string& path, const GenerateConfig& config,
                            const SensorOptions& sensor, const CalibrationInfo& info);

// Deletes temporaries (".name.tmp<pid>.ext") a killed run left behind.
void RemoveStaleTemporaries(const std::string& seq_dir);

// What an output folder holds.
enum class FolderState { kFresh, kForeign, kInProgress, kComplete };
FolderState ClassifyFolder(const std::string& dir);
// Removes what simslam writes (layout names, the work folder, set_* and
// pair folders), leaving anything else.
void CleanFolder(const std::string& dir);

// Number with the fewest digits that reads back as the same double, no exponent.
std::string FormatNumber(double value);

}  // namespace simslam::sim_internal
