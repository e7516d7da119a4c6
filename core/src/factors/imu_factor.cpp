#include "legslam/core/factors/imu_factor.hpp"

#include <Eigen/Cholesky>

#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/se3_jacobians.hpp"

namespace legslam {

ImuFactor::ImuFactor(std::shared_ptr<const ImuPreintegration> preintegration, const Pose3& T_base_imu)
    : pim_(std::move(preintegration)), T_base_imu_(T_base_imu), Ad_imu_base_(adjoint(T_base_imu.inverse())) {
  // S = L^T with L L^T = covariance^-1, so that S^T S = covariance^-1.
  using Matrix9d = Eigen::Matrix<double, 9, 9>;
  // A tiny jitter keeps the whitening finite for degenerate preintegrations (no samples, or noise
  // densities of zero): the factor then acts as a very stiff constraint instead of producing NaNs.
  Matrix9d covariance = pim_->covariance();
  covariance.diagonal().array() += 1e-18 + 1e-12 * covariance.diagonal().cwiseAbs().maxCoeff();
  const Matrix9d information = covariance.ldlt().solve(Matrix9d::Identity());
  const Matrix9d symmetric = 0.5 * (information + information.transpose());
  sqrt_information_ = symmetric.llt().matrixL().transpose();
}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  NavState si, sj;
  si.pose = poseFromParams(parameters[0]) * T_base_imu_;
  si.velocity = Eigen::Map<const Eigen::Vector3d>(parameters[1]);
  sj.pose = poseFromParams(parameters[2]) * T_base_imu_;
  sj.velocity = Eigen::Map<const Eigen::Vector3d>(parameters[3]);
  ImuBias bias;
  bias.acc = Eigen::Vector3d(parameters[4][0], parameters[4][1], parameters[4][2]);
  bias.gyro = Eigen::Vector3d(parameters[4][3], parameters[4][4], parameters[4][5]);

  Eigen::Matrix<double, 9, 6> J_pose_i, J_pose_j, J_bias;
  Eigen::Matrix<double, 9, 3> J_vel_i, J_vel_j;
  ImuPreintegration::ResidualJacobians jac;
  if (jacobians) {
    if (jacobians[0]) jac.pose_i = &J_pose_i;
    if (jacobians[1]) jac.vel_i = &J_vel_i;
    if (jacobians[2]) jac.pose_j = &J_pose_j;
    if (jacobians[3]) jac.vel_j = &J_vel_j;
    if (jacobians[4]) jac.bias = &J_bias;
  }
  const auto r = pim_->residual(si, sj, bias, jac);
  Eigen::Map<Eigen::Matrix<double, 9, 1>>{residuals} = sqrt_information_ * r;
  if (!jacobians) return true;
  // T_wb Exp(d) T_bi = T_wi Exp(Ad(T_bi^-1) d): base perturbations map to IMU ones through the adjoint.
  if (jacobians[0]) setPoseJacobian<9>(sqrt_information_ * J_pose_i * Ad_imu_base_, jacobians[0]);
  if (jacobians[2]) setPoseJacobian<9>(sqrt_information_ * J_pose_j * Ad_imu_base_, jacobians[2]);
  using J93 = Eigen::Matrix<double, 9, 3, Eigen::RowMajor>;
  using J96 = Eigen::Matrix<double, 9, 6, Eigen::RowMajor>;
  if (jacobians[1]) Eigen::Map<J93>{jacobians[1]} = sqrt_information_ * J_vel_i;
  if (jacobians[3]) Eigen::Map<J93>{jacobians[3]} = sqrt_information_ * J_vel_j;
  if (jacobians[4]) Eigen::Map<J96>{jacobians[4]} = sqrt_information_ * J_bias;
  return true;
}

}  // namespace legslam
