// A tiny simslam dataset made in the test (8x6 pixels, a few frames, a pair
// or one sequence) with the manifest generate writes, so the dataset tests
// need no renderer and know every value they read back.
#pragma once

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "simslam/core/dataset_format.h"
#include "simslam/core/fs.h"
#include "simslam/core/hash.h"
#include "simslam/core/image.h"
#include "simslam/core/ply.h"
#include "simslam/core/tum.h"

namespace simslam::test {

struct TinySequence {
  std::vector<StampedPose> poses;      // T_world_camera per frame
  std::vector<ImageF32> depth;         // metres, as decoded from the written PNG
  std::vector<ImageF32> sensor_depth;  // depth_sensor/, decoded
  SequenceCalibration calibration;
};

inline nlohmann::json FileRecord(const std::filesystem::path& path) {
  const std::string bytes = ReadFileBytes(path.string());
  return {{"bytes", bytes.size()}, {"fnv1a64", HexDigest(Fnv1a64(bytes.data(), bytes.size()))}};
}

inline void WriteCloud(const std::filesystem::path& path, int points, float offset) {
  PlyData cloud;
  for (int i = 0; i < points; ++i) {
    cloud.positions.emplace_back(0.25f * i + offset, -0.5f * i, 0.125f * i);
    cloud.colors.push_back({static_cast<uint8_t>(10 * i), static_cast<uint8_t>(200 - i), 7});
  }
  WritePly(path.string(), cloud);
}

// `frames` frames at 10 Hz from t = `t0_s`, a robot-like path with a
// little pitch and roll so every rotation axis is exercised; the calibration
// names depth_sensor/ (written either way) only `with_sensor`.
inline TinySequence WriteTinySequence(const std::filesystem::path& dir, int frames, double t0_s, double yaw0,
                                      bool with_sensor = true) {
  namespace fs = std::filesystem;
  TinySequence seq;
  SequenceCalibration& c = seq.calibration;
  c.camera.width = 8;
  c.camera.height = 6;
  c.camera.fx = 4.000000000000001;
  c.camera.fy = 4.5;
  c.camera.cx = 3.5;
  c.camera.cy = 2.5;
  c.camera.distortion = DistortionModel::kRadTan;
  c.camera.coeffs = {0.01, -0.002, 0.0005, 0.0001, 0.0};
  c.camera_height_m = 0.8;
  c.floor_z_m = 0.0;
  c.has_depth_sensor = with_sensor;
  c.max_range_m = 4.5;
  c.depth_sensor = {{"model", {"kinect_v1"}}, {"max_depth", {"4.5"}}};
  c.rgb_sensor = {{"tone_map", {"true"}}, {"noise", {"false"}}};
  fs::create_directories(dir);
  nlohmann::json files = nlohmann::json::object();
  auto record = [&](const std::string& name) { files[name] = FileRecord(dir / name); };
  WriteFileAtomic((dir / "calibration.yaml").string(), CalibrationYaml(c));
  record("calibration.yaml");
  std::string rgb_list = "# color images\n", depth_list = "# depth\n", sensor_list = "# sensor\n", assoc,
              assoc_sensor;
  double length = 0.0;
  for (int i = 0; i < frames; ++i) {
    const int64_t t_ns = SecondsToNs(t0_s + 0.1 * i);
    const double yaw = yaw0 + 0.3 * i;
    const Eigen::Matrix3d R_world_body = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                          Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d::UnitY()) *
                                          Eigen::AngleAxisd(-0.02 * i, Eigen::Vector3d::UnitX()))
                                             .toRotationMatrix();
    Eigen::Matrix3d R_camera_body;
    R_camera_body << 0, -1, 0, 0, 0, -1, 1, 0, 0;
    const SE3d T_world_camera(R_world_body * R_camera_body.transpose(),
                              Eigen::Vector3d(1.0 + 0.07 * i, -2.0 + 0.01 * i * i, 0.8));
    if (i > 0)
      length += (T_world_camera.translation() - seq.poses.back().T_world_camera.translation()).norm();
    seq.poses.push_back({t_ns, T_world_camera});
    char stamp_buffer[32];
    std::snprintf(stamp_buffer, sizeof stamp_buffer, "%.6f", NsToSeconds(t_ns));
    const std::string stamp = stamp_buffer;
    ImageRgb8 rgb(8, 6, 3);
    for (size_t k = 0; k < rgb.data.size(); ++k) rgb.data[k] = static_cast<uint8_t>((k * 13 + i * 29) % 256);
    ImageF32 depth(8, 6, 1);
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 8; ++x)
        depth.data[y * 8 + x] = (x == 0 && y == 0) ? 0.0f : 0.5f + 0.123457f * x + 0.31f * y + 0.01f * i;
    const ImageU16 encoded = EncodeDepth(depth, c.depth_scale);
    seq.depth.push_back(DecodeDepth(encoded, c.depth_scale));
    // The sensor model's depth: 2 cm farther, so an export shows which one it took.
    ImageU16 sensor = encoded;
    for (uint16_t& v : sensor.data) v = v ? static_cast<uint16_t>(v + 100) : 0;
    seq.sensor_depth.push_back(DecodeDepth(sensor, c.depth_scale));
    WriteImage((dir / "depth" / (stamp + ".png")).string(), encoded);
    WriteImage((dir / "depth_sensor" / (stamp + ".png")).string(), sensor);
    record("depth/" + stamp + ".png");
    record("depth_sensor/" + stamp + ".png");
    WriteImage((dir / "rgb" / (stamp + ".png")).string(), rgb);
    record("rgb/" + stamp + ".png");
    rgb_list += stamp + " rgb/" + stamp + ".png\n";
    depth_list += stamp + " depth/" + stamp + ".png\n";
    sensor_list += stamp + " depth_sensor/" + stamp + ".png\n";
    assoc += stamp + " rgb/" + stamp + ".png " + stamp + " depth/" + stamp + ".png\n";
    assoc_sensor += stamp + " rgb/" + stamp + ".png " + stamp + " depth_sensor/" + stamp + ".png\n";
  }
  for (const auto& [name, text] :
       std::vector<std::pair<std::string, std::string>>{{"rgb.txt", rgb_list},
                                                        {"depth.txt", depth_list},
                                                        {"depth_sensor.txt", sensor_list},
                                                        {"associations.txt", assoc},
                                                        {"associations_sensor.txt", assoc_sensor}}) {
    WriteFileAtomic((dir / name).string(), text);
    record(name);
  }
  WriteTumTrajectory((dir / "groundtruth.txt").string(), seq.poses, "ground truth T_world_camera");
  record("groundtruth.txt");
  seq.poses = ReadTumTrajectory((dir / "groundtruth.txt").string());  // the dataset's poses: 9 decimals
  WriteCloud(dir / "gt_cloud.ply", 5, static_cast<float>(yaw0));
  record("gt_cloud.ply");
  nlohmann::ordered_json manifest;
  manifest["format"] = "simslam-dataset";
  manifest["kind"] = "sequence";
  manifest["version"] = "0.1.0";
  manifest["config"] = {{"file", "tiny.yaml"}};
  manifest["seed"] = 42;
  manifest["scene"] = {{"name", "tiny"}, {"seed", 3}, {"triangles", 12}};
  manifest["trajectory"] = {
      {"frames", frames}, {"length_m", length}, {"duration_s", 0.1 * (frames - 1)}, {"camera_height_m", 0.8}};
  manifest["counts"] = {{"frames", frames}, {"gt_cloud_points", 5}};
  manifest["files"] = files;
  WriteFileAtomic((dir / "manifest.json").string(), manifest.dump(1) + "\n");
  return seq;
}

// A pair: first/ (4 frames from t = 0, so the bag sees a zero stamp) and
// second/ (3 frames from t = 1.5 s), merged cloud, pair.json, manifest.json.
inline std::vector<TinySequence> WriteTinyPair(const std::filesystem::path& dir) {
  std::vector<TinySequence> seqs = {WriteTinySequence(dir / "first", 4, 0.0, 0.2),
                                    WriteTinySequence(dir / "second", 3, 1.5, -2.9)};
  WriteCloud(dir / "gt_cloud_merged.ply", 8, 0.0f);
  nlohmann::ordered_json pair = {{"iou", 0.42},
                                 {"iou_estimate", 0.4},
                                 {"iou_min", 0.2},
                                 {"iou_max", 0.6},
                                 {"iou_in_range", true},
                                 {"iou_resolution_m", 0.1},
                                 {"attempt", 2},
                                 {"first", {{"frames", 4}, {"length_m", 0.3}, {"gt_cloud_points", 5}}},
                                 {"second", {{"frames", 3}, {"length_m", 0.2}, {"gt_cloud_points", 5}}},
                                 {"merged", {{"gt_cloud_points", 8}}}};
  WriteFileAtomic((dir / "pair.json").string(), pair.dump(1) + "\n");
  nlohmann::json files = nlohmann::json::object();
  for (const char* name : {"first/manifest.json", "second/manifest.json", "gt_cloud_merged.ply", "pair.json"})
    files[name] = FileRecord(dir / name);
  nlohmann::json manifest = {
      {"format", "simslam-dataset"}, {"kind", "pair"}, {"version", "0.1.0"}, {"files", files}};
  WriteFileAtomic((dir / "manifest.json").string(), manifest.dump(1) + "\n");
  return seqs;
}

}  // namespace simslam::test
