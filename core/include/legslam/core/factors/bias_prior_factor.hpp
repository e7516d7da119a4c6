#pragma once
// Prior on a bias block (double[6] = [acc; gyro]): r = S (b - b_prior).
#include <ceres/sized_cost_function.h>

#include "legslam/core/imu/imu_types.hpp"

namespace legslam {

class BiasPriorFactor : public ceres::SizedCostFunction<6, 6> {
 public:
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  BiasPriorFactor(const ImuBias& prior, const Matrix6& sqrt_information);
  /// Diagonal: acc_sigma (m/s^2) on the accelerometer bias, gyro_sigma (rad/s) on the gyroscope bias.
  BiasPriorFactor(const ImuBias& prior, double acc_sigma, double gyro_sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Matrix<double, 6, 1> prior_;
  Matrix6 sqrt_information_;
};

/// Helpers for the bias parameter block layout [acc; gyro].
inline void biasToParams(const ImuBias& b, double* x) {
  for (int k = 0; k < 3; ++k) {
    x[k] = b.acc[k];
    x[3 + k] = b.gyro[k];
  }
}
inline ImuBias biasFromParams(const double* x) {
  ImuBias b;
  b.acc = Eigen::Vector3d(x[0], x[1], x[2]);
  b.gyro = Eigen::Vector3d(x[3], x[4], x[5]);
  return b;
}

}  // namespace legslam
