#include "legslam/core/estimator/imu_buffer.hpp"

#include <algorithm>

namespace legslam {

void ImuBuffer::add(const ImuSample& s) {
  if (!samples_.empty() && s.t <= samples_.back().t) {
    ++out_of_order_;
    return;
  }
  samples_.push_back(s);
}

void ImuBuffer::dropBefore(double t) {
  while (samples_.size() > 1 && samples_[1].t <= t) samples_.pop_front();
}

void ImuBuffer::forEachInterval(
    double t0, double t1,
    const std::function<void(const Eigen::Vector3d&, const Eigen::Vector3d&, double)>& f) const {
  if (samples_.empty() || t1 <= t0) return;
  // Index of the last sample at or before t0 (or the first sample).
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t0,
                             [](double value, const ImuSample& s) { return value < s.t; });
  size_t i = (it == samples_.begin()) ? 0 : static_cast<size_t>(it - samples_.begin()) - 1;
  double t = t0;
  while (t < t1) {
    const double next = (i + 1 < samples_.size()) ? std::min(samples_[i + 1].t, t1) : t1;
    const double dt = next - t;
    if (dt > 0) f(samples_[i].acc, samples_[i].gyro, dt);
    t = next;
    if (i + 1 < samples_.size() && samples_[i + 1].t <= t) ++i;
  }
}

double ImuBuffer::maxGap(double t0, double t1) const {
  if (samples_.empty()) return t1 - t0;
  double gap = 0.0;
  double prev = t0;
  for (const ImuSample& s : samples_) {
    if (s.t <= t0) continue;
    if (s.t >= t1) break;
    gap = std::max(gap, s.t - prev);
    prev = s.t;
  }
  return std::max(gap, t1 - prev);
}

double ImuBuffer::uncoveredTime(double t0, double t1, double max_gap) const {
  if (samples_.empty()) return std::max(0.0, t1 - t0);
  double uncovered = 0.0;
  const auto overlap = [&](double a, double b) { return std::max(0.0, std::min(b, t1) - std::max(a, t0)); };
  for (size_t i = 1; i < samples_.size() && samples_[i - 1].t < t1; ++i) {
    if (samples_[i].t <= t0) continue;
    if (samples_[i].t - samples_[i - 1].t > max_gap) uncovered += overlap(samples_[i - 1].t, samples_[i].t);
  }
  uncovered += overlap(samples_.back().t, t1);  // past the newest sample
  return uncovered;
}

std::vector<ImuState> propagateImu(const ImuBuffer& buffer, const ImuState& state, double t0,
                                   const std::vector<double>& times, const Eigen::Vector3d& acc_bias,
                                   const Eigen::Vector3d& gyro_bias, const Eigen::Vector3d& gravity) {
  std::vector<ImuState> out;
  out.reserve(times.size());
  ImuState s = state;
  double t = t0;
  for (double target : times) {
    buffer.forEachInterval(t, target, [&](const Eigen::Vector3d& acc, const Eigen::Vector3d& gyro, double dt) {
      const Eigen::Quaterniond dq = so3::expQ((gyro - gyro_bias) * dt);
      const Eigen::Quaterniond q_mid = s.pose.q * so3::expQ(0.5 * (gyro - gyro_bias) * dt);
      const Eigen::Vector3d a_world = q_mid * (acc - acc_bias) + gravity;
      s.pose.t += s.velocity * dt + 0.5 * a_world * dt * dt;
      s.velocity += a_world * dt;
      s.pose.q = (s.pose.q * dq).normalized();
    });
    t = std::max(t, target);
    out.push_back(s);
  }
  return out;
}

}  // namespace legslam
