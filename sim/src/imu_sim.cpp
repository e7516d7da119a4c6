// IMU and AHRS model of the simulator (see imu_sim.hpp).
#include "legslam/sim/imu_sim.hpp"

#include <cmath>

#include "legslam/core/error.hpp"

namespace legslam::sim {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
void require(bool ok, const char* field, const char* expected) {
  if (!ok) throw Error(std::string("imu.") + field + ": expected " + expected);
}
}  // namespace

ImuSample idealImu(const BodyState& body, const Pose3& T_base_imu, double gravity) {
  const Eigen::Matrix3d R_wb = body.pose.R();
  const Eigen::Vector3d& r = T_base_imu.t;  // lever arm in the base frame
  // Acceleration of the IMU point: a + R (alpha x r + omega x (omega x r)), body rates in the base frame.
  const Eigen::Vector3d a_point =
      body.acceleration + R_wb * (body.alpha.cross(r) + body.omega.cross(body.omega.cross(r)));
  const Eigen::Matrix3d R_wi = R_wb * T_base_imu.R();
  ImuSample s;
  s.acc = R_wi.transpose() * (a_point - Eigen::Vector3d(0, 0, -gravity));
  s.gyro = T_base_imu.R().transpose() * body.omega;
  s.orientation = Eigen::Quaterniond(R_wi).normalized();
  return s;
}

ImuSimulator::ImuSimulator(const ImuSimConfig& config, const Pose3& T_base_imu_true, uint64_t seed)
    : config_(config), T_base_imu_(T_base_imu_true), rng_(seed) {
  require(config.rate_hz >= 50 && config.rate_hz <= 4000, "rate_hz", "in [50, 4000]");
  require(config.gravity > 9.0 && config.gravity < 10.5, "gravity", "in (9, 10.5) m/s^2");
  require(config.acc_noise >= 0 && config.gyro_noise >= 0, "acc_noise/gyro_noise", ">= 0");
  require(config.acc_bias_walk >= 0 && config.gyro_bias_walk >= 0, "acc_bias_walk/gyro_bias_walk", ">= 0");
  require(config.acc_bias_sigma >= 0 && config.gyro_bias_sigma >= 0, "acc_bias_sigma/gyro_bias_sigma", ">= 0");
  require(config.ahrs_roll_pitch_noise_deg >= 0 && config.ahrs_yaw_walk_deg >= 0, "ahrs noise", ">= 0");
  for (int i = 0; i < 3; ++i) acc_bias_[i] = config.acc_bias_sigma * gauss();
  for (int i = 0; i < 3; ++i) gyro_bias_[i] = config.gyro_bias_sigma * gauss();
  yaw_drift_rate_ = (gauss() < 0 ? -1.0 : 1.0) * config.ahrs_yaw_drift_deg_per_min * kDeg / 60.0;
}

ImuSample ImuSimulator::sample(const BodyState& body, double stamp) {
  const double dt = first_ ? 1.0 / config_.rate_hz : stamp - last_stamp_;
  if (!first_) {  // biases and AHRS yaw error evolve between samples
    const double sq = std::sqrt(std::max(dt, 0.0));
    for (int i = 0; i < 3; ++i) acc_bias_[i] += config_.acc_bias_walk * sq * gauss();
    for (int i = 0; i < 3; ++i) gyro_bias_[i] += config_.gyro_bias_walk * sq * gauss();
    yaw_error_ += yaw_drift_rate_ * dt + config_.ahrs_yaw_walk_deg * kDeg * sq * gauss();
  }
  first_ = false;
  last_stamp_ = stamp;
  ImuSample s = idealImu(body, T_base_imu_, config_.gravity);
  s.t = stamp;
  const double sq_rate = std::sqrt(config_.rate_hz);  // discrete sigma = density * sqrt(rate)
  for (int i = 0; i < 3; ++i) s.acc[i] += acc_bias_[i] + config_.acc_noise * sq_rate * gauss();
  for (int i = 0; i < 3; ++i) s.gyro[i] += gyro_bias_[i] + config_.gyro_noise * sq_rate * gauss();
  if (config_.publish_orientation) {
    const double rp = config_.ahrs_roll_pitch_noise_deg * kDeg;
    const Eigen::Vector3d tilt(rp * gauss(), rp * gauss(), 0.0);
    // Yaw error about world z (the AHRS heading reference drifts), tilt noise in the sensor frame.
    s.orientation = (Eigen::Quaterniond(Eigen::AngleAxisd(yaw_error_, Eigen::Vector3d::UnitZ())) *
                     *s.orientation * so3::expQ(tilt))
                        .normalized();
  } else {
    s.orientation.reset();
  }
  return s;
}

Eigen::Vector3d ImuSimulator::orientationCovariance() const {
  const double rp = std::max(config_.ahrs_roll_pitch_noise_deg * kDeg, 1e-4);
  const double yaw = std::max(1.0 * kDeg, 10.0 * config_.ahrs_yaw_drift_deg_per_min * kDeg);  // ~10 min drift
  return {rp * rp, rp * rp, yaw * yaw};
}

}  // namespace legslam::sim
