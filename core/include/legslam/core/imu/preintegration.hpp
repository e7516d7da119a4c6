#pragma once
// On-manifold IMU preintegration (Forster et al., "On-Manifold Preintegration for Real-Time
// Visual-Inertial Odometry", TRO 2017), with the same discretisation and covariance propagation as
// GTSAM's ManifoldPreintegration / PreintegratedImuMeasurements, so its published test values apply.
//
// The preintegrated deltas live in the IMU frame at the start of the interval (frame i):
//   deltaR = R_i^T R_j,  deltaV = R_i^T (v_j - v_i - g dt),  deltaP = R_i^T (p_j - p_i - v_i dt - g dt^2/2).
// The 9x9 covariance is ordered [rotation, position, velocity] like GTSAM's preintMeasCov.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "legslam/core/imu/imu_types.hpp"

namespace legslam {

class ImuPreintegration {
 public:
  using Vector9d = Eigen::Matrix<double, 9, 1>;
  using Matrix9d = Eigen::Matrix<double, 9, 9>;
  using Matrix96d = Eigen::Matrix<double, 9, 6>;

  /// Deltas corrected to first order for a bias different from bias_hat.
  struct Deltas {
    Eigen::Quaterniond R{Eigen::Quaterniond::Identity()};
    Eigen::Vector3d p{Eigen::Vector3d::Zero()};
    Eigen::Vector3d v{Eigen::Vector3d::Zero()};
  };

  /// Jacobians of residual() with respect to the right-perturbed IMU poses ([rot; trans] tangent),
  /// the velocities and the bias ([acc; gyro]). Any pointer may be null.
  struct ResidualJacobians {
    Eigen::Matrix<double, 9, 6>* pose_i = nullptr;
    Eigen::Matrix<double, 9, 3>* vel_i = nullptr;
    Eigen::Matrix<double, 9, 6>* pose_j = nullptr;
    Eigen::Matrix<double, 9, 3>* vel_j = nullptr;
    Eigen::Matrix<double, 9, 6>* bias = nullptr;
  };

  ImuPreintegration(const ImuNoiseParams& params, const ImuBias& bias_hat);

  /// Integrates one measurement (IMU frame: specific force m/s^2, angular rate rad/s) held for dt s, its noise
  /// densities scaled by noise_scale (> 1 for a sample held across a gap in the data: the motion there was not
  /// measured).
  void integrate(const Eigen::Vector3d& acc, const Eigen::Vector3d& gyro, double dt, double noise_scale = 1.0);
  /// Clears all deltas and covariance and sets a new linearisation bias.
  void reset(const ImuBias& bias_hat);

  double deltaT() const { return delta_t_; }
  Eigen::Quaterniond deltaR() const { return delta_R_; }
  Eigen::Vector3d deltaP() const { return delta_p_; }
  Eigen::Vector3d deltaV() const { return delta_v_; }
  const Matrix9d& covariance() const { return covariance_; }
  const ImuBias& biasHat() const { return bias_hat_; }
  const ImuNoiseParams& params() const { return params_; }
  int numMeasurements() const { return num_measurements_; }

  // Bias Jacobians of the deltas at bias_hat (first-order correction).
  const Eigen::Matrix3d& dRdBg() const { return dR_dbg_; }
  const Eigen::Matrix3d& dPdBa() const { return dP_dba_; }
  const Eigen::Matrix3d& dPdBg() const { return dP_dbg_; }
  const Eigen::Matrix3d& dVdBa() const { return dV_dba_; }
  const Eigen::Matrix3d& dVdBg() const { return dV_dbg_; }

  /// Deltas corrected to first order: deltaR * Exp(dRdBg dbg), deltaP + dPdBa dba + dPdBg dbg, ...
  Deltas corrected(const ImuBias& bias) const;

  /// Predicts the state at the end of the interval from state_i, with the bias-corrected deltas.
  NavState predict(const NavState& state_i, const ImuBias& bias) const;

  /// Unwhitened residual [r_R; r_p; r_v] (Forster eq. 45, in frame i):
  ///   r_R = Log(dR_c^T R_i^T R_j), r_p = R_i^T (p_j - p_i - v_i dt - g dt^2/2) - dP_c,
  ///   r_v = R_i^T (v_j - v_i - g dt) - dV_c.
  /// It is zero when state_j == predict(state_i, bias).
  Vector9d residual(const NavState& state_i, const NavState& state_j, const ImuBias& bias,
                    const ResidualJacobians& jacobians) const;
  Vector9d residual(const NavState& state_i, const NavState& state_j, const ImuBias& bias) const {
    return residual(state_i, state_j, bias, ResidualJacobians());
  }

 private:
  ImuNoiseParams params_;
  ImuBias bias_hat_;
  double delta_t_ = 0.0;
  int num_measurements_ = 0;
  Eigen::Quaterniond delta_R_{Eigen::Quaterniond::Identity()};
  Eigen::Vector3d delta_p_{Eigen::Vector3d::Zero()};
  Eigen::Vector3d delta_v_{Eigen::Vector3d::Zero()};
  Matrix9d covariance_{Matrix9d::Zero()};
  Eigen::Matrix3d dR_dbg_{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d dP_dba_{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d dP_dbg_{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d dV_dba_{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d dV_dbg_{Eigen::Matrix3d::Zero()};
};

}  // namespace legslam
