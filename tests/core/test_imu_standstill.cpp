// Standstill detection at the start of a run: on synthetic IMU data with a known standstill, a gentle start
// and a vibration, and on the real park recording whose ground truth says when the robot starts to walk.
#include <gtest/gtest.h>

#include <random>

#include "legslam/core/estimator/imu_standstill.hpp"
#include "legslam/io/bag_reader.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace legslam {
namespace {

ImuNoiseParams noise() {
  ImuNoiseParams p;
  p.acc_noise = 0.02;
  p.gyro_noise = 0.002;
  return p;
}

// 200 Hz samples: at rest with a bias until t_move, then accelerating forward at `accel` (m/s^2, ramping up
// over 0.5 s) while the gait's rate grows; white noise from the densities.
std::deque<ImuSample> standThenWalk(double t_move, double accel, double duration, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  const ImuNoiseParams p = noise();
  const double rate = 200.0, sa = p.acc_noise * std::sqrt(rate), sg = p.gyro_noise * std::sqrt(rate);
  const Eigen::Vector3d gyro_bias(0.003, -0.002, 0.0025);
  std::deque<ImuSample> out;
  for (int i = 0; i < static_cast<int>(duration * rate); ++i) {
    ImuSample s;
    s.t = 100.0 + i / rate;
    const double into = std::max(0.0, s.t - 100.0 - t_move), ramp = std::min(1.0, into / 0.5);
    s.acc = Eigen::Vector3d(accel * ramp, 0.0, 9.81) + sa * Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.gyro = gyro_bias + Eigen::Vector3d(0.3 * ramp * std::sin(4 * M_PI * into), 0, 0) +
             sg * Eigen::Vector3d(g(rng), g(rng), g(rng));
    out.push_back(s);
  }
  return out;
}

TEST(ImuStandstill, FindsTheStandstillBeforeAGentleStartAndItsBias) {
  const auto samples = standThenWalk(2.0, 0.4, 4.0, 1);
  const ImuStandstill s = findStandstill(samples, 100.0, noise());
  EXPECT_TRUE(s.moved);
  EXPECT_LE(s.end, 102.0) << "no sample of the walk in it";
  EXPECT_GT(s.duration(), 1.4);
  const double sigma = 0.002 * std::sqrt(200.0) / std::sqrt(static_cast<double>(s.samples));
  EXPECT_LT((s.mean_gyro - Eigen::Vector3d(0.003, -0.002, 0.0025)).cwiseAbs().maxCoeff(), 4 * sigma);
  EXPECT_LT((s.mean_acc - Eigen::Vector3d(0, 0, 9.81)).norm(), 0.05);
}

TEST(ImuStandstill, MovingFromTheStartOrTooFewSamplesYet) {
  const auto walking = standThenWalk(0.0, 0.4, 2.0, 2);
  const ImuStandstill w = findStandstill(walking, 100.0, noise());
  EXPECT_EQ(w.samples, 0u);
  EXPECT_TRUE(w.moved);
  const auto early = standThenWalk(5.0, 0.4, 0.15, 3);  // not one whole block yet
  const ImuStandstill e = findStandstill(early, 100.0, noise());
  EXPECT_EQ(e.samples, 0u);
  EXPECT_FALSE(e.moved) << "undecided, not moving";
  const auto resting = standThenWalk(5.0, 0.4, 3.0, 4);  // all at rest so far
  const ImuStandstill r = findStandstill(resting, 100.0, noise());
  EXPECT_FALSE(r.moved);
  EXPECT_GT(r.duration(), 2.5);
}

// The park recording (an independent simulator; ground truth from it): the robot stands until it starts to
// walk ~2.0 s in. The standstill found must end before the ground truth moves and cover most of the stand.
TEST(ImuStandstill, ParkRecordingStandsForItsFirstTwoSeconds) {
  const std::string dir = std::string(LEGSLAM_DATA_DIR) + "/park_sample/";
  io::BagTopics topics;
  topics.imu = "/imu/data";
  std::deque<ImuSample> imu;
  io::MeasurementSink sink;
  sink.on_imu = [&](const ImuSample& s) {
    if (imu.empty() || s.t - imu.front().t < 4.0) imu.push_back(s);
  };
  io::readBag(dir + "park.bag", topics, sink);
  const Trajectory gt = io::readTrajectory(dir + "ground_truth.tum");
  double t_move = 0;  // the first ground-truth pose 1 cm from the start
  for (const StampedPose& p : gt) {
    if ((p.pose.t - gt.front().pose.t).norm() > 0.01) {
      t_move = p.t;
      break;
    }
  }
  ASSERT_GT(t_move - gt.front().t, 1.5);
  const ImuStandstill s = findStandstill(imu, imu.front().t, noise());
  EXPECT_TRUE(s.moved);
  EXPECT_LT(s.end, t_move);
  EXPECT_GT(s.duration(), 0.7 * (t_move - imu.front().t));
  std::printf("[park] stands %.2f s (ground truth moves after %.2f s), gyro bias %.4f %.4f %.4f rad/s\n",
              s.duration(), t_move - imu.front().t, s.mean_gyro.x(), s.mean_gyro.y(), s.mean_gyro.z());
}

}  // namespace
}  // namespace legslam
