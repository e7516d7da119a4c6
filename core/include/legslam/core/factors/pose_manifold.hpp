#pragma once
// Ceres manifold for a pose parameter block and the conversion helpers.
//
// Parameter block: double[7] = [qx qy qz qw tx ty tz] (Eigen quaternion coefficient order), holding
// T_world_base. Tangent: 6 = [rot; trans], Plus(x, d) = x * Pose3::exp(d) (right perturbation, full
// SE(3) exponential), Minus(y, x) = Log(x^-1 y).
//
// Jacobian convention (the "lifted tangent Jacobian" technique): every legslam cost function writes
// its Jacobian with respect to a pose block as the 6 tangent columns d r / d xi (xi = right
// perturbation at the current value) followed by one zero column, and PlusJacobian() returns [I6; 0].
// Ceres multiplies the two, so the solver sees exactly d r / d xi. The 7-column "ambient Jacobian"
// is therefore not the derivative with respect to the raw quaternion coefficients: do not combine
// legslam pose blocks with cost functions that return true ambient Jacobians (e.g. AutoDiff on the
// raw parameters) unless they adopt the same convention.
#include <ceres/manifold.h>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

inline Pose3 poseFromParams(const double* x) {
  const Eigen::Quaterniond q(x[3], x[0], x[1], x[2]);
  return Pose3(q, Eigen::Vector3d(x[4], x[5], x[6]));
}

inline void poseToParams(const Pose3& T, double* x) {
  const Eigen::Quaterniond q = T.q.normalized();
  x[0] = q.x();
  x[1] = q.y();
  x[2] = q.z();
  x[3] = q.w();
  x[4] = T.t.x();
  x[5] = T.t.y();
  x[6] = T.t.z();
}

class PoseManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Vector6d d = Eigen::Map<const Vector6d>(delta);
    poseToParams(poseFromParams(x) * Pose3::exp(d), x_plus_delta);
    return true;
  }
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.topRows<6>().setIdentity();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    Eigen::Map<Vector6d>{y_minus_x} = Pose3::log(poseFromParams(x).inverse() * poseFromParams(y));
    return true;
  }
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.leftCols<6>().setIdentity();
    return true;
  }
};

/// Writes a residual-by-6 tangent Jacobian into a row-major residual-by-7 pose block Jacobian.
template <int kResiduals, typename Derived>
inline void setPoseJacobian(const Eigen::MatrixBase<Derived>& J_tangent, double* jacobian) {
  Eigen::Map<Eigen::Matrix<double, kResiduals, 7, Eigen::RowMajor>> J(jacobian);
  J.template leftCols<6>() = J_tangent;
  J.col(6).setZero();
}

}  // namespace legslam
