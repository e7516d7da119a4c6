#include "legslam/core/estimator/lidar_tracker.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace legslam {

namespace {

double largestSigma(const Eigen::Matrix3d& block) {
  return std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(block, Eigen::EigenvaluesOnly)
                                     .eigenvalues()
                                     .maxCoeff()));
}

}  // namespace

MatchPrior LidarTracker::predict(const Pose3& last, const Pose3& guess, double dt, double imu_gap) {
  // guess = last * D: a right perturbation of last becomes Ad(D^-1) of it at guess.
  const Matrix6d A = adjoint(guess.inverse() * last);
  dt = std::max(dt, 1e-3);
  const double gap_rot = config_.gap_rot_rate * imu_gap, gap_trans = config_.gap_trans_rate * imu_gap;
  Vector6d growth;
  growth << Eigen::Vector3d::Constant(config_.prior_rot_rate * config_.prior_rot_rate * dt + gap_rot * gap_rot),
      Eigen::Vector3d::Constant(config_.prior_trans_rate * config_.prior_trans_rate * dt + gap_trans * gap_trans);
  pred_ = A * cov_ * A.transpose() + Matrix6d(growth.asDiagonal());
  pred_ = 0.5 * (pred_ + pred_.transpose());
  pred_inv_ = pred_.inverse();
  MatchPrior prior;
  // In the matcher's units: its point terms are metres with unit sigma.
  prior.information = config_.point_sigma * config_.point_sigma * pred_inv_;
  return prior;
}

double LidarTracker::innovation(const Pose3& guess, const Pose3& match) const {
  const Vector6d e = Pose3::log(guess.inverse() * match);
  return e.dot(pred_inv_ * e);
}

MatchPrior LidarTracker::distrustPrediction(double innovation) {
  const double scale = std::max(1.0, innovation / 6.0);
  pred_ *= scale;
  pred_inv_ /= scale;
  MatchPrior prior;
  prior.information = config_.point_sigma * config_.point_sigma * pred_inv_;
  return prior;
}

void LidarTracker::update(const MatchResult* accepted) {
  if (accepted == nullptr) {
    cov_ = pred_;
    return;
  }
  const Matrix6d info = accepted->information / (config_.point_sigma * config_.point_sigma) + pred_inv_;
  cov_ = info.inverse();
  cov_ = 0.5 * (cov_ + cov_.transpose());
}

Matrix6d LidarTracker::factorSqrtInformation(const MatchResult& m, const Pose3& T_lidar_base,
                                             const Vector6d& floor_sigmas) const {
  // A right perturbation xi_b of T_world_base moves T_world_lidar by xi_l = Ad(T_lidar_base) xi_b.
  const Matrix6d A = adjoint(T_lidar_base);
  const Matrix6d H = A.transpose() * m.information * A / (config_.point_sigma * config_.point_sigma);
  // The match's covariance: the inverse of its information, with unobserved directions left (nearly) free.
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(0.5 * (H + H.transpose()));
  const Vector6d lambda = eig.eigenvalues().cwiseMax(1e-6);
  Matrix6d cov = eig.eigenvectors() * lambda.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  cov += Matrix6d(floor_sigmas.cwiseProduct(floor_sigmas).asDiagonal());
  const Eigen::LLT<Matrix6d> llt(cov.inverse());
  return llt.matrixU();  // U^T U = cov^-1
}

double LidarTracker::sigmaRot() const { return largestSigma(cov_.topLeftCorner<3, 3>()); }
double LidarTracker::sigmaTrans() const { return largestSigma(cov_.bottomRightCorner<3, 3>()); }

bool LidarTracker::wellLocalized() const {
  return sigmaRot() <= config_.map_max_sigma_rot && sigmaTrans() <= config_.map_max_sigma_trans;
}

}  // namespace legslam
