#include "legslam/core/factors/between_factor.hpp"

#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/se3_jacobians.hpp"

namespace legslam {

BetweenFactor::BetweenFactor(const Pose3& Z, const Matrix6d& sqrt_information)
    : Z_(Z), Z_inv_(Z.inverse()), sqrt_information_(sqrt_information) {}

bool BetweenFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Pose3 Ti = poseFromParams(parameters[0]);
  const Pose3 Tj = poseFromParams(parameters[1]);
  const Pose3 Tij = Ti.inverse() * Tj;
  const Vector6d e = Pose3::log(Z_inv_ * Tij);
  Eigen::Map<Vector6d>{residuals} = sqrt_information_ * e;
  if (!jacobians) return true;
  // Ti <- Ti Exp(d): Log(E Exp(-Ad(Tij^-1) d)); Tj <- Tj Exp(d): Log(E Exp(d)).
  const Matrix6d SJr_inv = sqrt_information_ * se3RightJacobianInverse(e);
  if (jacobians[0]) setPoseJacobian<6>(-SJr_inv * adjoint(Tij.inverse()), jacobians[0]);
  if (jacobians[1]) setPoseJacobian<6>(SJr_inv, jacobians[1]);
  return true;
}

}  // namespace legslam
