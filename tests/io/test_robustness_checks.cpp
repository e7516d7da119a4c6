// Boundary checks of the run: IMU units and gaps (imu_checks.hpp), glitched stamps (stamp_guard.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "legslam/core/error.hpp"
#include "legslam/io/imu_checks.hpp"
#include "legslam/io/stamp_guard.hpp"

using namespace legslam;
using namespace legslam::io;

namespace {

#define EXPECT_HAS(haystack, needle) EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

/// 500 Hz samples of a walking robot: gravity plus 2 Hz bounce and sway, turning rates up to about 1 rad/s.
std::vector<ImuSample> walkingImu(double seconds, double acc_scale = 1.0, double gyro_scale = 1.0) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<ImuSample> out;
  for (int i = 0; i < static_cast<int>(seconds * 500); ++i) {
    ImuSample s;
    s.t = 100.0 + i / 500.0;
    const double ph = 2 * M_PI * 2.0 * (s.t - 100.0);
    s.acc = Eigen::Vector3d(0.8 * std::sin(ph) + noise(rng), 0.5 * std::cos(ph) + noise(rng),
                            9.81 + 1.5 * std::sin(2 * ph) + noise(rng)) * acc_scale;
    s.gyro = Eigen::Vector3d(0.3 * std::sin(ph), 0.2 * std::cos(ph), 0.9 * std::sin(0.5 * ph)) * gyro_scale;
    out.push_back(s);
  }
  return out;
}

std::string errorOf(const std::vector<ImuSample>& samples, ImuUnitCheck& check) {
  try {
    for (const ImuSample& s : samples) check.add(s);
    check.finish();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ImuUnitCheck, MetresPerSecondSquaredAndRadiansPerSecondPass) {
  ImuUnitCheck check("/imu/data");
  EXPECT_EQ(errorOf(walkingImu(3.0), check), "");
  EXPECT_TRUE(check.warnings().empty());
  EXPECT_NEAR(check.accMeanNorm(), 9.81, 0.05);
  EXPECT_LT(check.maxGyroNorm(), 1.0);
  EXPECT_EQ(check.gaps(), 0u);
}

TEST(ImuUnitCheck, AccelerometerInGIsAnErrorAfterTheFirstSecond) {
  ImuUnitCheck check("/imu/data");
  const auto samples = walkingImu(3.0, 1.0 / 9.80665);
  size_t delivered = 0;
  std::string message;
  try {
    for (const ImuSample& s : samples) {
      check.add(s);
      ++delivered;
    }
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_HAS(message, "topic /imu/data: accelerometer looks like g, expected m/s^2");
  EXPECT_HAS(message, "1.00");  // the measured mean, in g
  // Judged as soon as the first second is over (samples at 0 .. 1.000 s), not at the end of the bag.
  EXPECT_EQ(delivered, 501u);
}

TEST(ImuUnitCheck, ShortStreamInGIsJudgedAtFinish) {
  ImuUnitCheck check("/imu");
  EXPECT_HAS(errorOf(walkingImu(0.3, 1.0 / 9.81), check), "accelerometer looks like g");
}

TEST(ImuUnitCheck, OddAccelerometerScaleIsAWarning) {
  ImuUnitCheck check("/imu");
  EXPECT_EQ(errorOf(walkingImu(2.0, 0.5), check), "");  // 4.9 m/s^2: neither g nor m/s^2
  ASSERT_EQ(check.warnings().size(), 1u);
  EXPECT_HAS(check.warnings()[0], "mean specific force 4.9");
  EXPECT_HAS(check.warnings()[0], "expected about 9.81");
}

TEST(ImuUnitCheck, GyroscopeInDegreesPerSecondIsOneWarning) {
  ImuUnitCheck check("/imu/data");
  EXPECT_EQ(errorOf(walkingImu(3.0, 1.0, 180.0 / M_PI), check), "");
  ASSERT_EQ(check.warnings().size(), 1u);
  EXPECT_HAS(check.warnings()[0], "topic /imu/data: gyroscope reads");
  EXPECT_HAS(check.warnings()[0], "is it in deg/s? expected rad/s");
  EXPECT_NEAR(check.maxGyroNorm(), 0.9 * 180.0 / M_PI, 5.0);
}

TEST(ImuUnitCheck, GapsAreCountedAndTheLargestNamed) {
  auto samples = walkingImu(6.0);
  std::vector<ImuSample> gappy;
  for (const ImuSample& s : samples) {
    const double t = s.t - 100.0;
    if ((t > 1.0 && t < 1.05) || (t > 2.0 && t < 2.2) || (t > 4.0 && t < 4.5)) continue;
    gappy.push_back(s);
  }
  ImuUnitCheckConfig config;
  config.max_gap_s = 0.1;
  ImuUnitCheck check("/imu", config);
  EXPECT_EQ(errorOf(gappy, check), "");
  EXPECT_EQ(check.gaps(), 2u);  // the 0.05 s hole is below max_gap
  EXPECT_NEAR(check.largestGap(), 0.5, 0.0041);  // 0.5 s removed, +- one sample period each side
  ASSERT_EQ(check.warnings().size(), 1u);
  EXPECT_HAS(check.warnings()[0], "2 IMU gap(s) longer than 0.100 s, the largest 0.50");
  EXPECT_HAS(check.warnings()[0], "after t=104.00");
}

TEST(ImuUnitCheck, NonFiniteSamplesAreNotJudged) {
  auto samples = walkingImu(2.0);
  for (size_t i = 0; i < samples.size(); i += 7) samples[i].acc.z() = std::nan("");
  ImuUnitCheck check("/imu");
  EXPECT_EQ(errorOf(samples, check), "");
  EXPECT_NEAR(check.accMeanNorm(), 9.81, 0.05);
  EXPECT_TRUE(check.warnings().empty());
}

namespace {

/// Runs stamps through a guard; returns the delivered stamps.
std::vector<double> guarded(const std::vector<double>& stamps, StampJumpGuard<double>& guard) {
  std::vector<double> out;
  const auto deliver = [&](const double& t) { out.push_back(t); };
  for (double t : stamps) guard.push(t, t, deliver);
  guard.flush(deliver);
  return out;
}

}  // namespace

TEST(StampJumpGuard, SingleLeapIsDropped) {
  StampJumpGuard<double> guard("/imu", 1.0);
  EXPECT_EQ(guarded({1.0, 1.1, 101.2, 1.2, 1.3}, guard), (std::vector<double>{1.0, 1.1, 1.2, 1.3}));
  EXPECT_EQ(guard.dropped(), 1u);
  EXPECT_HAS(guard.warning(), "topic /imu: 1 message(s) with a stamp leaping more than 1.0 s ahead (first at t=101.200)");
}

TEST(StampJumpGuard, ConfirmedJumpIsAGapAndKept) {
  StampJumpGuard<double> guard("/imu", 1.0);
  EXPECT_EQ(guarded({1.0, 1.1, 3.1, 3.2, 3.3}, guard), (std::vector<double>{1.0, 1.1, 3.1, 3.2, 3.3}));
  EXPECT_EQ(guard.dropped(), 0u);
  EXPECT_EQ(guard.warning(), "");
}

TEST(StampJumpGuard, LeapAtTheEndIsDelivered) {
  StampJumpGuard<double> guard("/scan", 1.0);
  EXPECT_EQ(guarded({1.0, 1.1, 50.0}, guard), (std::vector<double>{1.0, 1.1, 50.0}));
  EXPECT_EQ(guard.dropped(), 0u);
}

TEST(StampJumpGuard, BackwardStampsAndSmallStepsPassUnchanged) {
  // Going back is the estimator's business (counted there as out of order); small steps are normal.
  StampJumpGuard<double> guard("/imu", 1.0);
  const std::vector<double> in = {1.0, 1.5, 1.4, 2.3, 3.2, 3.2, 4.1};
  EXPECT_EQ(guarded(in, guard), in);
  EXPECT_EQ(guard.dropped(), 0u);
}

TEST(StampJumpGuard, TwoLeapsInARowKeepTheSecondOnlyIfConfirmed) {
  StampJumpGuard<double> guard("/imu", 1.0);
  // 50 is contradicted by 1.2; 80 is confirmed by 80.1.
  EXPECT_EQ(guarded({1.0, 1.1, 50.0, 1.2, 80.0, 80.1}, guard), (std::vector<double>{1.0, 1.1, 1.2, 80.0, 80.1}));
  EXPECT_EQ(guard.dropped(), 1u);
}
