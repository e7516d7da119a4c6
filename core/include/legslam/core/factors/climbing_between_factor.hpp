#pragma once
// A LiDAR-lane step whose height carries the LiDAR's own slow climb bias c (per metre of horizontal step):
//   r = S * Log(Zc^-1 Ti^-1 Tj),  Zc = (Z.q, Z.t - c |Z.t_xy| e_z),
// c a one-parameter block shared by neighbouring steps (a random walk). A ring elevation bias or a LiDAR
// mounting pitch makes a flat floor look like a shallow cone or ramp, so the measured steps climb by a
// nearly constant fraction of the distance. Without c, a graph whose elevation is held by the legs can only
// reconcile that climb by pitching every LiDAR-lane node (a common pitch leaves the relative rotations
// alone), which tilts the published attitude and misleads the odometry-tilt fit (docs/kinematic_lane.md).
#include <ceres/sized_cost_function.h>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

class ClimbingBetweenFactor : public ceres::SizedCostFunction<6, 7, 7, 1> {
 public:
  ClimbingBetweenFactor(const Pose3& Z, const Matrix6d& sqrt_information);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Pose3 Z_;
  double horizontal_;  ///< |Z.t_xy|, the step's horizontal length in Ti's frame
  Matrix6d sqrt_information_;
};

}  // namespace legslam
