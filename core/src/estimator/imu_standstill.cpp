#include "legslam/core/estimator/imu_standstill.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace legslam {

namespace {

struct Moments {
  Eigen::Vector3d sum_acc{Eigen::Vector3d::Zero()}, sum_gyro{Eigen::Vector3d::Zero()};
  Eigen::Vector3d sq_acc{Eigen::Vector3d::Zero()}, sq_gyro{Eigen::Vector3d::Zero()};
  size_t n = 0;
  void add(const ImuSample& s) {
    sum_acc += s.acc, sum_gyro += s.gyro;
    sq_acc += s.acc.cwiseAbs2(), sq_gyro += s.gyro.cwiseAbs2();
    ++n;
  }
  void add(const Moments& o) {
    sum_acc += o.sum_acc, sum_gyro += o.sum_gyro, sq_acc += o.sq_acc, sq_gyro += o.sq_gyro, n += o.n;
  }
  Eigen::Vector3d meanAcc() const { return sum_acc / static_cast<double>(n); }
  Eigen::Vector3d meanGyro() const { return sum_gyro / static_cast<double>(n); }
  double spreadAcc() const { return (sq_acc / n - meanAcc().cwiseAbs2()).cwiseMax(0.0).cwiseSqrt().maxCoeff(); }
  double spreadGyro() const { return (sq_gyro / n - meanGyro().cwiseAbs2()).cwiseMax(0.0).cwiseSqrt().maxCoeff(); }
};

}  // namespace

ImuStandstill findStandstill(const std::deque<ImuSample>& samples, double t_begin, const ImuNoiseParams& noise,
                             double block_s) {
  ImuStandstill out;
  std::vector<double> dts;
  for (size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].t > t_begin) dts.push_back(samples[i].t - samples[i - 1].t);
  }
  if (dts.size() < 10) return out;
  std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
  const double rate = 1.0 / std::max(dts[dts.size() / 2], 1e-6);
  // White noise of one sample from the densities; a block at rest spreads by about that.
  const double gyro_limit = std::max(4.0 * noise.gyro_noise * std::sqrt(rate), 0.01);
  const double acc_limit = std::max(4.0 * noise.acc_noise * std::sqrt(rate), 0.05);
  // A gentle start (a robot easing into its gait) barely spreads a block but moves its mean: the block means
  // must stay within a few of their own sigmas of the first block's.
  const double per_block = std::sqrt(std::max(1.0, rate * block_s));
  const double gyro_mean_limit = std::max(5.0 * noise.gyro_noise * std::sqrt(rate) / per_block, 0.005);
  const double acc_mean_limit = std::max(5.0 * noise.acc_noise * std::sqrt(rate) / per_block, 0.05);
  Moments total, block, previous;
  double block_begin = t_begin, last = t_begin, first = t_begin, previous_end = t_begin;
  Eigen::Vector3d first_acc = Eigen::Vector3d::Zero(), first_gyro = Eigen::Vector3d::Zero();
  for (const ImuSample& s : samples) {
    if (s.t < t_begin) continue;
    if (s.t - block_begin >= block_s && block.n >= 3) {
      const bool first_block = previous.n == 0 && total.n == 0;
      const bool at_rest = block.spreadGyro() <= gyro_limit && block.spreadAcc() <= acc_limit &&
                           (first_block || ((block.meanAcc() - first_acc).norm() <= acc_mean_limit &&
                                            (block.meanGyro() - first_gyro).norm() <= gyro_mean_limit));
      if (!at_rest) {
        out.moved = true;
        break;
      }
      if (first_block) first_acc = block.meanAcc(), first_gyro = block.meanGyro();
      // The block before the newest joins the standstill: the newest may already hold the first motion.
      if (previous.n > 0) {
        total.add(previous);
        out.end = previous_end;
      }
      previous = block;
      previous_end = last;
      block = Moments{};
    }
    if (block.n == 0) {
      block_begin = s.t;
      if (total.n == 0 && previous.n == 0) first = s.t;
    }
    block.add(s);
    last = s.t;
  }
  if (total.n == 0) {
    ImuStandstill none;
    none.moved = out.moved;
    return none;
  }
  out.begin = first;
  out.mean_acc = total.meanAcc();
  out.mean_gyro = total.meanGyro();
  out.samples = total.n;
  return out;
}

}  // namespace legslam
