#include "legslam/io/imu_checks.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "legslam/core/error.hpp"

namespace legslam::io {

namespace {
std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}
}  // namespace

ImuUnitCheck::ImuUnitCheck(std::string topic, const ImuUnitCheckConfig& config)
    : topic_(std::move(topic)), config_(config), acc_mean_norm_(std::numeric_limits<double>::quiet_NaN()) {}

void ImuUnitCheck::add(const ImuSample& s) {
  if (!s.acc.allFinite() || !s.gyro.allFinite()) return;  // the reader drops these; never judge on them
  if (has_prev_ && s.t - prev_t_ > config_.max_gap_s) {
    ++gaps_;
    if (s.t - prev_t_ > largest_gap_) {
      largest_gap_ = s.t - prev_t_;
      largest_gap_t_ = prev_t_;
    }
  }
  if (!has_prev_ || s.t > prev_t_) prev_t_ = s.t;
  has_prev_ = true;
  const double w = s.gyro.norm();
  if (w > max_gyro_) max_gyro_ = w;
  if (!gyro_reported_ && w > config_.max_gyro_rad_s) {
    gyro_reported_ = true;
    warnings_.push_back("topic " + topic_ + ": gyroscope reads " + fixed(w, 1) + " at t=" + fixed(s.t, 3) +
                        ", implausible in rad/s for a legged robot (limit " + fixed(config_.max_gyro_rad_s, 1) +
                        "): is it in deg/s? expected rad/s");
  }
  if (acc_judged_) return;
  if (acc_count_ == 0) first_t_ = s.t;
  if (s.t - first_t_ > config_.window_s) {
    judgeAccelerometer();
    return;
  }
  acc_sum_ += s.acc;
  ++acc_count_;
}

void ImuUnitCheck::finish() {
  if (!acc_judged_ && acc_count_ > 0) judgeAccelerometer();
  if (gaps_ > 0) {
    warnings_.push_back("topic " + topic_ + ": " + std::to_string(gaps_) + " IMU gap(s) longer than " +
                        fixed(config_.max_gap_s, 3) + " s, the largest " + fixed(largest_gap_, 3) + " s after t=" +
                        fixed(largest_gap_t_, 3) + " (motion across a gap is extrapolated from the last sample)");
  }
}

void ImuUnitCheck::judgeAccelerometer() {
  acc_judged_ = true;
  acc_mean_norm_ = (acc_sum_ / static_cast<double>(acc_count_)).norm();
  const std::string over = " over the first " + fixed(config_.window_s, 1) + " s";
  if (std::abs(acc_mean_norm_ - 1.0) <= config_.g_tolerance) {
    throw Error("topic " + topic_ + ": accelerometer looks like g, expected m/s^2 (mean specific force " +
                fixed(acc_mean_norm_, 3) + over + "; gravity is " + fixed(config_.gravity, 2) + " m/s^2)");
  }
  if (std::abs(acc_mean_norm_ / config_.gravity - 1.0) > config_.acc_tolerance) {
    warnings_.push_back("topic " + topic_ + ": mean specific force " + fixed(acc_mean_norm_, 2) + " m/s^2" + over +
                        ", expected about " + fixed(config_.gravity, 2) + " m/s^2 (accelerometer unit or scale?)");
  }
}

}  // namespace legslam::io
