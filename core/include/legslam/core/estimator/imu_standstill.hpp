#pragma once
// Standstill at the start of a run: the stretch over which the IMU is at rest, so that the initial attitude
// comes from gravity averaged over all of it and the gyro bias from the mean angular rate (a legged robot
// usually stands for a second or two before it walks). On the park recording a 0.1 s window left the initial
// tilt 0.4 deg off and an unestimated 0.0023 rad/s yaw-rate bias turned into 0.44 deg of yaw by the first
// keyframe, the largest part of the run's end error.
#include <deque>

#include "legslam/core/imu/imu_types.hpp"
#include "legslam/core/measurements.hpp"

namespace legslam {

struct ImuStandstill {
  double begin = 0, end = 0;  ///< the samples in [begin, end] show the IMU at rest
  Eigen::Vector3d mean_acc{Eigen::Vector3d::Zero()}, mean_gyro{Eigen::Vector3d::Zero()};
  size_t samples = 0;
  bool moved = false;  ///< motion was seen after `end`: the standstill is over
  double duration() const { return end - begin; }
};

/// The longest stretch from t_begin on over which the IMU is at rest: consecutive blocks of block_s whose
/// gyro and accelerometer spread stay within a few times the white noise the densities give (with floors of
/// 0.01 rad/s and 0.05 m/s^2 for an IMU on a humming robot) and whose mean specific force and rate stay within
/// a few of their sigmas of the first block's (a gentle start moves the mean before it spreads a block); the
/// block before the first moving one is left out. samples 0 with moved: moving from the start; samples 0
/// without: too few samples yet to tell.
ImuStandstill findStandstill(const std::deque<ImuSample>& samples, double t_begin, const ImuNoiseParams& noise,
                             double block_s = 0.2);

}  // namespace legslam
