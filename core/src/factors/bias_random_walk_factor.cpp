#include "legslam/core/factors/bias_random_walk_factor.hpp"

#include <algorithm>
#include <cmath>

namespace legslam {

BiasRandomWalkFactor::BiasRandomWalkFactor(const ImuNoiseParams& params, double dt) {
  const double sqrt_dt = std::sqrt(std::max(dt, 1e-6));  // dt ~ 0: a stiff b_i = b_j, not a division by 0
  inv_sigmas_.head<3>().setConstant(1.0 / (params.acc_bias_walk * sqrt_dt));
  inv_sigmas_.tail<3>().setConstant(1.0 / (params.gyro_bias_walk * sqrt_dt));
}

bool BiasRandomWalkFactor::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using Jacobian = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;
  const Eigen::Map<const Vector6> bi(parameters[0]), bj(parameters[1]);
  Eigen::Map<Vector6>{residuals} = inv_sigmas_.asDiagonal() * (bj - bi);
  if (jacobians && jacobians[0]) Eigen::Map<Jacobian>{jacobians[0]} = -Jacobian(inv_sigmas_.asDiagonal());
  if (jacobians && jacobians[1]) Eigen::Map<Jacobian>{jacobians[1]} = Jacobian(inv_sigmas_.asDiagonal());
  return true;
}

}  // namespace legslam
