#include "legslam/core/factors/climbing_between_factor.hpp"

#include "legslam/core/factors/between_factor.hpp"

namespace legslam {

ClimbingBetweenFactor::ClimbingBetweenFactor(const Pose3& Z, const Matrix6d& sqrt_information)
    : Z_(Z), horizontal_(Z.t.head<2>().norm()), sqrt_information_(sqrt_information) {}

bool ClimbingBetweenFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double c = parameters[2][0];
  const Pose3 Zc(Z_.q, Z_.t - Eigen::Vector3d(0, 0, c * horizontal_));
  const bool dc = jacobians && jacobians[2];
  const BetweenTerms b = evaluateBetween(Zc.inverse(), sqrt_information_, parameters[0], parameters[1], residuals,
                                         jacobians ? jacobians[0] : nullptr, jacobians ? jacobians[1] : nullptr, dc);
  if (dc) {
    // dc lowers Zc's translation by h dc e_z, which moves M = Zc^-1 Tij by Z.R^T e_z h dc in its parent frame:
    // the right translation perturbation R_M^T Z.R^T e_z h dc = R_ij^T e_z h dc.
    Vector6d dM = Vector6d::Zero();
    dM.tail<3>() = b.Tij.R().transpose() * Eigen::Vector3d::UnitZ() * horizontal_;
    Eigen::Map<Vector6d>{jacobians[2]} = b.SJr_inv * dM;
  }
  return true;
}

}  // namespace legslam
