#pragma once
// ROS 2 type names and message definitions ("ros2msg" text, as rosbag2 stores it in MCAP schemas and the
// .db3 message_definitions table), checked against the layouts ros2_messages.cpp decodes. No ROS headers
// here. Private to legslam_io.
#include <string>

namespace legslam::io::detail {

/// "sensor_msgs/msg/Imu" -> "sensor_msgs/Imu" (the spelling legslam's readers dispatch on); other
/// spellings are returned unchanged.
std::string ros1TypeName(const std::string& ros2_type);

/// Checks a recording's own message definition (rosbag2's "ros2msg" text: the type's fields, then each
/// dependency after a line of '=' and "MSG: pkg/Type") against the field layout the decoder below reads.
/// Returns "" when they agree or the type is not one legslam decodes, else the first difference.
std::string ros2SchemaMismatch(const std::string& ros1_type, const std::string& definition);

/// The ros2msg definition of one of those types ("sensor_msgs/msg/Imu"), dependencies included, for the
/// MCAP schemas legslam writes; "" for another type.
std::string ros2Definition(const std::string& ros2_type);

}  // namespace legslam::io::detail
