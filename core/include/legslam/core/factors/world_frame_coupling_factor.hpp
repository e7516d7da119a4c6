#pragma once
// Couples two pose blocks of the same instant (LiDAR lane x, kinematic lane y) in the WORLD frame:
//   r = diag(1/sigma) * [Log(Rx^T Ry); t_y - t_x].
// The translation difference is expressed in world axes, so sigma[5] constrains world z directly
// (the body-z variant is BetweenFactor with Z = identity and a diagonal square-root information).
#include <ceres/sized_cost_function.h>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

class WorldFrameCouplingFactor : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  /// sigmas: [rot (rad) x3; world translation (m) x3], all > 0; an infinite one leaves its axis uncoupled
  /// (its residual and Jacobian rows are zero).
  explicit WorldFrameCouplingFactor(const Vector6d& sigmas);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vector6d inv_sigmas_;
};

}  // namespace legslam
