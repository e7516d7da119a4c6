#include "legslam/core/factors/bias_prior_factor.hpp"

namespace legslam {

BiasPriorFactor::BiasPriorFactor(const ImuBias& prior, const Matrix6& sqrt_information)
    : sqrt_information_(sqrt_information) {
  biasToParams(prior, prior_.data());
}

namespace {
BiasPriorFactor::Matrix6 diagonalSqrtInformation(double acc_sigma, double gyro_sigma) {
  Eigen::Matrix<double, 6, 1> d;
  d << Eigen::Vector3d::Constant(1.0 / acc_sigma), Eigen::Vector3d::Constant(1.0 / gyro_sigma);
  return d.asDiagonal();
}
}  // namespace

BiasPriorFactor::BiasPriorFactor(const ImuBias& prior, double acc_sigma, double gyro_sigma)
    : BiasPriorFactor(prior, diagonalSqrtInformation(acc_sigma, gyro_sigma)) {}

bool BiasPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Matrix<double, 6, 1>> b(parameters[0]);
  Eigen::Map<Eigen::Matrix<double, 6, 1>>{residuals} = sqrt_information_ * (b - prior_);
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>{jacobians[0]} = sqrt_information_;
  }
  return true;
}

}  // namespace legslam
