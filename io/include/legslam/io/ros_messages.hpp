#pragma once
// ROS1 messages -> legslam measurements, shared by the bag reader and the online node (ros/). Each function
// checks what would make a message unusable (NaN/inf values, inconsistent sizes) and returns nullopt for it;
// the caller counts the drop. This header includes ROS1 message headers: only C++17 targets may include it.
#include <geometry_msgs/Pose.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/NavSatFix.h>
#include <sensor_msgs/PointCloud2.h>

#include <optional>
#include <string>

#include "legslam/core/measurements.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam::io {

/// The header stamp in seconds, or `fallback` (a bag's receive time, a node's clock) when the stamp is zero,
/// as some drivers leave it; *used_fallback tells which.
double stampOr(const ros::Time& stamp, double fallback, bool* used_fallback);

/// legslam -> ROS: the pose and vector fields of the messages legslam writes (bags, the online node).
geometry_msgs::Pose poseToMsg(const Pose3& pose);
geometry_msgs::Vector3 vectorToMsg(const Eigen::Vector3d& v);

/// Pose of a geometry_msgs/Pose; nullopt when non-finite or the quaternion is far from unit length.
std::optional<Pose3> poseFromMsg(const geometry_msgs::Pose& p);

/// The orientation is kept when the driver marks it valid (orientation_covariance[0] != -1) and it is a
/// unit quaternion.
std::optional<ImuSample> imuFromMsg(const sensor_msgs::Imu& msg, double t);

/// Pose, body twist and (when any entry is non-zero and all are finite) the pose covariance.
std::optional<LegOdometry> legOdometryFromMsg(const nav_msgs::Odometry& msg, double t);

/// nullopt when position is not as long as name, velocity/effort are neither empty nor as long, or a position
/// is not finite. Non-finite velocity or effort vectors are cleared (*cleared_vectors is set).
std::optional<JointState> jointStateFromMsg(const sensor_msgs::JointState& msg, double t, bool* cleared_vectors);

/// Always converts: a "no fix" status or NaN position is io/gnss's to refuse, not a corrupt message.
GnssFix gnssFromMsg(const sensor_msgs::NavSatFix& msg, double t);

/// decodePointCloud2's rules (pointcloud2.hpp); `where` names the source in errors; *dropped counts NaN points.
Scan scanFromMsg(const sensor_msgs::PointCloud2& msg, double t, const std::string& where, size_t* dropped);

}  // namespace legslam::io
