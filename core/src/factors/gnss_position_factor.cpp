#include "legslam/core/factors/gnss_position_factor.hpp"

#include <Eigen/Cholesky>

#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/se3_jacobians.hpp"

namespace legslam {

GnssPositionFactor::GnssPositionFactor(const Eigen::Vector3d& p_enu, const Eigen::Matrix3d& covariance_enu,
                                       std::shared_ptr<const Pose3> T_world_enu, const Eigen::Vector3d& lever,
                                       bool use_elevation)
    : p_enu_(p_enu), lever_(lever), covariance_enu_(covariance_enu), T_world_enu_(std::move(T_world_enu)),
      use_elevation_(use_elevation) {}

bool GnssPositionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Pose3 T = poseFromParams(parameters[0]);
  const Eigen::Matrix3d Rwe = T_world_enu_->R();
  Eigen::Matrix3d cov = Rwe * covariance_enu_ * Rwe.transpose();
  if (!use_elevation_) {  // horizontal only: the z row gets no weight
    cov.row(2).setZero();
    cov.col(2).setZero();
    cov(2, 2) = 1.0;
  }
  const Eigen::Matrix3d L = cov.llt().matrixL();
  Eigen::Matrix3d S = L.triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
  if (!use_elevation_) S.row(2).setZero();
  const Eigen::Vector3d p_world = (*T_world_enu_) * p_enu_;
  const Eigen::Matrix3d R = T.R();
  Eigen::Map<Eigen::Vector3d>{residuals} = S * (p_world - (T.t + R * lever_));
  if (jacobians && jacobians[0]) {
    // Right perturbation T Exp([phi; rho]): t + R lever -> t + R rho + R Exp(phi) lever (first order).
    Eigen::Matrix<double, 3, 6> J;
    J.leftCols<3>() = R * so3::hat(lever_);
    J.rightCols<3>() = -R;
    setPoseJacobian<3>(S * J, jacobians[0]);
  }
  return true;
}

}  // namespace legslam
