#include "legslam/core/factors/elevation_prior_factor.hpp"

#include "legslam/core/factors/pose_manifold.hpp"

namespace legslam {

ElevationPriorFactor::ElevationPriorFactor(double z, double sigma) : z_(z), inv_sigma_(1.0 / sigma) {}

ElevationPriorFactor::ElevationPriorFactor(double z, double sigma, const Eigen::Vector2d& walked,
                                           std::shared_ptr<const Eigen::Vector2d> tilt,
                                           std::shared_ptr<const double> shift)
    : z_(z), inv_sigma_(1.0 / sigma), walked_(walked), tilt_(std::move(tilt)), shift_(std::move(shift)) {}

bool ElevationPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const Pose3 T = poseFromParams(parameters[0]);
  const double climb = tilt_ ? tilt_->x() * walked_.y() - tilt_->y() * walked_.x() : 0.0;
  const double z = shift_ ? z_ + *shift_ : z_;
  residuals[0] = (T.t.z() - (z - climb)) * inv_sigma_;
  if (jacobians && jacobians[0]) {
    // t <- t + R rho: d t_z / d rho = third row of R; rotation does not move the origin.
    Eigen::Matrix<double, 1, 6> J = Eigen::Matrix<double, 1, 6>::Zero();
    J.tail<3>() = T.R().row(2) * inv_sigma_;
    setPoseJacobian<1>(J, jacobians[0]);
  }
  return true;
}

}  // namespace legslam
