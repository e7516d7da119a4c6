#include "legslam/core/imu/preintegration.hpp"

#include "legslam/core/math/so3.hpp"

namespace legslam {

ImuPreintegration::ImuPreintegration(const ImuNoiseParams& params, const ImuBias& bias_hat)
    : params_(params), bias_hat_(bias_hat) {}

void ImuPreintegration::reset(const ImuBias& bias_hat) { *this = ImuPreintegration(params_, bias_hat); }

void ImuPreintegration::integrate(const Eigen::Vector3d& acc, const Eigen::Vector3d& gyro, double dt,
                                  double noise_scale) {
  if (!(dt > 0.0)) return;  // zero or negative steps carry no information
  const Eigen::Vector3d a = acc - bias_hat_.acc;
  const Eigen::Vector3d w = gyro - bias_hat_.gyro;
  const Eigen::Matrix3d R = delta_R_.toRotationMatrix();  // delta rotation before this step
  const Eigen::Vector3d theta = w * dt;
  const Eigen::Quaterniond dR_inc = so3::expQ(theta);
  const Eigen::Matrix3d dR_inc_T = dR_inc.toRotationMatrix().transpose();
  const Eigen::Matrix3d Jr = so3::rightJacobian(theta);
  const Eigen::Matrix3d a_hat = so3::hat(a);
  const double dt2 = dt * dt;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();

  // Error-state transition A and noise maps B (accelerometer), C (gyroscope), order [R, p, v].
  Matrix9d A = Matrix9d::Identity();
  A.block<3, 3>(0, 0) = dR_inc_T;
  A.block<3, 3>(3, 0) = -0.5 * R * a_hat * dt2;
  A.block<3, 3>(3, 6) = I * dt;
  A.block<3, 3>(6, 0) = -R * a_hat * dt;
  Eigen::Matrix<double, 9, 3> B = Eigen::Matrix<double, 9, 3>::Zero();
  B.block<3, 3>(3, 0) = 0.5 * R * dt2;
  B.block<3, 3>(6, 0) = R * dt;
  Eigen::Matrix<double, 9, 3> C = Eigen::Matrix<double, 9, 3>::Zero();
  C.block<3, 3>(0, 0) = Jr * dt;
  // Continuous densities become discrete variances sigma^2 / dt.
  const double scale2 = noise_scale * noise_scale;
  const double acc_var = scale2 * params_.acc_noise * params_.acc_noise / dt;
  const double gyro_var = scale2 * params_.gyro_noise * params_.gyro_noise / dt;
  covariance_ = A * covariance_ * A.transpose() + acc_var * B * B.transpose() + gyro_var * C * C.transpose();
  covariance_.block<3, 3>(3, 3) += params_.integration_sigma * params_.integration_sigma * dt * I;

  // Bias Jacobians: the position terms use the velocity and rotation Jacobians before this step.
  dP_dba_ += dV_dba_ * dt - 0.5 * R * dt2;
  dP_dbg_ += dV_dbg_ * dt - 0.5 * R * a_hat * dR_dbg_ * dt2;
  dV_dba_ -= R * dt;
  dV_dbg_ -= R * a_hat * dR_dbg_ * dt;
  dR_dbg_ = dR_inc_T * dR_dbg_ - Jr * dt;

  delta_p_ += delta_v_ * dt + 0.5 * (R * a) * dt2;
  delta_v_ += R * a * dt;
  delta_R_ = (delta_R_ * dR_inc).normalized();
  delta_t_ += dt;
  ++num_measurements_;
}

ImuPreintegration::Deltas ImuPreintegration::corrected(const ImuBias& bias) const {
  const Eigen::Vector3d dba = bias.acc - bias_hat_.acc;
  const Eigen::Vector3d dbg = bias.gyro - bias_hat_.gyro;
  Deltas d;
  d.R = (delta_R_ * so3::expQ(dR_dbg_ * dbg)).normalized();
  d.p = delta_p_ + dP_dba_ * dba + dP_dbg_ * dbg;
  d.v = delta_v_ + dV_dba_ * dba + dV_dbg_ * dbg;
  return d;
}

NavState ImuPreintegration::predict(const NavState& state_i, const ImuBias& bias) const {
  const Deltas d = corrected(bias);
  const double T = delta_t_;
  const Eigen::Vector3d& g = params_.gravity;
  NavState out;
  out.pose.q = (state_i.pose.q * d.R).normalized();
  out.pose.t = state_i.pose.t + state_i.velocity * T + 0.5 * g * T * T + state_i.pose.q * d.p;
  out.velocity = state_i.velocity + g * T + state_i.pose.q * d.v;
  return out;
}

ImuPreintegration::Vector9d ImuPreintegration::residual(const NavState& state_i, const NavState& state_j,
                                                        const ImuBias& bias,
                                                        const ResidualJacobians& jac) const {
  const Deltas d = corrected(bias);
  const double T = delta_t_;
  const Eigen::Vector3d& g = params_.gravity;
  const Eigen::Matrix3d Ri = state_i.pose.R();
  const Eigen::Matrix3d Rj = state_j.pose.R();
  const Eigen::Matrix3d RiT = Ri.transpose();
  const Eigen::Quaterniond E = d.R.conjugate() * state_i.pose.q.conjugate() * state_j.pose.q;
  const Eigen::Vector3d r_R = so3::log(E);
  const Eigen::Vector3d p_term =
      RiT * (state_j.pose.t - state_i.pose.t - state_i.velocity * T - 0.5 * g * T * T);
  const Eigen::Vector3d v_term = RiT * (state_j.velocity - state_i.velocity - g * T);
  Vector9d r;
  r.segment<3>(0) = r_R;
  r.segment<3>(3) = p_term - d.p;
  r.segment<3>(6) = v_term - d.v;

  const bool any = jac.pose_i || jac.vel_i || jac.pose_j || jac.vel_j || jac.bias;
  if (!any) return r;
  const Eigen::Matrix3d Jr_inv = so3::rightJacobianInverse(r_R);
  // Perturbations: R <- R Exp(phi), p <- p + R rho, v <- v + dv, b <- b + db.
  if (jac.pose_i) {
    auto& J = *jac.pose_i;
    J.setZero();
    J.block<3, 3>(0, 0) = -Jr_inv * Rj.transpose() * Ri;
    J.block<3, 3>(3, 0) = so3::hat(p_term);
    J.block<3, 3>(3, 3) = -Eigen::Matrix3d::Identity();
    J.block<3, 3>(6, 0) = so3::hat(v_term);
  }
  if (jac.vel_i) {
    auto& J = *jac.vel_i;
    J.setZero();
    J.block<3, 3>(3, 0) = -RiT * T;
    J.block<3, 3>(6, 0) = -RiT;
  }
  if (jac.pose_j) {
    auto& J = *jac.pose_j;
    J.setZero();
    J.block<3, 3>(0, 0) = Jr_inv;
    J.block<3, 3>(3, 3) = RiT * Rj;
  }
  if (jac.vel_j) {
    auto& J = *jac.vel_j;
    J.setZero();
    J.block<3, 3>(6, 0) = RiT;
  }
  if (jac.bias) {
    auto& J = *jac.bias;
    J.setZero();
    const Eigen::Vector3d dbg = bias.gyro - bias_hat_.gyro;
    const Eigen::Matrix3d E_T = E.toRotationMatrix().transpose();
    J.block<3, 3>(0, 3) = -Jr_inv * E_T * so3::rightJacobian(dR_dbg_ * dbg) * dR_dbg_;
    J.block<3, 3>(3, 0) = -dP_dba_;
    J.block<3, 3>(3, 3) = -dP_dbg_;
    J.block<3, 3>(6, 0) = -dV_dba_;
    J.block<3, 3>(6, 3) = -dV_dbg_;
  }
  return r;
}

}  // namespace legslam
