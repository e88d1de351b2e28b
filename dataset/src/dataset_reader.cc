// Reading a dataset folder through core's format reader (see dataset_reader.h).
#include "simslam/dataset/dataset_reader.h"

#include <filesystem>
#include <map>

#include "simslam/core/error.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

DatasetSequence ReadSequence(const fs::path& dir, const std::string& name, DepthSource depth) {
  DatasetSequence seq;
  seq.dir = dir.string();
  seq.name = name;
  seq.manifest = ReadDatasetManifest(seq.dir);
  seq.calibration = ReadSequenceCalibration((dir / "calibration.yaml").string());
  const bool sensor = depth == DepthSource::kSensor;
  if (sensor && !seq.calibration.has_depth_sensor) {
    throw InputError(seq.dir +
                     ": no sensor-model depth (depth_sensor/) in this dataset; use the exact depth");
  }
  const std::vector<SequenceFrame> frames =
      sensor ? ReadSequenceFrames(seq.dir, "associations_sensor.txt", "depth_sensor.txt")
             : ReadSequenceFrames(seq.dir);
  std::map<int64_t, SE3d> poses;
  for (const StampedPose& pose : ReadTumTrajectory((dir / "groundtruth.txt").string()))
    poses.emplace(pose.t_ns, pose.T_world_camera);
  for (const SequenceFrame& frame : frames) {
    const auto it = poses.find(frame.t_rgb_ns);
    if (it == poses.end()) {
      throw InputError(seq.dir + "/groundtruth.txt: no pose at the RGB frame " + frame.rgb_path +
                       "'s stamp (not the file generate wrote?)");
    }
    seq.frames.push_back({frame.t_rgb_ns, frame.t_depth_ns, frame.rgb_path, frame.depth_path, it->second});
  }
  if (seq.frames.empty()) throw InputError(seq.dir + ": the sequence lists no frames");
  seq.gt_cloud_path = (dir / "gt_cloud.ply").string();
  return seq;
}

}  // namespace

Dataset ReadDataset(const std::string& dir, DepthSource depth) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": not a folder");
  // Sizes only: the hashes read every byte, which `simslam info` does.
  const std::vector<std::string> problems = CheckDataset(dir, /*hashes=*/false);
  if (!problems.empty()) {
    throw InputError(dir + ": incomplete dataset: " + problems.front() +
                     (problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) + " more)" : "") +
                     "; `simslam info " + dir + "` lists every problem");
  }
  Dataset dataset;
  dataset.dir = dir;
  const fs::path root(dir);
  dataset.is_pair = ReadDatasetManifest(dir).kind == "pair";
  if (dataset.is_pair) {
    for (const char* name : {"first", "second"})
      dataset.sequences.push_back(ReadSequence(root / name, name, depth));
    dataset.merged_cloud_path = (root / "gt_cloud_merged.ply").string();
  } else {
    std::string name = fs::absolute(root, ec).lexically_normal().filename().string();
    if (name.empty()) name = fs::absolute(root, ec).lexically_normal().parent_path().filename().string();
    dataset.sequences.push_back(ReadSequence(root, name, depth));
  }
  return dataset;
}

}  // namespace simslam
