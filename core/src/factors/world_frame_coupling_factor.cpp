#include "legslam/core/factors/world_frame_coupling_factor.hpp"

#include "legslam/core/factors/pose_manifold.hpp"

namespace legslam {

WorldFrameCouplingFactor::WorldFrameCouplingFactor(const Vector6d& sigmas) : inv_sigmas_(sigmas.cwiseInverse()) {}

bool WorldFrameCouplingFactor::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  const Pose3 X = poseFromParams(parameters[0]);
  const Pose3 Y = poseFromParams(parameters[1]);
  const Eigen::Vector3d r_rot = so3::log(X.q.conjugate() * Y.q);
  Vector6d e;
  e.head<3>() = r_rot;
  e.tail<3>() = Y.t - X.t;
  Eigen::Map<Vector6d>{residuals} = inv_sigmas_.asDiagonal() * e;
  if (!jacobians) return true;
  const Eigen::Matrix3d Jr_inv = so3::rightJacobianInverse(r_rot);
  const Eigen::Matrix3d Rx = X.R(), Ry = Y.R();
  if (jacobians[0]) {
    Matrix6d J = Matrix6d::Zero();
    J.block<3, 3>(0, 0) = -Jr_inv * Ry.transpose() * Rx;
    J.block<3, 3>(3, 3) = -Rx;
    setPoseJacobian<6>(inv_sigmas_.asDiagonal() * J, jacobians[0]);
  }
  if (jacobians[1]) {
    Matrix6d J = Matrix6d::Zero();
    J.block<3, 3>(0, 0) = Jr_inv;
    J.block<3, 3>(3, 3) = Ry;
    setPoseJacobian<6>(inv_sigmas_.asDiagonal() * J, jacobians[1]);
  }
  return true;
}

}  // namespace legslam
