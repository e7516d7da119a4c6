#pragma once
// IMU model: specific force and angular rate at the IMU's TRUE mount on the body (lever arm included), white
// noise, bias random walk, turn-on biases drawn from the seed, and a 9-axis AHRS orientation output whose yaw
// drifts slowly while roll/pitch carry small noise.
#include <Eigen/Core>
#include <cstdint>
#include <random>

#include "legslam/core/math/pose3.hpp"
#include "legslam/core/measurements.hpp"
#include "legslam/sim/motion.hpp"

namespace legslam::sim {

struct ImuSimConfig {
  double rate_hz = 500.0;
  double gravity = 9.81;                   ///< m/s^2, the simulated world's gravity (along -z)
  // Noise densities (continuous time), magnitudes of a good MEMS IMU (Xsens/BMI088 class).
  double acc_noise = 2.0e-3;               ///< m/s^2/sqrt(Hz), white noise on the specific force
  double gyro_noise = 2.0e-4;              ///< rad/s/sqrt(Hz), white noise on the angular rate
  double acc_bias_walk = 1.0e-4;           ///< m/s^3/sqrt(Hz), bias random walk
  double gyro_bias_walk = 1.0e-5;          ///< rad/s^2/sqrt(Hz), bias random walk
  double acc_bias_sigma = 0.02;            ///< m/s^2, turn-on bias per axis (drawn once from the seed)
  double gyro_bias_sigma = 0.002;          ///< rad/s (0.11 deg/s), turn-on bias per axis
  // AHRS orientation (sensor_msgs/Imu.orientation): R_true * error, error = Rz(yaw drift) * small noise.
  bool publish_orientation = true;
  double ahrs_roll_pitch_noise_deg = 0.1;  ///< white noise on roll/pitch
  double ahrs_yaw_drift_deg_per_min = 0.5; ///< constant yaw drift rate (sign drawn from the seed)
  double ahrs_yaw_walk_deg = 0.02;         ///< deg/sqrt(s), yaw random walk on top of the drift
};

/// Noiseless specific force and angular rate in the IMU frame for the mount T_base_imu:
/// acc = R_world_imu^T (a_imu_point - g), gyro = R_base_imu^T omega_base.
ImuSample idealImu(const BodyState& body, const Pose3& T_base_imu, double gravity);

class ImuSimulator {
 public:
  /// T_base_imu_true: where the IMU really is (may differ from the nominal config by a misalignment).
  /// Throws legslam::Error naming the field for out-of-range config values.
  ImuSimulator(const ImuSimConfig& config, const Pose3& T_base_imu_true, uint64_t seed);

  /// Next sample; call at increasing times spaced 1 / rate_hz. stamp is written into the sample.
  ImuSample sample(const BodyState& body, double stamp);

  /// Orientation covariance diagonal that matches the AHRS model (rad^2: roll, pitch, yaw).
  Eigen::Vector3d orientationCovariance() const;
  const Eigen::Vector3d& accBias() const { return acc_bias_; }
  const Eigen::Vector3d& gyroBias() const { return gyro_bias_; }
  const ImuSimConfig& config() const { return config_; }

 private:
  double gauss() { return normal_(rng_); }
  ImuSimConfig config_;
  Pose3 T_base_imu_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Vector3d acc_bias_, gyro_bias_;
  double yaw_drift_rate_ = 0.0;  // rad/s
  double yaw_error_ = 0.0;       // rad
  bool first_ = true;
  double last_stamp_ = 0.0;
};

}  // namespace legslam::sim
