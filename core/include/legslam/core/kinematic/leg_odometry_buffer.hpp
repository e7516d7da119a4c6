#pragma once
// Buffer of the gait controller's leg odometry (T_odom_base) with SE(3) interpolation at keyframe stamps.
// Gaps, stale data and resets are detected here so that the kinematic lane can degrade to the baseline.
#include <deque>
#include <optional>

#include "legslam/core/measurements.hpp"

namespace legslam {

struct LegOdometryBufferConfig {
  double time_offset = 0.0;   ///< s, added to leg-odometry stamps to bring them onto the LiDAR/IMU clock
  double max_gap = 0.25;      ///< s, largest gap between two samples that is still interpolated across
  double max_age = 60.0;      ///< s, samples older than the newest minus this are dropped
  double reset_jump = 1.0;    ///< m, a jump larger than this between consecutive samples is a reset
};

/// Why an interpolation failed (reported in diagnostics).
enum class LegOdometryLookup { kOk, kEmpty, kBeforeFirst, kAfterLast, kGap };

class LegOdometryBuffer {
 public:
  explicit LegOdometryBuffer(const LegOdometryBufferConfig& config = {}) : config_(config) {}

  /// Adds a sample; non-increasing stamps are ignored and counted, resets start a new segment.
  void add(const LegOdometry& odom);

  /// T_odom_base at time t, linear in translation and slerp in rotation between the two bracketing samples.
  std::optional<Pose3> interpolate(double t, LegOdometryLookup* why = nullptr) const;

  /// Newest (offset-corrected) sample time, or -inf when empty.
  double newestTime() const;
  size_t size() const { return samples_.size(); }
  size_t outOfOrder() const { return out_of_order_; }
  size_t resets() const { return resets_; }
  /// Segment id of the sample bracketing t: changes after every detected reset, so a caller can tell
  /// that two stamps lie in different odometry frames.
  int segmentAt(double t) const;
  /// Accumulated variance (diagonal of the message covariance, ROS order x y z rx ry rz) interpolated at t,
  /// when the samples around t carry one. Odometry whose covariance grows with the path (legslam's FK
  /// odometry) gives the variance of a relative step as the difference of two such values.
  std::optional<Eigen::Matrix<double, 6, 1>> varianceAt(double t) const;

 private:
  struct Sample {
    double t;
    Pose3 pose;
    int segment;
    Eigen::Matrix<double, 6, 1> variance;  ///< NaN when the message had no covariance
  };
  LegOdometryBufferConfig config_;
  std::deque<Sample> samples_;
  int segment_ = 0;
  size_t out_of_order_ = 0;
  size_t resets_ = 0;
};

}  // namespace legslam
