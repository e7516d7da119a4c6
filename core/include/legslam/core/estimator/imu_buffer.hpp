#pragma once
// Time-ordered IMU samples with the two walks the estimator needs: piecewise-constant intervals between two
// times (fed to preintegration) and strapdown propagation of a navigation state (deskew, initial guesses).
#include <deque>
#include <functional>

#include "legslam/core/measurements.hpp"

namespace legslam {

class ImuBuffer {
 public:
  /// Adds a sample; stamps that do not increase are dropped and counted.
  void add(const ImuSample& s);
  /// Drops samples that end before t (the sample covering t is kept).
  void dropBefore(double t);

  bool empty() const { return samples_.empty(); }
  double newestTime() const { return samples_.empty() ? -1e300 : samples_.back().t; }
  double oldestTime() const { return samples_.empty() ? 1e300 : samples_.front().t; }
  size_t outOfOrder() const { return out_of_order_; }
  size_t size() const { return samples_.size(); }
  const std::deque<ImuSample>& samples() const { return samples_; }

  /// Calls f(acc, gyro, dt) for each piece of [t0, t1]; a sample holds until the next one.
  /// Before the first sample the first one is used, after the last one the last is held.
  void forEachInterval(double t0, double t1,
                       const std::function<void(const Eigen::Vector3d&, const Eigen::Vector3d&, double)>& f) const;

  /// Largest gap between consecutive samples inside [t0, t1] (and to the interval's ends).
  double maxGap(double t0, double t1) const;
  /// How much of [t0, t1] lies in gaps longer than max_gap between consecutive samples (or after the newest
  /// sample): the time over which motion is extrapolated from a held sample. A short interval inside a long
  /// gap counts whole, though no gap lies inside it.
  double uncoveredTime(double t0, double t1, double max_gap) const;

 private:
  std::deque<ImuSample> samples_;
  size_t out_of_order_ = 0;
};

/// Strapdown state of the IMU: T_world_imu and world velocity.
struct ImuState {
  Pose3 pose;
  Eigen::Vector3d velocity{Eigen::Vector3d::Zero()};
};

/// Propagates `state` (valid at t0) through the buffer to each of the increasing `times` (all >= t0), with the
/// given biases and gravity vector (world, e.g. (0, 0, -9.81)). Midpoint integration per piece.
std::vector<ImuState> propagateImu(const ImuBuffer& buffer, const ImuState& state, double t0,
                                   const std::vector<double>& times, const Eigen::Vector3d& acc_bias,
                                   const Eigen::Vector3d& gyro_bias, const Eigen::Vector3d& gravity);

}  // namespace legslam
