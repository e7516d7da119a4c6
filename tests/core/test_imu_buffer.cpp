// IMU buffer: interval walk and strapdown propagation against an analytic motion.
#include <gtest/gtest.h>

#include "legslam/core/estimator/imu_buffer.hpp"

namespace legslam {
namespace {

TEST(ImuBuffer, IntervalsCoverTheRequestedSpanExactly) {
  ImuBuffer buf;
  for (int i = 0; i < 100; ++i) {
    ImuSample s;
    s.t = 0.01 * i;
    s.acc = Eigen::Vector3d(i, 0, 0);
    buf.add(s);
  }
  double total = 0, weighted = 0;
  buf.forEachInterval(0.105, 0.2, [&](const Eigen::Vector3d& a, const Eigen::Vector3d&, double dt) {
    total += dt;
    weighted += a.x() * dt;
  });
  EXPECT_NEAR(total, 0.095, 1e-12);
  // sample 10 holds over [0.105, 0.11), then 11..19 each 0.01
  EXPECT_NEAR(weighted, 10 * 0.005 + (11 + 12 + 13 + 14 + 15 + 16 + 17 + 18 + 19) * 0.01, 1e-9);
  EXPECT_NEAR(buf.maxGap(0.1, 0.2), 0.01, 1e-12);
}

TEST(ImuBuffer, UncoveredTimeCountsTheGapsAnIntervalLiesIn) {
  ImuBuffer buf;
  for (double t : {0.0, 0.01, 0.02, 0.03, 2.03, 2.04, 2.05}) {  // 2 s without samples after 0.03
    ImuSample s;
    s.t = t;
    buf.add(s);
  }
  EXPECT_DOUBLE_EQ(buf.uncoveredTime(0.0, 0.03, 0.1), 0.0);
  // A scan interval of 0.1 s inside the gap has no gap inside it (maxGap), but lies wholly in one.
  EXPECT_NEAR(buf.maxGap(1.0, 1.1), 0.1, 1e-12);
  EXPECT_NEAR(buf.uncoveredTime(1.0, 1.1, 0.1), 0.1, 1e-12);
  EXPECT_NEAR(buf.uncoveredTime(0.0, 3.0, 0.1), 2.0 + (3.0 - 2.05), 1e-9);  // the gap and past the newest
  EXPECT_NEAR(buf.uncoveredTime(2.0, 2.05, 0.1), 0.03, 1e-9);
  EXPECT_DOUBLE_EQ(buf.uncoveredTime(1.0, 1.1, 5.0), 0.0);  // not a gap at that tolerance
  EXPECT_DOUBLE_EQ(ImuBuffer().uncoveredTime(1.0, 1.5, 0.1), 0.5);
}

TEST(ImuBuffer, PropagationFollowsConstantRotationAndAcceleration) {
  // Body spins about z at 0.5 rad/s while accelerating at 1 m/s^2 along world x: the IMU measures the
  // world acceleration minus gravity rotated into the body.
  const Eigen::Vector3d g(0, 0, -9.81), a_world(1.0, 0, 0);
  const double w = 0.5;
  ImuBuffer buf;
  const double dt = 0.002;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i * dt;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(w * (t + dt / 2), Eigen::Vector3d::UnitZ()));
    ImuSample s;
    s.t = t;
    s.gyro = Eigen::Vector3d(0, 0, w);
    s.acc = q.conjugate() * (a_world - g);  // midpoint attitude of the piece this sample covers
    buf.add(s);
  }
  ImuState s0;
  auto states = propagateImu(buf, s0, 0.0, {1.0, 2.0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), g);
  ASSERT_EQ(states.size(), 2u);
  EXPECT_NEAR(states[1].pose.t.x(), 0.5 * 1.0 * 4.0, 1e-6);
  EXPECT_NEAR(states[1].pose.t.z(), 0.0, 1e-6);
  EXPECT_NEAR(states[1].velocity.x(), 2.0, 1e-6);
  EXPECT_NEAR(yawOf(states[1].pose.q), 1.0, 1e-9);
}

}  // namespace
}  // namespace legslam
