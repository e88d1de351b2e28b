// A simslam dataset (one sequence, or a MAOMaps-like pair) read through the
// core format reader, checked complete, with each frame's files and pose:
// what info, preview and every export start from.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "simslam/core/dataset_format.h"
#include "simslam/core/pose.h"

namespace simslam {

// Which depth images a reader hands out.
enum class DepthSource {
  kGroundTruth,  // depth/: exact depth_z
  kSensor,       // depth_sensor/: the depth sensor model's output (when the dataset has it)
};

struct DatasetFrame {
  int64_t t_ns = 0;        // the RGB frame's stamp (simslam writes one stamp per frame)
  int64_t t_depth_ns = 0;  // the depth frame's stamp
  std::string rgb_path;    // absolute or joined with the dataset folder
  std::string depth_path;  // 16-bit PNG, depth_z * calibration.depth_scale
  SE3d T_world_camera;     // groundtruth.txt at t_ns
};

struct DatasetSequence {
  std::string dir;
  std::string name;  // "first" / "second" in a pair; the folder's name for a single sequence
  SequenceCalibration calibration;
  DatasetManifest manifest;
  std::vector<DatasetFrame> frames;
  std::string gt_cloud_path;  // gt_cloud.ply
};

struct Dataset {
  std::string dir;
  bool is_pair = false;
  std::vector<DatasetSequence> sequences;  // one, or first and second
  std::string merged_cloud_path;           // a pair's gt_cloud_merged.ply
};

// Reads DIR (a sequence or a pair folder). InputError, one line, when it is
// not a simslam dataset, is incomplete (a file its manifest lists is missing
// or has another size: `simslam info DIR` lists them all), a frame has no
// ground-truth pose, or `depth` asks for sensor depth the dataset lacks.
Dataset ReadDataset(const std::string& dir, DepthSource depth = DepthSource::kGroundTruth);

}  // namespace simslam
