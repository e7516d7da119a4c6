#pragma once
// ROS 1 bag -> MCAP (ROS 2): every message of a type legslam knows in both ROS generations is re-encoded in
// CDR and written in the bag's order at its receive time, into one MCAP file as rosbag2 writes it, which
// legslam, Foxglove and ROS 2's `ros2 bag` read. No ROS types in this header.
#include <cstddef>
#include <string>
#include <vector>

namespace legslam::io {

struct ConvertStats {
  size_t messages = 0;               ///< written
  std::vector<std::string> skipped;  ///< "topic (type): N messages" for types without a ROS 2 encoder
};

/// Converts `bag` (a ROS 1 bag) into `mcap` (compress: zstd chunks, else uncompressed). Types converted:
/// sensor_msgs/PointCloud2, Imu, JointState, NavSatFix, nav_msgs/Odometry, geometry_msgs/PoseStamped,
/// PoseWithCovarianceStamped, tf2_msgs/TFMessage; other topics are skipped and listed. Throws legslam::Error
/// naming the file for an unreadable bag or an unwritable output (the partial output is removed).
ConvertStats convertBagToMcap(const std::string& bag, const std::string& mcap, bool compress);

}  // namespace legslam::io
