#include "legslam/core/factors/pose_prior_factor.hpp"

#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/se3_jacobians.hpp"

namespace legslam {

PosePriorFactor::PosePriorFactor(const Pose3& prior, const Matrix6d& sqrt_information)
    : prior_inv_(prior.inverse()), sqrt_information_(sqrt_information) {}

bool PosePriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Vector6d e = Pose3::log(prior_inv_ * poseFromParams(parameters[0]));
  Eigen::Map<Vector6d>{residuals} = sqrt_information_ * e;
  if (jacobians && jacobians[0]) setPoseJacobian<6>(sqrt_information_ * se3RightJacobianInverse(e), jacobians[0]);
  return true;
}

}  // namespace legslam
