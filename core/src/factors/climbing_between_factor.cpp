#include "legslam/core/factors/climbing_between_factor.hpp"

#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/se3_jacobians.hpp"

namespace legslam {

ClimbingBetweenFactor::ClimbingBetweenFactor(const Pose3& Z, const Matrix6d& sqrt_information)
    : Z_(Z), horizontal_(Z.t.head<2>().norm()), sqrt_information_(sqrt_information) {}

bool ClimbingBetweenFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Pose3 Ti = poseFromParams(parameters[0]);
  const Pose3 Tj = poseFromParams(parameters[1]);
  const double c = parameters[2][0];
  const Pose3 Zc(Z_.q, Z_.t - Eigen::Vector3d(0, 0, c * horizontal_));
  const Pose3 Tij = Ti.inverse() * Tj;
  const Vector6d e = Pose3::log(Zc.inverse() * Tij);
  Eigen::Map<Vector6d>{residuals} = sqrt_information_ * e;
  if (!jacobians) return true;
  const Matrix6d SJr_inv = sqrt_information_ * se3RightJacobianInverse(e);
  if (jacobians[0]) setPoseJacobian<6>(-SJr_inv * adjoint(Tij.inverse()), jacobians[0]);
  if (jacobians[1]) setPoseJacobian<6>(SJr_inv, jacobians[1]);
  if (jacobians[2]) {
    // dc lowers Zc's translation by h dc e_z, which moves M = Zc^-1 Tij by Z.R^T e_z h dc in its parent frame:
    // the right translation perturbation R_M^T Z.R^T e_z h dc = R_ij^T e_z h dc.
    Vector6d dM = Vector6d::Zero();
    dM.tail<3>() = Tij.R().transpose() * Eigen::Vector3d::UnitZ() * horizontal_;
    Eigen::Map<Vector6d>{jacobians[2]} = SJr_inv * dM;
  }
  return true;
}

}  // namespace legslam
