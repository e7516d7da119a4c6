#pragma once
// IMU value types shared by preintegration, factors and the estimator.
#include <Eigen/Core>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

/// Additive IMU biases: measured = true + bias.
struct ImuBias {
  Eigen::Vector3d acc{Eigen::Vector3d::Zero()};   ///< m/s^2
  Eigen::Vector3d gyro{Eigen::Vector3d::Zero()};  ///< rad/s
};

/// Continuous-time IMU noise densities. Defaults are those of a typical MEMS IMU.
struct ImuNoiseParams {
  double acc_noise = 0.02;          ///< accelerometer white noise, m/s^2/sqrt(Hz)
  double gyro_noise = 0.002;        ///< gyroscope white noise, rad/s/sqrt(Hz)
  double acc_bias_walk = 5e-4;      ///< accelerometer bias random walk, m/s^3/sqrt(Hz)
  double gyro_bias_walk = 2e-5;     ///< gyroscope bias random walk, rad/s^2/sqrt(Hz)
  /// Position integration noise, m/s/sqrt(Hz): adds integration_sigma^2 * dt to the position
  /// covariance at every step (the role of GTSAM's integrationCovariance = integration_sigma^2).
  double integration_sigma = 1e-4;
  Eigen::Vector3d gravity{0, 0, -9.81};  ///< world frame, z up
};

/// Navigation state of the IMU: pose T_world_imu and the world velocity of the IMU origin.
struct NavState {
  Pose3 pose;
  Eigen::Vector3d velocity{Eigen::Vector3d::Zero()};
};

}  // namespace legslam
