#include "legslam/io/bag_convert.hpp"

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <filesystem>
#include <map>
#include <memory>

#include "bag_file_check.hpp"
#include "legslam/core/error.hpp"
#include "mcap_writer.hpp"
#include "ros2_messages.hpp"

namespace legslam::io {
namespace {

template <class Msg>
bool encodeAs(const rosbag::MessageInstance& m, detail::Ros2Encoded* out) {
  const boost::shared_ptr<Msg> msg = m.instantiate<Msg>();
  if (!msg) return false;  // same name, other definition (md5sum)
  *out = detail::encodeCdr(*msg);
  return true;
}

bool encode(const rosbag::MessageInstance& m, detail::Ros2Encoded* out) {
  const std::string& type = m.getDataType();
  if (type == "sensor_msgs/PointCloud2") return encodeAs<sensor_msgs::PointCloud2>(m, out);
  if (type == "sensor_msgs/Imu") return encodeAs<sensor_msgs::Imu>(m, out);
  if (type == "sensor_msgs/JointState") return encodeAs<sensor_msgs::JointState>(m, out);
  if (type == "sensor_msgs/NavSatFix") return encodeAs<sensor_msgs::NavSatFix>(m, out);
  if (type == "nav_msgs/Odometry") return encodeAs<nav_msgs::Odometry>(m, out);
  if (type == "geometry_msgs/PoseStamped") return encodeAs<geometry_msgs::PoseStamped>(m, out);
  if (type == "geometry_msgs/PoseWithCovarianceStamped") return encodeAs<geometry_msgs::PoseWithCovarianceStamped>(m, out);
  if (type == "tf2_msgs/TFMessage") return encodeAs<tf2_msgs::TFMessage>(m, out);
  return false;
}

}  // namespace

ConvertStats convertBagToMcap(const std::string& bag_path, const std::string& mcap_path, bool compress) {
  detail::checkBagFile(bag_path);
  std::error_code ec;
  if (std::filesystem::equivalent(bag_path, mcap_path, ec))
    throw Error("convert: the output '" + mcap_path + "' is the input bag itself");
  ConvertStats stats;
  std::map<std::string, size_t> skipped;  // "topic (type)" -> count
  std::unique_ptr<detail::McapWriter> out;
  try {
    rosbag::Bag bag;
    try {
      bag.open(bag_path, rosbag::bagmode::Read);
    } catch (const std::exception& e) {
      throw Error("bag file '" + bag_path + "' cannot be read: " + e.what());
    }
    out = std::make_unique<detail::McapWriter>(mcap_path, compress ? "zstd" : "");
    rosbag::View view(bag);
    for (const rosbag::MessageInstance& m : view) {
      detail::Ros2Encoded e;
      bool ok = false;
      try {
        ok = encode(m, &e);
      } catch (const std::exception& ex) {
        throw Error("bag file '" + bag_path + "' topic '" + m.getTopic() + "': cannot read message: " + ex.what());
      }
      if (!ok) {
        ++skipped[m.getTopic() + " (" + m.getDataType() + ")"];
        continue;
      }
      const ros::Time t = m.getTime();
      out->write(m.getTopic(), e.type, uint64_t{t.sec} * 1000000000ull + t.nsec, e.cdr);
      ++stats.messages;
    }
    out->close();
  } catch (...) {
    if (out) {  // a half-written recording is removed; a file the writer never opened is not touched
      out.reset();
      std::filesystem::remove(mcap_path, ec);
    }
    throw;
  }
  for (const auto& [what, n] : skipped) stats.skipped.push_back(what + ": " + std::to_string(n) + " messages");
  return stats;
}

}  // namespace legslam::io
