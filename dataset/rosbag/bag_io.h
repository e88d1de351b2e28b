// ROS 1 bags through Debian's rosbag_storage C++ API: the few message kinds
// the MAOMaps export writes and its test reads back. Compiled as C++17 in
// its own library (ROS 1's generated messages do not build as C++20), so
// this header holds no ROS type.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace simslam::bag {

struct Image {  // sensor_msgs/Image
  int64_t stamp_ns = 0;
  std::string frame_id;
  uint32_t width = 0;
  uint32_t height = 0;
  std::string encoding;  // "rgb8", "32FC1"
  uint32_t step = 0;     // bytes per row
  std::vector<uint8_t> data;
};

struct CameraInfo {  // sensor_msgs/CameraInfo
  int64_t stamp_ns = 0;
  std::string frame_id;
  uint32_t width = 0;
  uint32_t height = 0;
  std::string distortion_model;  // "plumb_bob" or "equidistant"
  std::vector<double> D;
  std::array<double, 9> K{};
  std::array<double, 9> R{};
  std::array<double, 12> P{};
};

struct Pose {  // geometry_msgs/PoseStamped
  int64_t stamp_ns = 0;
  std::string frame_id;
  double x = 0, y = 0, z = 0;
  double qx = 0, qy = 0, qz = 0, qw = 1;
};

// Writes messages in the order given; the bag's record time of a message is
// its stamp (at least 1 ns: rosbag refuses time 0).
class Writer {
 public:
  explicit Writer(const std::string& path);  // throws std::runtime_error naming the path
  ~Writer();
  void Write(const std::string& topic, const Image& image);
  void Write(const std::string& topic, const CameraInfo& info);
  void Write(const std::string& topic, const Pose& pose);
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct TopicSummary {
  std::string topic;
  std::string type;  // "sensor_msgs/Image"
  size_t messages = 0;
};

// Everything in a bag, read with rosbag::View in time order: the topics with
// their types, and each message of the kinds above by topic.
struct Contents {
  std::vector<TopicSummary> topics;  // sorted by topic
  struct TopicImages {
    std::string topic;
    std::vector<Image> images;
  };
  std::vector<TopicImages> images;
  std::vector<CameraInfo> camera_infos;
  std::vector<Pose> poses;
  std::vector<int64_t> record_times_ns;  // every message's bag time, in view order
};
Contents Read(const std::string& path);  // throws std::runtime_error naming the path

}  // namespace simslam::bag
