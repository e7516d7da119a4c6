#pragma once
// The leg odometry's attitude bias (tilt), estimated from its roll/pitch against the LiDAR-inertial lane's.
//
// A gait controller levelled by a MEMS IMU reports roll/pitch off by a body-fixed bias e (the accelerometer
// bias over g, the IMU's mounting error). The LiDAR lane's attitude is no perfect reference either: its map is
// tilted by a world-fixed w (its own initial levelling), which in the body frame turns with the heading psi.
// Per keyframe the difference is
//     rp(odometry) - rp(LiDAR lane) = e - Rz(psi)^T w + noise,
// linear in (e, w): a least-squares fit over keyframes of varied heading separates the two (one heading
// alone cannot, and the fit's covariance says so). Old keyframes are forgotten over window_s so that a bias
// that wanders with the controller IMU's temperature is followed.
#include <Eigen/Core>

namespace legslam {

struct OdometryTiltConfig {
  bool estimate = true;
  double window_s = 600.0;        ///< s, forgetting time of the fit
  double max_sigma_deg = 0.02;    ///< the tilt is applied once the fit's sigma on it is below this
  /// ... in proportion to how far it is above the LiDAR lane's own body-fixed attitude error (its mounting
  /// calibration), which is of this order, so a smaller tilt cannot be told from it (measured on simulated
  /// loops with an exact controller: fitted 0.03-0.11 deg): nothing below half of it, all of it above 1.5 times
  /// it, a smooth ramp between, so that an estimate near the threshold does not switch the correction on and off.
  double min_tilt_deg = 0.1;
  double max_sample_deg = 2.0;    ///< a keyframe further than this from the fit is an outlier (a turn's transient)
  double prior_sigma_deg = 1.0;   ///< prior on the odometry's tilt and the map's (keeps the fit well posed)
};

class OdometryTiltEstimator {
 public:
  explicit OdometryTiltEstimator(const OdometryTiltConfig& config = {}) : config_(config) {}

  /// One keyframe: the odometry's and the LiDAR lane's (roll, pitch), the LiDAR lane's yaw, and the time
  /// since the previous keyframe (its weight, s). Returns false for an outlier (not used).
  bool add(const Eigen::Vector2d& rp_odometry, const Eigen::Vector2d& rp_lidar, double yaw, double dt);

  /// The fitted odometry tilt e (roll, pitch) in rad, and its sigma (the larger of the two).
  const Eigen::Vector2d& tilt() const { return e_; }
  double sigma() const { return sigma_; }
  /// The fitted tilt of the LiDAR lane's map (world frame, rad).
  Eigen::Vector2d mapTilt() const { return theta_.tail<2>(); }
  bool determined() const { return samples_ > 4 && sigma_ < config_.max_sigma_deg * kDegToRad; }
  /// The tilt the elevation is corrected by: once determined, the fitted tilt scaled by how clearly it is the
  /// odometry's and not the LiDAR lane's attitude error (OdometryTiltConfig::min_tilt_deg); zero before.
  Eigen::Vector2d applied() const;
  /// Some of the tilt is applied.
  bool significant() const { return applied().squaredNorm() > 0.0; }
  size_t samples() const { return samples_; }
  size_t outliers() const { return outliers_; }

 private:
  static constexpr double kDegToRad = 0.017453292519943295;
  void solve();

  OdometryTiltConfig config_;
  Eigen::Matrix4d A_ = Eigen::Matrix4d::Zero();  ///< normal matrix, forgotten over window_s
  Eigen::Vector4d b_ = Eigen::Vector4d::Zero();
  double dd_ = 0;      ///< weighted sum of squared samples (for the residual)
  double weight_ = 0;  ///< weighted sample count
  Eigen::Vector4d theta_ = Eigen::Vector4d::Zero();  ///< (e, w)
  Eigen::Vector2d e_ = Eigen::Vector2d::Zero();
  double sigma_ = 1e9;
  size_t samples_ = 0, outliers_ = 0;
};

}  // namespace legslam
