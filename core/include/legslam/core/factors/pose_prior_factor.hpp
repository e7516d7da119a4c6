#pragma once
// Absolute pose prior on a pose block: r = S * Log(prior^-1 T).
#include <ceres/sized_cost_function.h>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

class PosePriorFactor : public ceres::SizedCostFunction<6, 7> {
 public:
  PosePriorFactor(const Pose3& prior, const Matrix6d& sqrt_information);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Pose3 prior_inv_;
  Matrix6d sqrt_information_;
};

}  // namespace legslam
