#include "legslam/core/kinematic/odometry_tilt.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace legslam {

bool OdometryTiltEstimator::add(const Eigen::Vector2d& rp_odometry, const Eigen::Vector2d& rp_lidar, double yaw,
                                double dt) {
  Eigen::Vector2d d;
  for (int i = 0; i < 2; ++i) d[i] = std::remainder(rp_odometry[i] - rp_lidar[i], 2 * M_PI);
  // d = e - Rz(yaw)^T w: rows of H over (e, w).
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix<double, 2, 4> H;
  H << 1, 0, -c, -s,  //
      0, 1, s, -c;
  if (samples_ > 4 && (d - H * theta_).cwiseAbs().maxCoeff() > config_.max_sample_deg * kDegToRad) {
    ++outliers_;
    return false;
  }
  const double w = std::clamp(dt, 1e-3, 5.0);
  const double forget = std::exp(-w / config_.window_s);
  A_ = forget * A_ + w * H.transpose() * H;
  b_ = forget * b_ + w * H.transpose() * d;
  dd_ = forget * dd_ + w * d.squaredNorm();
  weight_ = forget * weight_ + w;
  ++samples_;
  solve();
  return true;
}

void OdometryTiltEstimator::solve() {
  // Residual variance per sample component from the fit itself (noise of both attitudes), floored at 0.01 deg.
  const double prior = 1.0 / std::pow(config_.prior_sigma_deg * kDegToRad, 2);
  // Solve with a provisional noise variance first, then with the fitted one.
  double var = std::pow(0.1 * kDegToRad, 2);
  Eigen::Matrix4d info;
  for (int pass = 0; pass < 2; ++pass) {
    info = A_ / var + prior * Eigen::Matrix4d::Identity();
    theta_ = info.ldlt().solve(b_ / var);
    const double rss = std::max(0.0, dd_ - 2 * theta_.dot(b_) + theta_.dot(A_ * theta_));
    const double dof = std::max(1.0, 2 * weight_ - 4);
    var = std::max(rss / dof, std::pow(0.01 * kDegToRad, 2));
  }
  const Eigen::Matrix4d cov = info.inverse();
  e_ = theta_.head<2>();
  sigma_ = std::sqrt(std::max(cov(0, 0), cov(1, 1)));
}

Eigen::Vector2d OdometryTiltEstimator::applied() const {
  const double m = config_.min_tilt_deg * kDegToRad, norm = e_.norm();
  if (!determined() || norm <= 0.5 * m) return Eigen::Vector2d::Zero();
  if (norm >= 1.5 * m) return e_;
  const double u = (norm - 0.5 * m) / m;  // 0..1 over the ramp
  return e_ * (u * u * (3.0 - 2.0 * u));  // smoothstep: continuous in value and slope
}

}  // namespace legslam
