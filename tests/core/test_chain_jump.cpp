// The IMU slip check's fit (core/kinematic/chain_jump.hpp) on constructed signals: the body bounces with the
// trot, the IMU's height carries a velocity and bias error (a parabola over the window), the odometry's
// contact chain has its per-step errors and, where a foot slips, a jump ramped in over the slip's 0.2 s.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "legslam/core/kinematic/chain_jump.hpp"

namespace legslam {
namespace {

struct Window {
  std::vector<double> t, odometry_z, imu_z;
};

/// 1.1 s at 100 Hz from t0: true height 0.3 m + 1.5 cm bounce at 2 Hz; the IMU off by 2 cm/s and 0.03 m/s^2;
/// the chain with a step error N(0, 4 mm) ramped in every 0.25 s and a jump of `jump` m from `jump_at`.
Window window(double t0, double jump, double jump_at, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> step(0.0, 0.004);
  Window w;
  double steps = 0, next_step = step(rng);
  for (int i = 0; i <= 110; ++i) {
    const double t = t0 + 0.01 * i, u = t - t0;
    const double body = 0.3 + 0.015 * std::sin(2 * M_PI * 2.0 * t);
    const double phase = std::fmod(u, 0.25) / 0.25;
    if (i > 0 && std::fmod(u, 0.25) < 0.01 - 1e-9) {
      steps += next_step;
      next_step = step(rng);
    }
    const double ramp = std::clamp((t - jump_at) / 0.2, 0.0, 1.0);
    w.t.push_back(t);
    w.odometry_z.push_back(body + steps + phase * next_step + jump * ramp * ramp * (3 - 2 * ramp));
    w.imu_z.push_back(body + 0.02 * u + 0.5 * 0.03 * u * u);
  }
  return w;
}

TEST(ChainJump, FindsASlipsJumpAgainstTheImu) {
  // A 2 cm jump over 10.45-10.65 s: found where it is; the sharp step takes ~0.7 of its height (the parabola
  // absorbs part of the ramp), within the chain's step noise.
  double sum = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const Window w = window(10.0, 0.02, 10.45, seed);
    const auto j = fitChainJump(w.t, w.odometry_z, w.imu_z, 10.0, 0.1);
    ASSERT_TRUE(j.has_value());
    EXPECT_NEAR(j->height, 0.015, 0.007) << seed;
    EXPECT_NEAR(j->time, 10.55, 0.15) << seed;
    sum += j->height;
  }
  EXPECT_NEAR(sum / 20, 0.015, 0.002);
}

TEST(ChainJump, TheChainsOwnStepErrorsStayBelowTheDefaultGate) {
  // The default gate (kinematic.slip_imu_gate, 0.01 m) is 2.5 times the per-step error: a few steps of one
  // sign can look like a small slip, but rarely that large (measured: 1 window of 200, 0.0101 m).
  int above = 0;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    const Window w = window(0.0, 0.0, 1e9, seed);
    const auto j = fitChainJump(w.t, w.odometry_z, w.imu_z, 0.0, 0.1);
    ASSERT_TRUE(j.has_value());
    if (std::abs(j->height) > 0.01) ++above;
    EXPECT_LT(std::abs(j->height), 0.015) << seed;
  }
  EXPECT_LE(above, 5);
}

TEST(ChainJump, AJumpIsPlacedOnlyAfterEarliestAndAwayFromTheEnds) {
  const Window w = window(0.0, 0.03, 0.2, 7);
  // The jump lies before `earliest`: the fit may only place a step after it, where there is none.
  const auto late = fitChainJump(w.t, w.odometry_z, w.imu_z, 0.6, 0.1);
  ASSERT_TRUE(late.has_value());
  EXPECT_GT(late->time, 0.6);
  EXPECT_LT(std::abs(late->height), 0.01);
  const auto found = fitChainJump(w.t, w.odometry_z, w.imu_z, 0.0, 0.1);
  ASSERT_TRUE(found.has_value());
  EXPECT_NEAR(found->height, 0.022, 0.007);
  // Too few samples, or no room for a step.
  EXPECT_FALSE(fitChainJump({0, 0.01, 0.02}, {0, 0, 0}, {0, 0, 0}, 0.0, 0.1).has_value());
  EXPECT_FALSE(fitChainJump(w.t, w.odometry_z, w.imu_z, 1.05, 0.1).has_value());
  EXPECT_FALSE(fitChainJump(w.t, w.odometry_z, w.imu_z, 0.0, 0.6).has_value());
}

}  // namespace
}  // namespace legslam
