// The exports (see export.h): the common frame (checks, temporary folder,
// rename at the end) and the text-file formats; the MAOMaps bags are in
// export_maomaps.cc.
#include "simslam/dataset/export.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "export_internal.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/tum.h"

namespace simslam {
namespace export_internal {
namespace fs = std::filesystem;

std::string Num(double value) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  SIMSLAM_CHECK(ec == std::errc());
  return std::string(buffer, end);
}

std::string NanoStamp(int64_t t_ns) { return std::to_string(t_ns); }

void CopyInto(const std::string& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  std::error_code ec;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw InputError(from + ": cannot copy to " + to.string() + ": " + ec.message());
}

double RateHz(const DatasetSequence& seq) {
  if (seq.frames.size() < 2) return 0.0;
  const double span = NsToSeconds(seq.frames.back().t_ns - seq.frames.front().t_ns);
  return span > 0.0 ? static_cast<double>(seq.frames.size() - 1) / span : 0.0;
}

// The sequence's folder inside the export: the export itself for a single
// sequence, first/ and second/ for a pair.
fs::path SequenceRoot(const Dataset& dataset, const DatasetSequence& seq, const fs::path& out) {
  return dataset.is_pair ? out / seq.name : out;
}

}  // namespace export_internal

namespace {
namespace fs = std::filesystem;
using namespace export_internal;

// KITTI odometry: sequences/NN/{image_2/NNNNNN.png, calib.txt, times.txt}
// and poses/NN.txt (T_first_camera, 3x4 row-major, one line per frame).
void ExportKitti(const Dataset& dataset, const fs::path& out, ExportSummary* summary) {
  int index = 0;
  for (const DatasetSequence& seq : dataset.sequences) {
    char id[16];
    std::snprintf(id, sizeof id, "%02d", index++);
    const fs::path dir = out / "sequences" / id;
    const CameraModel& c = seq.calibration.camera;
    const std::string p =
        Num(c.fx) + " 0 " + Num(c.cx) + " 0 0 " + Num(c.fy) + " " + Num(c.cy) + " 0 0 0 1 0";
    std::string calib;
    for (int k = 0; k < 4; ++k) calib += "P" + std::to_string(k) + ": " + p + "\n";
    calib += "Tr: 1 0 0 0 0 1 0 0 0 0 1 0\n";
    WriteFileAtomic((dir / "calib.txt").string(), calib);
    const SE3d T_first_world = seq.frames.front().T_world_camera.Inverse();
    std::string times, poses;
    for (size_t i = 0; i < seq.frames.size(); ++i) {
      const DatasetFrame& frame = seq.frames[i];
      char name[32];
      std::snprintf(name, sizeof name, "%06zu.png", i);
      CopyInto(frame.rgb_path, dir / "image_2" / name);
      char t[64];
      std::snprintf(t, sizeof t, "%.9f\n", NsToSeconds(frame.t_ns - seq.frames.front().t_ns));
      times += t;
      const Eigen::Matrix4d T = (T_first_world * frame.T_world_camera).Matrix();
      for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 4; ++col) poses += Num(T(r, col)) + (r == 2 && col == 3 ? "\n" : " ");
    }
    WriteFileAtomic((dir / "times.txt").string(), times);
    WriteFileAtomic((out / "poses" / (std::string(id) + ".txt")).string(), poses);
    // KITTI's poses start at identity; this puts them back in simslam's world.
    const Eigen::Matrix4d T0 = seq.frames.front().T_world_camera.Matrix();
    std::string world =
        "# simslam " + seq.name + ": T_world_first (3x4 row-major) and the first frame's stamp [s]\n";
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 4; ++col) world += Num(T0(r, col)) + (r == 2 && col == 3 ? "\n" : " ");
    world += FormatStamp(seq.frames.front().t_ns) + "\n";
    WriteFileAtomic((dir / "simslam_world.txt").string(), world);
    summary->files.push_back("sequences/" + std::string(id));
    summary->files.push_back("poses/" + std::string(id) + ".txt");
  }
}

std::string Matrix(const std::vector<double>& values) {
  std::string s = "[";
  for (size_t i = 0; i < values.size(); ++i) s += (i ? ", " : "") + Num(values[i]);
  return s + "]";
}

std::string SensorYaml(const DatasetSequence& seq, const char* type, const std::string& comment) {
  const CameraModel& c = seq.calibration.camera;
  std::string y = "%YAML:1.0\n# General sensor definitions.\nsensor_type: " + std::string(type) +
                  "\ncomment: " + comment +
                  "\n\n# Sensor extrinsics wrt. the body-frame (simslam: the body is cam0).\nT_BS:\n"
                  "  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,\n"
                  "         0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\n\n";
  y += "# Camera specific definitions.\nrate_hz: " + Num(RateHz(seq)) + "\nresolution: [" +
       std::to_string(c.width) + ", " + std::to_string(c.height) +
       "]\ncamera_model: pinhole\nintrinsics: " + Matrix({c.fx, c.fy, c.cx, c.cy}) + " #fu, fv, cu, cv\n";
  std::vector<double> k = c.coeffs;
  if (c.distortion == DistortionModel::kEquidistant) {
    k.resize(4, 0.0);
    y += "distortion_model: equidistant\ndistortion_coefficients: " + Matrix(k) + "\n";
  } else {
    k.resize(5, 0.0);
    y += "distortion_model: radial-tangential\ndistortion_coefficients: " + Matrix({k[0], k[1], k[2], k[3]}) +
         "\n";
    if (k[4] != 0.0) y += "# k3 = " + Num(k[4]) + " (EuRoC's radial-tangential has no k3)\n";
  }
  return y;
}

// EuRoC / ASL: mav0/{cam0,depth0}/data/<ns>.png + data.csv + sensor.yaml,
// mav0/state_groundtruth_estimate0/data.csv (body = cam0).
void ExportEuroc(const Dataset& dataset, const fs::path& out, ExportSummary* summary) {
  for (const DatasetSequence& seq : dataset.sequences) {
    const fs::path mav = SequenceRoot(dataset, seq, out) / "mav0";
    std::string cam_csv = "#timestamp [ns],filename\n", depth_csv = cam_csv;
    for (const DatasetFrame& frame : seq.frames) {
      const std::string name = NanoStamp(frame.t_ns) + ".png";
      CopyInto(frame.rgb_path, mav / "cam0" / "data" / name);
      CopyInto(frame.depth_path, mav / "depth0" / "data" / name);
      cam_csv += NanoStamp(frame.t_ns) + "," + name + "\n";
      depth_csv += NanoStamp(frame.t_ns) + "," + name + "\n";
    }
    WriteFileAtomic((mav / "cam0" / "data.csv").string(), cam_csv);
    WriteFileAtomic((mav / "depth0" / "data.csv").string(), depth_csv);
    WriteFileAtomic(
        (mav / "cam0" / "sensor.yaml").string(),
        SensorYaml(seq, "camera", "simslam RGB camera (8-bit sRGB colour PNG; EuRoC's cam0 is grey)"));
    WriteFileAtomic(
        (mav / "depth0" / "sensor.yaml").string(),
        SensorYaml(seq, "depth",
                   "simslam depth_z registered to cam0, 16-bit PNG, metres = value / depth_scale") +
            "depth_scale: " + Num(seq.calibration.depth_scale) + "\n");
    WriteFileAtomic((mav / "body.yaml").string(),
                    "# simslam has no IMU: the body frame is cam0 (OpenCV: x right, y down, z forward).\n");
    std::string gt =
        "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
        "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad "
        "s^-1], "
        "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    const size_t n = seq.frames.size();
    for (size_t i = 0; i < n; ++i) {
      const DatasetFrame& frame = seq.frames[i];
      // Velocity by central differences (one-sided at the ends); no IMU, so zero biases.
      const size_t a = i > 0 ? i - 1 : i, b = i + 1 < n ? i + 1 : i;
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      if (b > a) {
        v = (seq.frames[b].T_world_camera.translation() - seq.frames[a].T_world_camera.translation()) /
            NsToSeconds(seq.frames[b].t_ns - seq.frames[a].t_ns);
      }
      const Eigen::Vector3d& p = frame.T_world_camera.translation();
      const Eigen::Quaterniond& q = frame.T_world_camera.quaternion();
      gt += NanoStamp(frame.t_ns);
      for (double x : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), v.x(), v.y(), v.z()})
        gt += "," + Num(x);
      gt += ",0,0,0,0,0,0\n";
    }
    WriteFileAtomic((mav / "state_groundtruth_estimate0" / "data.csv").string(), gt);
    summary->files.push_back(fs::relative(mav, out).generic_string());
  }
}

// ORB-SLAM2/3's RGB-D settings (cv::FileStorage YAML, TUM1.yaml's keys).
std::string OrbSlamSettings(const DatasetSequence& seq) {
  const CameraModel& c = seq.calibration.camera;
  std::string y =
      "%YAML:1.0\n\n# simslam " + seq.name + ": ORB-SLAM2 / ORB-SLAM3 RGB-D settings (TUM layout)\n";
  const bool fisheye = c.distortion == DistortionModel::kEquidistant;
  y += std::string("Camera.type: \"") + (fisheye ? "KannalaBrandt8" : "PinHole") + "\"\n";
  y += "Camera.fx: " + Num(c.fx) + "\nCamera.fy: " + Num(c.fy) + "\nCamera.cx: " + Num(c.cx) +
       "\nCamera.cy: " + Num(c.cy) + "\n\n";
  std::vector<double> k = c.coeffs;
  if (fisheye) {
    k.resize(4, 0.0);
    for (int i = 0; i < 4; ++i) y += "Camera.k" + std::to_string(i + 1) + ": " + Num(k[i]) + "\n";
  } else {
    k.resize(5, 0.0);
    y += "Camera.k1: " + Num(k[0]) + "\nCamera.k2: " + Num(k[1]) + "\nCamera.p1: " + Num(k[2]) +
         "\nCamera.p2: " + Num(k[3]) + "\nCamera.k3: " + Num(k[4]) + "\n";
  }
  y += "\nCamera.width: " + std::to_string(c.width) + "\nCamera.height: " + std::to_string(c.height) + "\n";
  y += "Camera.fps: " + Num(std::round(RateHz(seq) * 1000.0) / 1000.0) + "\n";
  // RGB-D: close points are those with depth < ThDepth * bf / fx = 40 x 0.08 m = 3.2 m,
  // TUM1.yaml's threshold for a Kinect (bf 40 at fx 517).
  y += "# IR projector baseline (0.08 m) times fx; RGB-D ORB-SLAM uses it only for ThDepth\n";
  y += "Camera.bf: " + Num(kOrbSlamBaseline * c.fx) + "\n\n";
  y += "# Color order of the images (0: BGR, 1: RGB. It is ignored if images are grayscale)\nCamera.RGB: "
       "1\n\n";
  y += "# Close/far threshold. Baseline times.\nThDepth: 40.0\n\n";
  y += "# Depthmap values factor (TUM: 5000)\nDepthMapFactor: " + Num(seq.calibration.depth_scale) + "\n\n";
  y += "ORBextractor.nFeatures: 1000\nORBextractor.scaleFactor: 1.2\nORBextractor.nLevels: 8\n"
       "ORBextractor.iniThFAST: 20\nORBextractor.minThFAST: 7\n\n";
  y += "Viewer.KeyFrameSize: 0.05\nViewer.KeyFrameLineWidth: 1\nViewer.GraphLineWidth: 0.9\n"
       "Viewer.PointSize: 2\nViewer.CameraSize: 0.08\nViewer.CameraLineWidth: 3\nViewer.ViewpointX: 0\n"
       "Viewer.ViewpointY: -0.7\nViewer.ViewpointZ: -1.8\nViewer.ViewpointF: 500\n";
  return y;
}

// RTAB-Map's camera calibration (rtabmap::CameraModel::save's cv::FileStorage YAML).
std::string RtabmapCalibration(const DatasetSequence& seq) {
  const CameraModel& c = seq.calibration.camera;
  auto matrix = [](const char* name, int rows, int cols, const std::vector<double>& data) {
    return std::string(name) + ":\n   rows: " + std::to_string(rows) + "\n   cols: " + std::to_string(cols) +
           "\n   data: " + Matrix(data) + "\n";
  };
  const bool fisheye = c.distortion == DistortionModel::kEquidistant;
  std::vector<double> k = c.coeffs;
  k.resize(fisheye ? 4 : 5, 0.0);
  std::string y = "%YAML:1.0\n---\ncamera_name: simslam_" + seq.name +
                  "\nimage_width: " + std::to_string(c.width) +
                  "\nimage_height: " + std::to_string(c.height) + "\n";
  y += matrix("camera_matrix", 3, 3, {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1});
  y += matrix("distortion_coefficients", 1, static_cast<int>(k.size()), k);
  y += std::string("distortion_model: ") + (fisheye ? "equidistant" : "plumb_bob") + "\n";
  y += matrix("rectification_matrix", 3, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1});
  y += matrix("projection_matrix", 3, 4, {c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0});
  // base_link (x forward, y left, z up) -> optical frame (x right, y down, z forward).
  y += matrix("local_transform", 3, 4, {0, 0, 1, 0, -1, 0, 0, 0, 0, -1, 0, 0});
  return y;
}

std::string Associations(const DatasetSequence& seq) {
  const fs::path root(seq.dir);
  std::string text =
      "# simslam " + seq.name + ": t_rgb rgb t_depth depth (paths relative to the sequence folder)\n";
  for (const DatasetFrame& frame : seq.frames) {
    text += FormatStamp(frame.t_ns) + " " + fs::relative(frame.rgb_path, root).generic_string() + " " +
            FormatStamp(frame.t_depth_ns) + " " + fs::relative(frame.depth_path, root).generic_string() +
            "\n";
  }
  return text;
}

// ORB-SLAM and RTAB-Map read the TUM sequence where it is: the export holds
// their settings, the associations and the README with the command lines.
void ExportSlamSettings(const Dataset& dataset, const fs::path& out, bool rtabmap, ExportSummary* summary) {
  std::string readme =
      rtabmap ? "# RTAB-Map on a simslam dataset\n\n" : "# ORB-SLAM2 / ORB-SLAM3 on a simslam dataset\n\n";
  readme += "Exported by `simslam export " + std::string(rtabmap ? "rtabmap" : "orbslam") + "` from `" +
            fs::absolute(dataset.dir).lexically_normal().string() + "`. Depth is TUM-scaled (x" +
            Num(dataset.sequences.front().calibration.depth_scale) + ").\n\n";
  for (const DatasetSequence& seq : dataset.sequences) {
    const fs::path dir = SequenceRoot(dataset, seq, out);
    const std::string seq_abs = fs::absolute(seq.dir).lexically_normal().string();
    const std::string dir_abs = fs::absolute(dir).lexically_normal().string();
    WriteFileAtomic((dir / "associations.txt").string(), Associations(seq));
    CopyInto((fs::path(seq.dir) / "groundtruth.txt").string(), dir / "groundtruth.txt");
    readme += "## " + seq.name + "\n\n";
    if (!rtabmap) {
      WriteFileAtomic((dir / "orbslam_rgbd.yaml").string(), OrbSlamSettings(seq));
      readme += "```\n# ORB-SLAM2 (in its source folder)\n./Examples/RGB-D/rgbd_tum Vocabulary/ORBvoc.txt " +
                dir_abs + "/orbslam_rgbd.yaml " + seq_abs + " " + dir_abs + "/associations.txt\n" +
                "# ORB-SLAM3\n./Examples/RGB-D/rgbd_tum Vocabulary/ORBvoc.txt " + dir_abs +
                "/orbslam_rgbd.yaml " + seq_abs + " " + dir_abs + "/associations.txt\n" +
                "# score the keyframe trajectory it writes (TUM format, camera frame = simslam's)\n"
                "simslam eval traj --gt " +
                dir_abs + "/groundtruth.txt --est KeyFrameTrajectory.txt --align se3\n```\n\n";
    } else {
      WriteFileAtomic((dir / "calibration.yaml").string(), RtabmapCalibration(seq));
      std::string rgb_sync, depth_sync;
      for (const DatasetFrame& frame : seq.frames) {
        const std::string name = FormatStamp(frame.t_ns) + ".png";
        CopyInto(frame.rgb_path, dir / "rgb_sync" / name);
        CopyInto(frame.depth_path, dir / "depth_sync" / name);
      }
      readme +=
          "`rgb_sync/` and `depth_sync/` hold the associated frames under one name each, "
          "`calibration.yaml` is RTAB-Map's camera model (optical frame under a base_link), "
          "`groundtruth.txt` the TUM ground truth (T_world_camera).\n\n```\n"
          "# standalone: RTAB-Map's RGB-D dataset tool (TUM depth: scale factor 5)\n"
          "rtabmap-rgbd_dataset --output " +
          dir_abs + "/rtabmap " + dir_abs +
          "\n"
          "# ROS 1: play the MAOMaps export's bag (simslam export maomaps ...) into rtabmap_ros\n"
          "roslaunch rtabmap_ros rtabmap.launch rgb_topic:=/habitat/rgb/image "
          "depth_topic:=/habitat/depth/image "
          "camera_info_topic:=/habitat/rgb/camera_info frame_id:=camera_link approx_sync:=false\n"
          "rosbag play --clock " +
          seq.name + ".bag\n```\n\n";
    }
    summary->files.push_back(fs::relative(dir, out).generic_string());
  }
  WriteFileAtomic((out / "README.md").string(), readme);
  summary->files.push_back("README.md");
}

}  // namespace

const std::vector<std::string>& ExportFormats() {
  static const std::vector<std::string> kFormats = {"maomaps", "orbslam", "rtabmap", "euroc", "kitti"};
  return kFormats;
}

bool ExportFormatAvailable(const std::string& format) {
#ifdef SIMSLAM_HAVE_ROSBAG
  const bool bags = true;
#else
  const bool bags = false;
#endif
  return format != "maomaps" || bags;
}

bool ExportOptions::IsValid(std::string* why) const {
  const auto& formats = ExportFormats();
  if (std::find(formats.begin(), formats.end(), format) == formats.end()) {
    std::string list;
    for (const std::string& f : formats) list += (list.empty() ? "" : ", ") + f;
    *why = "unknown export format '" + format + "' (one of " + list + ")";
    return false;
  }
  if (!ExportFormatAvailable(format)) {
    *why = "export " + format +
           ": this simslam was built without librosbag-dev (ROS 1 bags); install it "
           "(tools/install-deps.sh) and rebuild";
    return false;
  }
  if (out.empty()) {
    *why = "--out: needs a folder";
    return false;
  }
  return true;
}

ExportSummary ExportDataset(const std::string& dataset_dir, const ExportOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  const fs::path out(options.out);
  std::error_code ec;
  if (fs::exists(out, ec) && (!fs::is_directory(out, ec) || !fs::is_empty(out, ec)) && !options.force) {
    throw InputError(options.out + ": exists and is not empty; choose another --out or pass --force");
  }
  const Dataset dataset = ReadDataset(dataset_dir, options.depth);
  // Written beside --out, renamed into place when complete.
  const fs::path temp =
      out.parent_path() / ("." + out.filename().string() + ".tmp" + std::to_string(getpid()));
  fs::remove_all(temp, ec);
  fs::create_directories(temp);
  ExportSummary summary;
  summary.out = options.out;
  try {
    if (options.format == "kitti") {
      ExportKitti(dataset, temp, &summary);
    } else if (options.format == "euroc") {
      ExportEuroc(dataset, temp, &summary);
    } else if (options.format == "orbslam" || options.format == "rtabmap") {
      ExportSlamSettings(dataset, temp, options.format == "rtabmap", &summary);
    } else {
      ExportMaomaps(dataset, temp, &summary);
    }
  } catch (...) {
    fs::remove_all(temp, ec);
    throw;
  }
  fs::remove_all(out, ec);
  fs::rename(temp, out, ec);
  if (ec) throw InputError(options.out + ": cannot move the finished export into place: " + ec.message());
  summary.sequences = static_cast<int>(dataset.sequences.size());
  for (const DatasetSequence& seq : dataset.sequences) summary.frames += static_cast<int>(seq.frames.size());
  return summary;
}

}  // namespace simslam
