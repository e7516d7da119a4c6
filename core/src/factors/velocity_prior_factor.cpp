#include "legslam/core/factors/velocity_prior_factor.hpp"

namespace legslam {

VelocityPriorFactor::VelocityPriorFactor(const Eigen::Vector3d& prior, const Eigen::Matrix3d& sqrt_information)
    : prior_(prior), sqrt_information_(sqrt_information) {}

VelocityPriorFactor::VelocityPriorFactor(const Eigen::Vector3d& prior, double sigma)
    : VelocityPriorFactor(prior, Eigen::Matrix3d::Identity() / sigma) {}

bool VelocityPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> v(parameters[0]);
  Eigen::Map<Eigen::Vector3d>{residuals} = sqrt_information_ * (v - prior_);
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{jacobians[0]} = sqrt_information_;
  }
  return true;
}

}  // namespace legslam
