#pragma once
// SE(3) right Jacobians for the [rotation; translation] tangent used by the factors (adjoint: pose3.hpp).
//   Log(Exp(xi) Exp(d)) ~= xi + se3RightJacobianInverse(xi) d
#include <cmath>

#include "legslam/core/math/pose3.hpp"
#include "legslam/core/math/so3.hpp"

namespace legslam {

/// The off-diagonal block Q(phi, rho) of the SE(3) left Jacobian [[Jl, 0], [Q, Jl]] (Barfoot, State
/// Estimation for Robotics, eq. 7.86, rearranged for the [rot; trans] order).
inline Eigen::Matrix3d se3LeftJacobianQ(const Eigen::Vector3d& phi, const Eigen::Vector3d& rho) {
  const Eigen::Matrix3d P = so3::hat(phi);
  const Eigen::Matrix3d Rh = so3::hat(rho);
  const double theta2 = phi.squaredNorm();
  double c1, c2, c3;
  if (theta2 < 1e-8) {  // series limits of the coefficients below
    c1 = 1.0 / 6.0 - theta2 / 120.0;
    c2 = 1.0 / 24.0 - theta2 / 720.0;
    c3 = 1.0 / 120.0 - theta2 / 2520.0;
  } else {
    const double theta = std::sqrt(theta2);
    const double s = std::sin(theta), c = std::cos(theta);
    c1 = (theta - s) / (theta2 * theta);
    c2 = (theta2 + 2.0 * c - 2.0) / (2.0 * theta2 * theta2);
    c3 = (2.0 * theta - 3.0 * s + theta * c) / (2.0 * theta2 * theta2 * theta);
  }
  const Eigen::Matrix3d PR = P * Rh, RP = Rh * P, PRP = P * Rh * P;
  return 0.5 * Rh + c1 * (PR + RP + PRP) + c2 * (P * PR + RP * P - 3.0 * PRP) +
         c3 * (PRP * P + P * PRP);
}

/// SE(3) left Jacobian, [rot; trans] order.
inline Matrix6d se3LeftJacobian(const Vector6d& xi) {
  const Eigen::Vector3d phi = xi.head<3>(), rho = xi.tail<3>();
  const Eigen::Matrix3d Jl = so3::leftJacobian(phi);
  Matrix6d J = Matrix6d::Zero();
  J.block<3, 3>(0, 0) = Jl;
  J.block<3, 3>(3, 3) = Jl;
  J.block<3, 3>(3, 0) = se3LeftJacobianQ(phi, rho);
  return J;
}

/// Inverse of the SE(3) left Jacobian.
inline Matrix6d se3LeftJacobianInverse(const Vector6d& xi) {
  const Eigen::Vector3d phi = xi.head<3>(), rho = xi.tail<3>();
  const Eigen::Matrix3d Jl_inv = so3::leftJacobianInverse(phi);
  Matrix6d J = Matrix6d::Zero();
  J.block<3, 3>(0, 0) = Jl_inv;
  J.block<3, 3>(3, 3) = Jl_inv;
  J.block<3, 3>(3, 0) = -Jl_inv * se3LeftJacobianQ(phi, rho) * Jl_inv;
  return J;
}

/// SE(3) right Jacobian: Exp(xi + d) ~= Exp(xi) Exp(Jr(xi) d); Jr(xi) = Jl(-xi).
inline Matrix6d se3RightJacobian(const Vector6d& xi) { return se3LeftJacobian(-xi); }
inline Matrix6d se3RightJacobianInverse(const Vector6d& xi) { return se3LeftJacobianInverse(-xi); }

}  // namespace legslam
