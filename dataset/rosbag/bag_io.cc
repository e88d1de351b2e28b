// rosbag_storage behind bag_io.h (C++17: ROS 1 messages need std::allocator<void>::rebind).
#include "bag_io.h"

#include <geometry_msgs/PoseStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <map>
#include <stdexcept>

namespace simslam::bag {
namespace {

ros::Time ToRos(int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(t_ns));
  return t;
}

int64_t FromRos(const ros::Time& t) { return static_cast<int64_t>(t.toNSec()); }

// rosbag rejects record times before ros::TIME_MIN (1 ns).
ros::Time RecordTime(int64_t t_ns) { return ToRos(std::max<int64_t>(t_ns, 1)); }

std_msgs::Header Header(int64_t stamp_ns, const std::string& frame_id) {
  std_msgs::Header header;
  header.stamp = ToRos(stamp_ns);
  header.frame_id = frame_id;
  return header;
}

}  // namespace

struct Writer::Impl {
  rosbag::Bag bag;
};

Writer::Writer(const std::string& path) : impl_(std::make_unique<Impl>()) {
  try {
    impl_->bag.open(path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error(path + ": cannot write the bag: " + e.what());
  }
}

Writer::~Writer() = default;

void Writer::Write(const std::string& topic, const Image& image) {
  sensor_msgs::Image msg;
  msg.header = Header(image.stamp_ns, image.frame_id);
  msg.width = image.width;
  msg.height = image.height;
  msg.encoding = image.encoding;
  msg.is_bigendian = 0;
  msg.step = image.step;
  msg.data = image.data;
  impl_->bag.write(topic, RecordTime(image.stamp_ns), msg);
}

void Writer::Write(const std::string& topic, const CameraInfo& info) {
  sensor_msgs::CameraInfo msg;
  msg.header = Header(info.stamp_ns, info.frame_id);
  msg.width = info.width;
  msg.height = info.height;
  msg.distortion_model = info.distortion_model;
  msg.D = info.D;
  std::copy(info.K.begin(), info.K.end(), msg.K.begin());
  std::copy(info.R.begin(), info.R.end(), msg.R.begin());
  std::copy(info.P.begin(), info.P.end(), msg.P.begin());
  impl_->bag.write(topic, RecordTime(info.stamp_ns), msg);
}

void Writer::Write(const std::string& topic, const Pose& pose) {
  geometry_msgs::PoseStamped msg;
  msg.header = Header(pose.stamp_ns, pose.frame_id);
  msg.pose.position.x = pose.x;
  msg.pose.position.y = pose.y;
  msg.pose.position.z = pose.z;
  msg.pose.orientation.x = pose.qx;
  msg.pose.orientation.y = pose.qy;
  msg.pose.orientation.z = pose.qz;
  msg.pose.orientation.w = pose.qw;
  impl_->bag.write(topic, RecordTime(pose.stamp_ns), msg);
}

void Writer::Close() { impl_->bag.close(); }

Contents Read(const std::string& path) {
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error(path + ": cannot read the bag: " + e.what());
  }
  Contents contents;
  std::map<std::string, TopicSummary> topics;
  std::map<std::string, size_t> image_topic;
  rosbag::View view(bag);
  for (const rosbag::MessageInstance& m : view) {
    TopicSummary& summary = topics[m.getTopic()];
    summary.topic = m.getTopic();
    summary.type = m.getDataType();
    ++summary.messages;
    contents.record_times_ns.push_back(FromRos(m.getTime()));
    if (const auto image = m.instantiate<sensor_msgs::Image>()) {
      auto [it, added] = image_topic.emplace(m.getTopic(), contents.images.size());
      if (added) contents.images.push_back({m.getTopic(), {}});
      Image out;
      out.stamp_ns = FromRos(image->header.stamp);
      out.frame_id = image->header.frame_id;
      out.width = image->width;
      out.height = image->height;
      out.encoding = image->encoding;
      out.step = image->step;
      out.data = image->data;
      contents.images[it->second].images.push_back(std::move(out));
    } else if (const auto info = m.instantiate<sensor_msgs::CameraInfo>()) {
      CameraInfo out;
      out.stamp_ns = FromRos(info->header.stamp);
      out.frame_id = info->header.frame_id;
      out.width = info->width;
      out.height = info->height;
      out.distortion_model = info->distortion_model;
      out.D = info->D;
      std::copy(info->K.begin(), info->K.end(), out.K.begin());
      std::copy(info->R.begin(), info->R.end(), out.R.begin());
      std::copy(info->P.begin(), info->P.end(), out.P.begin());
      contents.camera_infos.push_back(std::move(out));
    } else if (const auto pose = m.instantiate<geometry_msgs::PoseStamped>()) {
      Pose out;
      out.stamp_ns = FromRos(pose->header.stamp);
      out.frame_id = pose->header.frame_id;
      out.x = pose->pose.position.x;
      out.y = pose->pose.position.y;
      out.z = pose->pose.position.z;
      out.qx = pose->pose.orientation.x;
      out.qy = pose->pose.orientation.y;
      out.qz = pose->pose.orientation.z;
      out.qw = pose->pose.orientation.w;
      contents.poses.push_back(out);
    }
  }
  for (auto& [topic, summary] : topics) contents.topics.push_back(summary);
  return contents;
}

}  // namespace simslam::bag
