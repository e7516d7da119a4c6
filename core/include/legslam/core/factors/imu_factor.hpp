#pragma once
// IMU preintegration factor on blocks (pose_i, vel_i, pose_j, vel_j, bias_i):
//   pose blocks double[7] hold T_world_base; the IMU pose is T_world_imu = T_world_base * T_base_imu,
//   velocity blocks double[3] are the world velocity of the IMU origin, bias double[6] = [acc; gyro].
// Residual: ImuPreintegration::residual ([rot; pos; vel], frame i) whitened by the preintegration
// covariance, with first-order bias correction relative to the preintegration's bias_hat.
#include <ceres/sized_cost_function.h>

#include <memory>

#include "legslam/core/imu/preintegration.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam {

class ImuFactor : public ceres::SizedCostFunction<9, 7, 3, 7, 3, 6> {
 public:
  ImuFactor(std::shared_ptr<const ImuPreintegration> preintegration, const Pose3& T_base_imu);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const ImuPreintegration& preintegration() const { return *pim_; }
  /// S with S^T S = covariance^-1.
  const Eigen::Matrix<double, 9, 9>& sqrtInformation() const { return sqrt_information_; }

 private:
  std::shared_ptr<const ImuPreintegration> pim_;
  Pose3 T_base_imu_;
  Matrix6d Ad_imu_base_;  // adjoint of T_base_imu^-1: maps base perturbations to IMU perturbations
  Eigen::Matrix<double, 9, 9> sqrt_information_;
};

}  // namespace legslam
