#pragma once
// SO(3) helpers on Eigen: hat, Exp, Log and the right Jacobians. Rotation vectors are in radians.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace legslam::so3 {

inline Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

inline Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

/// Exp: rotation vector -> unit quaternion.
inline Eigen::Quaterniond expQ(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  if (theta2 < 1e-16) {
    Eigen::Quaterniond q(1.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z());
    return q.normalized();
  }
  const double theta = std::sqrt(theta2);
  const double half = 0.5 * theta;
  const Eigen::Vector3d axis = w / theta;
  return Eigen::Quaterniond(std::cos(half), axis.x() * std::sin(half), axis.y() * std::sin(half),
                            axis.z() * std::sin(half));
}

inline Eigen::Matrix3d exp(const Eigen::Vector3d& w) { return expQ(w).toRotationMatrix(); }

/// Log: unit quaternion -> rotation vector with angle in [0, pi].
inline Eigen::Vector3d log(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in;
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-10) return 2.0 * v / q.w();  // small angle, q.w ~ 1
  const double theta = 2.0 * std::atan2(s, q.w());
  return v * (theta / s);
}

inline Eigen::Vector3d log(const Eigen::Matrix3d& R) { return log(Eigen::Quaterniond(R).normalized()); }

/// Right Jacobian Jr(w): Exp(w + dw) ~= Exp(w) Exp(Jr(w) dw).
inline Eigen::Matrix3d rightJacobian(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d W = hat(w);
  if (theta2 < 1e-10) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(theta)) / theta2 * W +
         (theta - std::sin(theta)) / (theta2 * theta) * W * W;
}

/// Inverse of the right Jacobian: Log(Exp(w) Exp(dw)) ~= w + Jr^-1(w) dw.
inline Eigen::Matrix3d rightJacobianInverse(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d W = hat(w);
  if (theta2 < 1e-10) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 12.0;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() + 0.5 * W +
         (1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta))) * W * W;
}

inline Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& w) { return rightJacobian(-w); }
inline Eigen::Matrix3d leftJacobianInverse(const Eigen::Vector3d& w) { return rightJacobianInverse(-w); }

}  // namespace legslam::so3
