#pragma once
// Prior on a velocity block (double[3], world frame): r = S (v - v_prior).
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

namespace legslam {

class VelocityPriorFactor : public ceres::SizedCostFunction<3, 3> {
 public:
  VelocityPriorFactor(const Eigen::Vector3d& prior, const Eigen::Matrix3d& sqrt_information);
  /// Isotropic: sigma in m/s on each axis.
  VelocityPriorFactor(const Eigen::Vector3d& prior, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d prior_;
  Eigen::Matrix3d sqrt_information_;
};

}  // namespace legslam
