#include "legslam/io/ros_messages.hpp"

#include <algorithm>
#include <cmath>

#include "legslam/io/pointcloud2.hpp"
#include "ros_conversions.hpp"

namespace legslam::io {

namespace {
bool finite3(double a, double b, double c) { return std::isfinite(a) && std::isfinite(b) && std::isfinite(c); }

template <typename Vec>
bool finiteVec3(const Vec& v) {
  return finite3(v.x, v.y, v.z);
}

template <typename Range>
bool allFinite(const Range& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}
}  // namespace

double stampOr(const ros::Time& stamp, double fallback, bool* used_fallback) {
  const bool zero = stamp.sec == 0 && stamp.nsec == 0;
  if (used_fallback) *used_fallback = zero;
  return zero ? fallback : stamp.toSec();
}

geometry_msgs::Pose poseToMsg(const Pose3& pose) {
  geometry_msgs::Pose m;
  m.position.x = pose.t.x();
  m.position.y = pose.t.y();
  m.position.z = pose.t.z();
  m.orientation.w = pose.q.w();
  m.orientation.x = pose.q.x();
  m.orientation.y = pose.q.y();
  m.orientation.z = pose.q.z();
  return m;
}

geometry_msgs::Vector3 vectorToMsg(const Eigen::Vector3d& v) {
  geometry_msgs::Vector3 m;
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
  return m;
}

std::optional<Pose3> poseFromMsg(const geometry_msgs::Pose& p) {
  const auto& q = p.orientation;
  if (!finiteVec3(p.position) || !finite3(q.x, q.y, q.z) || !std::isfinite(q.w)) return std::nullopt;
  const double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  if (std::abs(n - 1.0) > 0.1) return std::nullopt;
  return Pose3(Eigen::Quaterniond(q.w, q.x, q.y, q.z), Eigen::Vector3d(p.position.x, p.position.y, p.position.z));
}

std::optional<ImuSample> imuFromMsg(const sensor_msgs::Imu& msg, double t) {
  if (!finiteVec3(msg.linear_acceleration) || !finiteVec3(msg.angular_velocity)) return std::nullopt;
  ImuSample s;
  s.t = t;
  s.acc = {msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z};
  s.gyro = {msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z};
  const auto& q = msg.orientation;
  if (msg.orientation_covariance[0] != -1.0 && finite3(q.x, q.y, q.z) && std::isfinite(q.w)) {
    const double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    if (std::abs(n - 1.0) < 1e-2) s.orientation = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized();
  }
  return s;
}

std::optional<LegOdometry> legOdometryFromMsg(const nav_msgs::Odometry& msg, double t) {
  const auto& tw = msg.twist.twist;
  const std::optional<Pose3> pose = poseFromMsg(msg.pose.pose);
  if (!pose || !finiteVec3(tw.linear) || !finiteVec3(tw.angular)) return std::nullopt;
  LegOdometry o;
  o.t = t;
  o.pose = *pose;
  o.linear_velocity = {tw.linear.x, tw.linear.y, tw.linear.z};
  o.angular_velocity = {tw.angular.x, tw.angular.y, tw.angular.z};
  const auto& c = msg.pose.covariance;
  const bool any_nonzero = std::any_of(c.begin(), c.end(), [](double v) { return v != 0.0; });
  if (any_nonzero && allFinite(c)) {
    Eigen::Matrix<double, 6, 6> cov;
    for (int r = 0; r < 6; ++r)
      for (int k = 0; k < 6; ++k) cov(r, k) = c[static_cast<size_t>(r * 6 + k)];
    o.covariance = cov;
  }
  return o;
}

std::optional<JointState> jointStateFromMsg(const sensor_msgs::JointState& msg, double t, bool* cleared_vectors) {
  const size_t n = msg.name.size();
  const auto size_ok = [n](size_t s) { return s == 0 || s == n; };
  if (cleared_vectors) *cleared_vectors = false;
  if (msg.position.size() != n || !size_ok(msg.velocity.size()) || !size_ok(msg.effort.size()) ||
      !allFinite(msg.position)) {
    return std::nullopt;
  }
  JointState j;
  j.t = t;
  j.names = msg.name;
  j.position = msg.position;
  j.velocity = msg.velocity;
  j.effort = msg.effort;
  bool cleared = false;
  if (!allFinite(j.velocity)) j.velocity.clear(), cleared = true;
  if (!allFinite(j.effort)) j.effort.clear(), cleared = true;
  if (cleared_vectors) *cleared_vectors = cleared;
  return j;
}

GnssFix gnssFromMsg(const sensor_msgs::NavSatFix& msg, double t) {
  GnssFix f;
  f.t = t;
  f.latitude = msg.latitude;
  f.longitude = msg.longitude;
  f.altitude = msg.altitude;
  f.status = msg.status.status;
  const auto& c = msg.position_covariance;
  if (msg.position_covariance_type > 0 && allFinite(c)) {
    Eigen::Matrix3d cov;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) cov(r, k) = c[static_cast<size_t>(r * 3 + k)];
    f.covariance = cov;
  }
  return f;
}

Scan scanFromMsg(const sensor_msgs::PointCloud2& msg, double t, const std::string& where, size_t* dropped) {
  return detail::decodeCloud(msg, msg.data.data(), msg.data.size(), t, where, dropped);
}

}  // namespace legslam::io
