#include "legslam/core/factors/between_factor.hpp"

#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/se3_jacobians.hpp"

namespace legslam {

BetweenFactor::BetweenFactor(const Pose3& Z, const Matrix6d& sqrt_information)
    : Z_(Z), Z_inv_(Z.inverse()), sqrt_information_(sqrt_information) {}

BetweenTerms evaluateBetween(const Pose3& Z_inv, const Matrix6d& sqrt_information, const double* Ti_params,
                             const double* Tj_params, double* residuals, double* jacobian_i, double* jacobian_j,
                             bool need_sjr) {
  BetweenTerms out;
  out.Tij = poseFromParams(Ti_params).inverse() * poseFromParams(Tj_params);
  const Vector6d e = Pose3::log(Z_inv * out.Tij);
  Eigen::Map<Vector6d>{residuals} = sqrt_information * e;
  if (!jacobian_i && !jacobian_j && !need_sjr) return out;
  // Ti <- Ti Exp(d): Log(E Exp(-Ad(Tij^-1) d)); Tj <- Tj Exp(d): Log(E Exp(d)).
  out.SJr_inv = sqrt_information * se3RightJacobianInverse(e);
  if (jacobian_i) setPoseJacobian<6>(-out.SJr_inv * adjoint(out.Tij.inverse()), jacobian_i);
  if (jacobian_j) setPoseJacobian<6>(out.SJr_inv, jacobian_j);
  return out;
}

bool BetweenFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  evaluateBetween(Z_inv_, sqrt_information_, parameters[0], parameters[1], residuals,
                  jacobians ? jacobians[0] : nullptr, jacobians ? jacobians[1] : nullptr);
  return true;
}

}  // namespace legslam
