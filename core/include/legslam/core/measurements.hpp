#pragma once
// Time-stamped measurements handed to the core. Time is double seconds since the data's epoch.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

/// One IMU sample in the IMU frame: specific force (m/s^2) and angular rate (rad/s).
struct ImuSample {
  double t = 0.0;
  Eigen::Vector3d acc{Eigen::Vector3d::Zero()};
  Eigen::Vector3d gyro{Eigen::Vector3d::Zero()};
  std::optional<Eigen::Quaterniond> orientation;  ///< present when the driver provides a valid one
};

/// One LiDAR return in the sensor frame.
struct LidarPoint {
  float x = 0, y = 0, z = 0;
  float intensity = 0;
  float time = 0;      ///< seconds relative to Scan::stamp (0 when the scan has no per-point time)
  uint16_t ring = 0;   ///< laser index, 0 = lowest beam
};

/// A LiDAR sweep. stamp is the time of the first point (per-point times are offsets from it).
struct Scan {
  double stamp = 0.0;
  std::vector<LidarPoint> points;
  bool has_time = false;  ///< per-point time known (deskewing possible)
  bool has_ring = false;  ///< ring read from the data (otherwise computed from elevation)
};

/// Leg odometry as a gait controller publishes it: T_odom_base and its body twist.
struct LegOdometry {
  double t = 0.0;
  Pose3 pose;                                                 ///< T_odom_base
  Eigen::Vector3d linear_velocity{Eigen::Vector3d::Zero()};   ///< body frame, m/s
  Eigen::Vector3d angular_velocity{Eigen::Vector3d::Zero()};  ///< body frame, rad/s
  std::optional<Eigen::Matrix<double, 6, 6>> covariance;      ///< ROS order [x y z rx ry rz] when given
};

/// Raw joint measurements.
struct JointState {
  double t = 0.0;
  std::vector<std::string> names;
  std::vector<double> position, velocity, effort;
};

/// A GNSS fix as sensor_msgs/NavSatFix carries it (io/gnss converts it to a local ENU position).
struct GnssFix {
  double t = 0.0;
  double latitude = 0.0, longitude = 0.0, altitude = 0.0;  ///< deg, deg, m above the WGS84 ellipsoid
  int status = 0;                                          ///< NavSatStatus: -1 no fix, 0 fix, 1 SBAS, 2 GBAS
  std::optional<Eigen::Matrix3d> covariance;               ///< ENU, m^2, when the message gives one
};

/// A GNSS position in a local east-north-up frame (origin: the first fix), as the estimator takes it.
struct GnssPosition {
  double t = 0.0;
  Eigen::Vector3d enu{Eigen::Vector3d::Zero()};          ///< m
  Eigen::Matrix3d covariance{Eigen::Matrix3d::Identity()};  ///< m^2
};

/// A timestamped pose (ground truth, or another estimator's output).
struct StampedPose {
  double t = 0.0;
  Pose3 pose;
};

using Trajectory = std::vector<StampedPose>;

}  // namespace legslam
