#include "legslam/core/kinematic/leg_odometry_buffer.hpp"

#include <algorithm>
#include <limits>

namespace legslam {

void LegOdometryBuffer::add(const LegOdometry& odom) {
  const double t = odom.t + config_.time_offset;
  if (!samples_.empty()) {
    const Sample& last = samples_.back();
    if (t <= last.t) {
      ++out_of_order_;
      return;
    }
    if ((odom.pose.t - last.pose.t).norm() > config_.reset_jump) {
      ++segment_;
      ++resets_;
    }
  }
  Eigen::Matrix<double, 6, 1> variance;
  if (odom.covariance) variance = odom.covariance->diagonal();
  else variance.setConstant(std::numeric_limits<double>::quiet_NaN());
  samples_.push_back({t, odom.pose, segment_, variance});
  while (!samples_.empty() && samples_.front().t < t - config_.max_age) samples_.pop_front();
}

std::optional<Pose3> LegOdometryBuffer::interpolate(double t, LegOdometryLookup* why) const {
  auto fail = [&](LegOdometryLookup reason) -> std::optional<Pose3> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (samples_.empty()) return fail(LegOdometryLookup::kEmpty);
  if (t < samples_.front().t) return fail(LegOdometryLookup::kBeforeFirst);
  if (t > samples_.back().t) return fail(LegOdometryLookup::kAfterLast);
  auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                             [](const Sample& s, double value) { return s.t < value; });
  if (it == samples_.begin()) {
    if (why) *why = LegOdometryLookup::kOk;
    return it->pose;
  }
  const Sample& b = *it;
  const Sample& a = *(it - 1);
  if (b.t - a.t > config_.max_gap || a.segment != b.segment) return fail(LegOdometryLookup::kGap);
  if (why) *why = LegOdometryLookup::kOk;
  return legslam::interpolate(a.pose, b.pose, (t - a.t) / (b.t - a.t));
}

std::optional<Eigen::Matrix<double, 6, 1>> LegOdometryBuffer::varianceAt(double t) const {
  if (samples_.empty() || t < samples_.front().t || t > samples_.back().t) return std::nullopt;
  auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                             [](const Sample& s, double value) { return s.t < value; });
  if (it == samples_.begin()) {
    if (!it->variance.allFinite()) return std::nullopt;
    return it->variance;
  }
  const Sample& b = *it;
  const Sample& a = *(it - 1);
  if (!a.variance.allFinite() || !b.variance.allFinite()) return std::nullopt;
  const double s = (t - a.t) / (b.t - a.t);
  return Eigen::Matrix<double, 6, 1>((1.0 - s) * a.variance + s * b.variance);
}

double LegOdometryBuffer::newestTime() const {
  return samples_.empty() ? -std::numeric_limits<double>::infinity() : samples_.back().t;
}

int LegOdometryBuffer::segmentAt(double t) const {
  if (samples_.empty()) return -1;
  auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                             [](const Sample& s, double value) { return s.t < value; });
  if (it == samples_.end()) return samples_.back().segment;
  return it->segment;
}

}  // namespace legslam
