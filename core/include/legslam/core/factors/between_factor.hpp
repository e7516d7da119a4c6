#pragma once
// Relative pose factor between two pose blocks (T_world_base): r = S * Log(Z^-1 Ti^-1 Tj), full SE(3)
// Log, S the square-root information ([rot; trans] order, S^T S = information).
#include <ceres/sized_cost_function.h>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

class BetweenFactor : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  BetweenFactor(const Pose3& Z, const Matrix6d& sqrt_information);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const Pose3& measurement() const { return Z_; }

 private:
  Pose3 Z_;
  Pose3 Z_inv_;
  Matrix6d sqrt_information_;
};

}  // namespace legslam
