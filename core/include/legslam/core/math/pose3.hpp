#pragma once
// Pose3: a rigid transform T_a_b (maps points from frame b to frame a), with SE(3) Exp/Log.
// Tangent order is [rotation; translation] and perturbations are on the right: T * Exp(xi).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <Eigen/Geometry>

#include "legslam/core/math/so3.hpp"

namespace legslam {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct Pose3 {
  Eigen::Quaterniond q{Eigen::Quaterniond::Identity()};  ///< rotation, unit
  Eigen::Vector3d t{Eigen::Vector3d::Zero()};            ///< translation

  Pose3() = default;
  Pose3(const Eigen::Quaterniond& q_, const Eigen::Vector3d& t_) : q(q_.normalized()), t(t_) {}
  Pose3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t_) : q(Eigen::Quaterniond(R).normalized()), t(t_) {}

  static Pose3 identity() { return {}; }
  Eigen::Matrix3d R() const { return q.toRotationMatrix(); }
  Pose3 inverse() const {
    const Eigen::Quaterniond qi = q.conjugate();
    return {qi, -(qi * t)};
  }
  Pose3 operator*(const Pose3& o) const { return {q * o.q, t + q * o.t}; }
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q * p + t; }
  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = R();
    m.topRightCorner<3, 1>() = t;
    return m;
  }
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
    iso.linear() = R();
    iso.translation() = t;
    return iso;
  }

  /// SE(3) exponential of xi = [phi; rho].
  static Pose3 exp(const Vector6d& xi) {
    const Eigen::Vector3d phi = xi.head<3>();
    const Eigen::Vector3d rho = xi.tail<3>();
    return {so3::expQ(phi), so3::leftJacobian(phi) * rho};
  }
  /// SE(3) logarithm, [phi; rho].
  static Vector6d log(const Pose3& T) {
    const Eigen::Vector3d phi = so3::log(T.q);
    Vector6d xi;
    xi.head<3>() = phi;
    xi.tail<3>() = so3::leftJacobianInverse(phi) * T.t;
    return xi;
  }
  Pose3 retract(const Vector6d& xi) const { return *this * exp(xi); }
  /// Local coordinates of o around this pose: Log(this^-1 * o).
  Vector6d localCoordinates(const Pose3& o) const { return log(inverse() * o); }
};

/// Adjoint of T in the [rot; trans] order, [[R, 0], [t^ R, R]]: T Exp(xi) T^-1 = Exp(adjoint(T) xi), so a
/// right perturbation xi_b at T_a * T is the perturbation adjoint(T) xi_b at T_a.
inline Matrix6d adjoint(const Pose3& T) {
  const Eigen::Matrix3d R = T.R();
  Matrix6d A = Matrix6d::Zero();
  A.topLeftCorner<3, 3>() = R;
  A.bottomRightCorner<3, 3>() = R;
  A.bottomLeftCorner<3, 3>() = so3::hat(T.t) * R;
  return A;
}

/// Interpolates between two poses: linear in translation, slerp in rotation; s in [0, 1].
inline Pose3 interpolate(const Pose3& a, const Pose3& b, double s) {
  return {a.q.slerp(s, b.q), (1.0 - s) * a.t + s * b.t};
}

/// Rotation from roll, pitch, yaw (rad): R = Rz(yaw) * Ry(pitch) * Rx(roll), the convention of ROS/URDF rpy.
inline Eigen::Quaterniond quaternionFromRpy(const Eigen::Vector3d& rpy) {
  return Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
}

/// Roll, pitch, yaw of R in the same convention (pitch in [-pi/2, pi/2]).
inline Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& R) {
  return {std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)), std::atan2(R(1, 0), R(0, 0))};
}

/// Yaw of a rotation (z-y-x convention), radians.
inline double yawOf(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

}  // namespace legslam
