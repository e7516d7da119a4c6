#pragma once
// How well the LiDAR-inertial lane knows where it is, scan by scan: the covariance of the LiDAR pose, carried
// along the IMU prediction and shrunk by each accepted match (a Kalman filter on the pose alone), and from it
// the match's prior, the consistency of a match with the prediction, the weight of the LiDAR factor, whether
// a keyframe is certain enough to join the map, and the lost / tracking state.
//
// Why a prior: on sparse natural terrain (a park's grass and trees) the scene pins yaw and the horizontal
// position only to a few tenths of a degree and centimetres per scan, while the IMU predicts them ten times
// better over a tenth of a second. A match that weighs both (MAP) instead of freezing "degenerate" directions
// above a fixed threshold neither jumps in the weak directions nor depends on where the threshold lies
// (docs/results.md, "Natural terrain").
#include "legslam/core/lidar/scan_matcher.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam {

struct LidarTrackingConfig {
  bool imu_prior = true;           ///< match = MAP estimate with the IMU prediction as a prior (false: freeze
                                   ///< degenerate directions and use fixed-sigma LiDAR factors, as LIO-SAM)
  /// m, sigma of one point-to-feature residual. Above the range noise (2-3 cm): consecutive scans see the map's
  /// and the scene's errors alike, so their information is not independent (park recording end error 0.150 m
  /// at 0.05, 0.138 m at 0.1; the simulated park and city loops as good or better).
  double point_sigma = 0.1;
  /// rad/sqrt(s), growth of the pose's uncertainty between scans (rotation). Looser than a MEMS gyro's noise
  /// density on purpose: a prior that outweighs the scan in rotation makes the LiDAR factors echo the
  /// prediction's rotation, and the back end's corrections (GNSS on the 250 m factory loop: end error 0.03 m
  /// at 0.005, 0.29 m at 0.002) no longer reach the front end. The park recording prefers 0.002 (0.14 m).
  double prior_rot_rate = 0.005;
  double prior_trans_rate = 0.05;  ///< m/sqrt(s), ... (translation: velocity errors of the prediction)
  bool information_weighted = true;  ///< LiDAR factor covariance = sigmas^2 + the match's own covariance
  double map_max_sigma_rot = 0.01;   ///< rad, a keyframe joins the map only when its pose is this certain
  double map_max_sigma_trans = 0.05;  ///< m, ...
  /// A match whose correction of the prediction has a Mahalanobis distance^2 (under the prediction's
  /// covariance) above this says the prediction was off: the match is repeated with the prior weakened to fit
  /// (LidarTracker::distrustPrediction), and the scan, not the prediction, decides.
  double max_innovation = 100.0;
  double lost_after_s = 0.5;  ///< s without an accepted match: an episode starts (the LiDAR lane is lost)
  /// Growth of the pose's uncertainty over an IMU gap, per second of gap: the motion there is extrapolated.
  double gap_rot_rate = 0.5;    ///< rad/s
  double gap_trans_rate = 1.0;  ///< m/s
};

class LidarTracker {
 public:
  explicit LidarTracker(const LidarTrackingConfig& config) : config_(config) {}

  /// Starts at a known pose with covariance `cov` (right tangent of T_world_lidar).
  void reset(const Matrix6d& cov) { cov_ = cov; }

  /// The prediction for this scan: the last scan's covariance carried from `last` to `guess` (T_world_lidar,
  /// guess = last * increment) and grown over dt, and much more over `imu_gap` s that the IMU did not cover
  /// (the increment was extrapolated there). Returns the matcher's prior (used when config().imu_prior).
  MatchPrior predict(const Pose3& last, const Pose3& guess, double dt, double imu_gap = 0.0);

  /// Mahalanobis distance^2 of the match's correction (guess to match) under the predicted covariance.
  double innovation(const Pose3& guess, const Pose3& match) const;
  /// The prediction was worse than its covariance said (an innovation far above the gate: after an IMU gap, a
  /// velocity gone wrong): its covariance is scaled so that this innovation becomes typical (6 dof), and the
  /// weaker prior is returned for matching again.
  MatchPrior distrustPrediction(double innovation);

  /// After this scan: `m` is the accepted match (its information shrinks the covariance), or null when the
  /// scan was not registered (the prediction's covariance carries on).
  void update(const MatchResult* accepted);

  /// The back end moved the current pose by xi (right tangent of T_world_lidar): a keyframe update, a GNSS fix,
  /// a loop closure. The next prediction starts from the moved pose, which is no more certain than the move was
  /// large: the covariance grows by xi xi^T, so that the scans may realign to the map in that direction.
  void poseMoved(const Vector6d& xi) { cov_ += xi * xi.transpose(); }

  /// Square-root information of the LiDAR-odometry factor for an accepted match: the configured floor sigmas
  /// (base frame) plus the match's own covariance carried from the LiDAR to the base frame.
  Matrix6d factorSqrtInformation(const MatchResult& m, const Pose3& T_lidar_base, const Vector6d& floor_sigmas) const;

  /// Largest standard deviations of the current pose, rad and m.
  double sigmaRot() const;
  double sigmaTrans() const;
  /// The current pose is certain enough for its keyframe to join the map.
  bool wellLocalized() const;

  const LidarTrackingConfig& config() const { return config_; }
  const Matrix6d& covariance() const { return cov_; }

 private:
  LidarTrackingConfig config_;
  Matrix6d cov_ = Matrix6d::Identity() * 1e-8;
  Matrix6d pred_ = Matrix6d::Identity() * 1e-8;      ///< predicted covariance of the current scan
  Matrix6d pred_inv_ = Matrix6d::Identity() * 1e8;
};

}  // namespace legslam
