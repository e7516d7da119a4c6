// IMU model: integrating the noiseless IMU reproduces the true trajectory of the IMU point (lever arm and
// mounting rotation included); noise, biases and the AHRS orientation match their configured statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "legslam/core/error.hpp"
#include "legslam/sim/imu_sim.hpp"
#include "legslam/sim/motion.hpp"

namespace legslam::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Eigen::Vector2d> ovalLoop() {  // 2 half circles of radius 6 joined by 20 m straights
  std::vector<Eigen::Vector2d> pts;
  const double r = 6, a = 20;
  for (double x = 0; x < a; x += 0.5) pts.push_back({x, 0});
  for (int i = 0; i < 75; ++i) {
    const double ang = -0.5 * kPi + kPi * i / 75;
    pts.push_back({a + r * std::cos(ang), r + r * std::sin(ang)});
  }
  for (double x = a; x > 0; x -= 0.5) pts.push_back({x, 2 * r});
  for (int i = 0; i < 75; ++i) {
    const double ang = 0.5 * kPi + kPi * i / 75;
    pts.push_back({r * std::cos(ang), r + r * std::sin(ang)});
  }
  pts.push_back({0, 0});
  return pts;
}

double bumpy(double x, double y) { return 0.3 * std::sin(0.3 * x) * std::cos(0.25 * y); }

// A mount with a lever arm and a rotation, so that both must be handled for the integration to close.
Pose3 testMount() {
  return Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
               Eigen::Vector3d(0.12, -0.05, 0.08));
}

struct ImuPointState {
  Eigen::Quaterniond q;  // R_world_imu
  Eigen::Vector3d v, p;  // IMU point velocity and position, world
};

// Derivative of the IMU point state from the specific force and rate in the IMU frame.
void derivative(const ImuPointState& s, const ImuSample& m, double g, Eigen::Vector3d& dv, Eigen::Vector3d& dp) {
  dv = s.q * m.acc + Eigen::Vector3d(0, 0, -g);
  dp = s.v;
}

TEST(ImuSim, IntegratingTheNoiselessImuReproducesTheTrajectory) {
  const GaitTrajectory traj(ovalLoop(), bumpy);
  const Pose3 mount = testMount();
  const double g = 9.81;
  const double t0 = 3.0, t1 = 13.0, h = 1.0 / 500;  // 10 s of trotting through a turn, at the IMU rate
  auto imu_at = [&](double t) { return idealImu(traj.state(t), mount, g); };
  auto truth = [&](double t) {
    const BodyState b = traj.state(t);
    ImuPointState s;
    s.q = b.pose.q * mount.q;
    s.p = b.pose * mount.t;
    s.v = b.velocity + b.pose.R() * b.omega.cross(mount.t);
    return s;
  };
  ImuPointState s = truth(t0);
  // Fine midpoint integration (second order, 0.1 ms steps) of q' = q [w], v' = q acc + g, p' = v.
  const double h_fine = h / 20;
  for (double t = t0; t < t1 - 1e-9; t += h_fine) {
    const ImuSample m = imu_at(t + 0.5 * h_fine);
    const Eigen::Quaterniond q_mid = s.q * so3::expQ(m.gyro * 0.5 * h_fine);
    Eigen::Vector3d dv, dp;
    derivative({q_mid, s.v, s.p}, m, g, dv, dp);
    const Eigen::Vector3d v_new = s.v + h_fine * dv;
    s.p += 0.5 * h_fine * (s.v + v_new);
    s.v = v_new;
    s.q = (s.q * so3::expQ(m.gyro * h_fine)).normalized();
  }
  const ImuPointState ref = truth(t1);
  const double dist = (ref.p - truth(t0).p).norm();
  EXPECT_GT(dist, 5.0);  // the robot did walk
  EXPECT_LT((s.p - ref.p).norm(), 1e-4) << "over " << dist << " m";
  std::printf("noiseless IMU over 10 s: position error %.3g m, velocity %.3g m/s, rotation %.3g rad\n",
              (s.p - ref.p).norm(), (s.v - ref.v).norm(), so3::log(s.q.conjugate() * ref.q).norm());
  EXPECT_LT((s.v - ref.v).norm(), 1e-4);
  EXPECT_LT(so3::log(s.q.conjugate() * ref.q).norm(), 1e-6);
}

TEST(ImuSim, StandingStillMeasuresGravity) {
  const GaitTrajectory traj(ovalLoop(), bumpy);
  const ImuSample m = idealImu(traj.state(0.5), Pose3::identity(), 9.81);
  const Eigen::Vector3d up_in_imu = traj.pose(0.5).R().transpose() * Eigen::Vector3d(0, 0, 9.81);
  EXPECT_LT((m.acc - up_in_imu).norm(), 1e-9);
  EXPECT_LT(m.gyro.norm(), 1e-9);
}

TEST(ImuSim, NoiseBiasAndAhrsMatchTheConfiguration) {
  const GaitTrajectory traj(ovalLoop(), bumpy);
  ImuSimConfig cfg;
  cfg.acc_bias_walk = 0.0;  // constant biases: the sample mean of the error is the bias
  cfg.gyro_bias_walk = 0.0;
  ImuSimulator imu(cfg, testMount(), 42);
  const int n = 20000;  // 40 s
  Eigen::Vector3d sum_a = Eigen::Vector3d::Zero(), sum_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d sq_a = Eigen::Vector3d::Zero(), sq_g = Eigen::Vector3d::Zero();
  double max_tilt_err = 0.0, yaw_err_end = 0.0;
  for (int k = 0; k < n; ++k) {
    const double t = k / cfg.rate_hz;
    const BodyState b = traj.state(t);
    const ImuSample ideal = idealImu(b, testMount(), cfg.gravity);
    const ImuSample m = imu.sample(b, 100.0 + t);
    EXPECT_DOUBLE_EQ(m.t, 100.0 + t);
    const Eigen::Vector3d ea = m.acc - ideal.acc, eg = m.gyro - ideal.gyro;
    sum_a += ea, sum_g += eg;
    sq_a += ea.cwiseProduct(ea), sq_g += eg.cwiseProduct(eg);
    ASSERT_TRUE(m.orientation.has_value());
    const Eigen::Quaterniond err = *ideal.orientation * m.orientation->conjugate();  // world-frame error
    const Eigen::Vector3d e = so3::log(err);
    max_tilt_err = std::max(max_tilt_err, std::hypot(e.x(), e.y()));
    yaw_err_end = e.z();
  }
  const double sigma_a = cfg.acc_noise * std::sqrt(cfg.rate_hz), sigma_g = cfg.gyro_noise * std::sqrt(cfg.rate_hz);
  for (int i = 0; i < 3; ++i) {
    const double mean_a = sum_a[i] / n, mean_g = sum_g[i] / n;
    EXPECT_NEAR(mean_a, imu.accBias()[i], 4 * sigma_a / std::sqrt(n));
    EXPECT_NEAR(mean_g, imu.gyroBias()[i], 4 * sigma_g / std::sqrt(n));
    EXPECT_NEAR(std::sqrt(sq_a[i] / n - mean_a * mean_a), sigma_a, 0.03 * sigma_a);
    EXPECT_NEAR(std::sqrt(sq_g[i] / n - mean_g * mean_g), sigma_g, 0.03 * sigma_g);
  }
  // Turn-on biases are drawn: non-zero and within a few sigma.
  EXPECT_GT(imu.accBias().norm(), 0.0);
  EXPECT_LT(imu.accBias().cwiseAbs().maxCoeff(), 5 * cfg.acc_bias_sigma);
  EXPECT_LT(imu.gyroBias().cwiseAbs().maxCoeff(), 5 * cfg.gyro_bias_sigma);
  // AHRS: roll/pitch noise ~0.1 deg (max over 20000 samples < 6 sigma); yaw drifted ~0.33 deg in 40 s.
  EXPECT_LT(max_tilt_err, 6 * std::sqrt(2.0) * cfg.ahrs_roll_pitch_noise_deg * kPi / 180);
  const double expected_drift = cfg.ahrs_yaw_drift_deg_per_min * 40.0 / 60.0 * kPi / 180;
  EXPECT_NEAR(std::abs(yaw_err_end), expected_drift, 4 * cfg.ahrs_yaw_walk_deg * std::sqrt(40.0) * kPi / 180);
}

TEST(ImuSim, SameSeedSameSamples) {
  const GaitTrajectory traj(ovalLoop(), bumpy);
  ImuSimulator a(ImuSimConfig{}, testMount(), 7), b(ImuSimConfig{}, testMount(), 7), c(ImuSimConfig{}, testMount(), 8);
  bool differs = false;
  for (int k = 0; k < 100; ++k) {
    const BodyState s = traj.state(k * 0.002);
    const ImuSample ma = a.sample(s, 1 + k * 0.002), mb = b.sample(s, 1 + k * 0.002), mc = c.sample(s, 1 + k * 0.002);
    EXPECT_EQ(ma.acc, mb.acc);
    EXPECT_EQ(ma.gyro, mb.gyro);
    differs = differs || ma.acc != mc.acc;
  }
  EXPECT_TRUE(differs);
}

TEST(ImuSim, BadConfigNamesTheField) {
  ImuSimConfig cfg;
  cfg.rate_hz = 5;
  try {
    ImuSimulator imu(cfg, Pose3::identity(), 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rate_hz"), std::string::npos);
  }
}

}  // namespace
}  // namespace legslam::sim
