#pragma once
// Plausibility checks of an IMU stream's units at the io/run boundary: drivers that publish the
// accelerometer in g or the gyroscope in deg/s are common and make every later stage fail quietly.
//
//   accelerometer: the mean specific force over the first `window_s` of data is gravity whatever the robot
//                  does (accelerations average out). |mean| near 1 means g: an error, because nothing sensible
//                  can follow. |mean| far from 9.81 in any other way is a warning (a bad or saturated sensor).
//   gyroscope:     a legged robot does not turn faster than max_gyro_rad_s (10 rad/s = 573 deg/s); a sample
//                  above it is reported once as "looks like deg/s". A warning only: short spikes happen.
//   gaps:          stamps further apart than max_gap_s are counted; one warning names the largest.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "legslam/core/measurements.hpp"

namespace legslam::io {

struct ImuUnitCheckConfig {
  double window_s = 1.0;          ///< s of IMU data whose accelerometer mean is judged
  double gravity = 9.80665;       ///< m/s^2, the expected |mean specific force|
  double g_tolerance = 0.35;      ///< |mean| within 1 +- this (in the sample's own unit) is taken as g
  double acc_tolerance = 0.25;    ///< relative: |mean| outside gravity * (1 +- this) is a warning
  double max_gyro_rad_s = 10.0;   ///< rad/s, a larger |gyro| is reported as probably deg/s
  double max_gap_s = 0.1;         ///< s, consecutive stamps further apart are an IMU gap (as imu.max_gap)
};

/// Streaming check: feed every IMU sample, in time order, then call finish().
class ImuUnitCheck {
 public:
  explicit ImuUnitCheck(std::string topic, const ImuUnitCheckConfig& config = {});

  /// Throws legslam::Error naming the topic as soon as the first window's accelerometer mean looks like g.
  void add(const ImuSample& sample);
  /// Judges a first window shorter than window_s (a short bag), throwing like add(); adds the gap warning.
  void finish();

  const std::vector<std::string>& warnings() const { return warnings_; }
  /// |mean specific force| over the first window (in the data's unit); NaN before it was judged.
  double accMeanNorm() const { return acc_mean_norm_; }
  /// Largest |gyro| seen.
  double maxGyroNorm() const { return max_gyro_; }
  /// Gaps longer than max_gap_s, and the largest one.
  size_t gaps() const { return gaps_; }
  double largestGap() const { return largest_gap_; }

 private:
  void judgeAccelerometer();

  std::string topic_;
  ImuUnitCheckConfig config_;
  Eigen::Vector3d acc_sum_ = Eigen::Vector3d::Zero();
  size_t acc_count_ = 0;
  double first_t_ = 0;
  bool acc_judged_ = false, gyro_reported_ = false;
  double acc_mean_norm_;
  double max_gyro_ = 0;
  bool has_prev_ = false;
  double prev_t_ = 0;
  size_t gaps_ = 0;
  double largest_gap_ = 0, largest_gap_t_ = 0;
  std::vector<std::string> warnings_;
};

}  // namespace legslam::io
