// TEST SUPPORT ONLY (see bag_fixtures.hpp).
#include "legslam/io/testing/bag_fixtures.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>

#include "legslam/core/error.hpp"
#include "legslam/io/ros_messages.hpp"
#include "ros_conversions.hpp"

namespace legslam::io::fixtures {
struct TestBagWriter::Impl {
  std::string path;
  rosbag::Bag bag;

  template <typename Msg>
  void write(const std::string& topic, double bag_time, const Msg& msg) {
    try {
      bag.write(topic, ros::Time(bag_time), msg);
    } catch (const std::exception& e) {
      throw Error("test bag '" + path + "' topic '" + topic + "': " + e.what());
    }
  }
};

TestBagWriter::TestBagWriter(const std::string& path, BagCompression compression) : impl_(new Impl) {
  impl_->path = path;
  try {
    impl_->bag.open(path, rosbag::bagmode::Write);
    impl_->bag.setCompression(compression == BagCompression::kLz4   ? rosbag::compression::LZ4
                              : compression == BagCompression::kBz2 ? rosbag::compression::BZ2
                                                                    : rosbag::compression::Uncompressed);
  } catch (const std::exception& e) {
    throw Error("test bag '" + path + "' cannot be created: " + e.what());
  }
}

TestBagWriter::~TestBagWriter() {
  try {
    close();
  } catch (...) {
  }
}

void TestBagWriter::close() { impl_->bag.close(); }

void TestBagWriter::writeCloud(const std::string& topic, double bag_time, const RawCloud& cloud) {
  sensor_msgs::PointCloud2 msg;
  msg.header.stamp = ros::Time(cloud.stamp);
  msg.header.frame_id = "lidar";
  msg.fields = detail::toRosFields(cloud.fields);
  msg.data = cloud.data;
  msg.width = cloud.width;
  msg.height = cloud.height;
  msg.point_step = cloud.point_step;
  msg.row_step = cloud.row_step;
  msg.is_bigendian = cloud.is_bigendian;
  msg.is_dense = false;
  impl_->write(topic, bag_time, msg);
}

void TestBagWriter::writeImu(const std::string& topic, double bag_time, const ImuSample& imu) {
  sensor_msgs::Imu msg;
  msg.header.stamp = ros::Time(imu.t);
  msg.header.frame_id = "imu";
  msg.linear_acceleration = vectorToMsg(imu.acc);
  msg.angular_velocity = vectorToMsg(imu.gyro);
  if (imu.orientation) {
    msg.orientation.w = imu.orientation->w();
    msg.orientation.x = imu.orientation->x();
    msg.orientation.y = imu.orientation->y();
    msg.orientation.z = imu.orientation->z();
    msg.orientation_covariance[0] = 0.01;
  } else {
    msg.orientation_covariance[0] = -1.0;
  }
  impl_->write(topic, bag_time, msg);
}

void TestBagWriter::writeOdometry(const std::string& topic, double bag_time, const LegOdometry& odom) {
  nav_msgs::Odometry msg;
  msg.header.stamp = ros::Time(odom.t);
  msg.header.frame_id = "odom";
  msg.child_frame_id = "base";
  msg.pose.pose = poseToMsg(odom.pose);
  msg.twist.twist.linear = vectorToMsg(odom.linear_velocity);
  msg.twist.twist.angular = vectorToMsg(odom.angular_velocity);
  if (odom.covariance)
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c)
        msg.pose.covariance[static_cast<size_t>(r * 6 + c)] = (*odom.covariance)(r, c);
  impl_->write(topic, bag_time, msg);
}

void TestBagWriter::writeJointState(const std::string& topic, double bag_time, const JointState& joints) {
  sensor_msgs::JointState msg;
  msg.header.stamp = ros::Time(joints.t);
  msg.name = joints.names;
  msg.position = joints.position;
  msg.velocity = joints.velocity;
  msg.effort = joints.effort;
  impl_->write(topic, bag_time, msg);
}

void TestBagWriter::writePoseStamped(const std::string& topic, double bag_time, const StampedPose& pose) {
  geometry_msgs::PoseStamped msg;
  msg.header.stamp = ros::Time(pose.t);
  msg.header.frame_id = "world";
  msg.pose = poseToMsg(pose.pose);
  impl_->write(topic, bag_time, msg);
}

void TestBagWriter::writeString(const std::string& topic, double bag_time, const std::string& text) {
  std_msgs::String msg;
  msg.data = text;
  impl_->write(topic, bag_time, msg);
}

}  // namespace legslam::io::fixtures
