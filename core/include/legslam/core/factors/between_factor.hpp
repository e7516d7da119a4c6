#pragma once
// Relative pose factor between two pose blocks (T_world_base): r = S * Log(Z^-1 Ti^-1 Tj), full SE(3)
// Log, S the square-root information ([rot; trans] order, S^T S = information).
#include <ceres/sized_cost_function.h>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

/// r = S Log(Z_inv Ti^-1 Tj) from two pose parameter blocks, with the Jacobians on Ti and Tj where asked
/// (either may be null). Returns Ti^-1 Tj and, when a Jacobian was asked or `need_sjr`, S Jr^-1(Log(...)),
/// which a factor with more blocks needs for theirs (zero otherwise: a residual-only evaluation skips it).
/// Shared by BetweenFactor and ClimbingBetweenFactor.
struct BetweenTerms {
  Pose3 Tij;
  Matrix6d SJr_inv = Matrix6d::Zero();
};
BetweenTerms evaluateBetween(const Pose3& Z_inv, const Matrix6d& sqrt_information, const double* Ti_params,
                             const double* Tj_params, double* residuals, double* jacobian_i, double* jacobian_j,
                             bool need_sjr = false);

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
