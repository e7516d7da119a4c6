#pragma once
// Bias random walk between consecutive bias blocks (double[6] = [acc; gyro]):
//   r = diag(1 / (sigma_walk * sqrt(dt))) (b_j - b_i),
// with sigma_walk the continuous random-walk densities of ImuNoiseParams.
#include <ceres/sized_cost_function.h>

#include "legslam/core/imu/imu_types.hpp"

namespace legslam {

class BiasRandomWalkFactor : public ceres::SizedCostFunction<6, 6, 6> {
 public:
  /// dt: time between the two bias states, s (values below 1e-6 s count as 1e-6 s).
  BiasRandomWalkFactor(const ImuNoiseParams& params, double dt);
  BiasRandomWalkFactor(double dt, const ImuNoiseParams& params) : BiasRandomWalkFactor(params, dt) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Matrix<double, 6, 1> inv_sigmas_;
};

}  // namespace legslam
