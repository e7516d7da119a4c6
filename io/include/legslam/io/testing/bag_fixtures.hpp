#pragma once
// TEST SUPPORT ONLY: writes small ROS1 bags with chosen contents so that C++20 tests (which cannot include
// ROS headers) can check the bag reader on bags whose every value they know. Not used by the pipeline; the
// simulator has its own writer (bag_writer.hpp).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "legslam/core/measurements.hpp"
#include "legslam/io/pointcloud2.hpp"

namespace legslam::io::fixtures {

/// A PointCloud2 message body with explicit layout, written as is.
struct RawCloud {
  double stamp = 0;  ///< header stamp
  std::vector<PointFieldDesc> fields;
  std::vector<uint8_t> data;
  uint32_t width = 0, height = 1, point_step = 0, row_step = 0;
  bool is_bigendian = false;
};

enum class BagCompression { kNone, kLz4, kBz2 };

/// Wraps rosbag::Bag in write mode. bag_time is the receive time (must be > 0). Throws legslam::Error.
class TestBagWriter {
 public:
  TestBagWriter(const std::string& path, BagCompression compression = BagCompression::kNone);
  ~TestBagWriter();
  TestBagWriter(const TestBagWriter&) = delete;
  TestBagWriter& operator=(const TestBagWriter&) = delete;

  void writeCloud(const std::string& topic, double bag_time, const RawCloud& cloud);
  /// orientation is written when present (covariance[0] = 0.01), otherwise covariance[0] = -1.
  void writeImu(const std::string& topic, double bag_time, const ImuSample& imu);
  /// nav_msgs/Odometry; covariance (ROS order) is written when present, zeros otherwise.
  void writeOdometry(const std::string& topic, double bag_time, const LegOdometry& odom);
  void writeJointState(const std::string& topic, double bag_time, const JointState& joints);
  void writePoseStamped(const std::string& topic, double bag_time, const StampedPose& pose);
  /// std_msgs/String, for wrong-type tests.
  void writeString(const std::string& topic, double bag_time, const std::string& text);
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace legslam::io::fixtures
