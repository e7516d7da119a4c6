#pragma once
// The Estimator facade: measurements in (plain calls), estimates out (values). No files, no printing, no ROS.
//
//   Estimator est(config);
//   est.addImu(...); est.addLegOdometry(...); est.addScan(...);   // in any interleaving, time-ordered per sensor
//   est.finish();                                                  // final whole-graph optimization
//   est.trajectory(); est.keyframePoses(); est.globalMap(); est.diagnostics();
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "legslam/core/estimator/estimator_config.hpp"
#include "legslam/core/measurements.hpp"

namespace legslam {

/// The outcome of one processed scan.
struct ScanResult {
  double t = 0;
  Pose3 T_world_base;
  bool keyframe = false;
  bool matched = false;     ///< scan-to-map matching succeeded and was accepted
  bool degenerate = false;  ///< the match had degenerate directions
  double process_ms = 0;    ///< front end + back end time for this scan
  int degenerate_directions = 0;
  int edge_matches = 0, plane_matches = 0;
  double correction_m = 0;  ///< how far scan matching moved the pose from the IMU prediction
  Pose3 predicted;          ///< T_world_base predicted from the previous scan by the IMU (the match's guess)
  Pose3 match_pose;         ///< T_world_base the scan match found (also when refused; = predicted when not run)
  Vector6d eigenvalues = Vector6d::Zero();  ///< of the match's unweighted J^T J (ascending; MatchResult)
  int edge_features = 0, plane_features = 0;  ///< features the scan offered to the match
  double match_rmse = 0;    ///< weighted RMS point-to-feature distance at the match's solution, m
  /// Largest standard deviation of the LiDAR pose's rotation (rad) and translation (m) after this scan
  double sigma_rot = 0, sigma_trans = 0;
  /// Mahalanobis distance^2 of the match's correction under the prediction's covariance (0 when not matched)
  double innovation = 0;
};

struct EstimatorDiagnostics {
  size_t scans = 0, keyframes = 0, factors = 0;
  size_t keyframes_retired = 0;  ///< keyframes whose clouds were released (keyframe_retirement.hpp)
  size_t scans_waiting_for_imu = 0;   ///< scans dropped because no IMU covered them
  double standstill_init_s = 0;       ///< s of standstill the initial attitude and gyro bias were taken from
  size_t scans_without_time = 0;      ///< scans without per-point time (not deskewed)
  size_t degenerate_scans = 0;
  size_t failed_matches = 0;          ///< too few features or correspondences
  size_t rejected_matches = 0;        ///< implausible motion (divergence guard)
  /// matches that disagreed with the IMU prediction beyond its covariance and were repeated with a weaker prior
  size_t prediction_conflicts = 0;
  /// Episodes in which the LiDAR lane was lost: no match accepted (failed or refused as implausible) for
  /// lidar_odometry.lost_after_s; the pose was carried by the IMU (and the legs) meanwhile.
  size_t divergence_episodes = 0;
  bool lost = false;                  ///< the LiDAR lane was lost when the run ended
  size_t imu_gaps = 0;                ///< keyframe intervals with an IMU gap longer than imu.max_gap
  size_t imu_out_of_order = 0;
  KinematicLaneStats kinematic;  ///< the kinematic lane: keyframes, missing odometry, tilt, slips
  size_t leg_odometry_resets = 0;
  size_t leg_odometry_out_of_order = 0;
  std::vector<double> scan_ms;        ///< per-scan processing time
  std::vector<double> backend_ms;     ///< per-keyframe back-end update time
  /// total milliseconds per stage: deskew, features, local_map, matching, backend
  double deskew_ms = 0, features_ms = 0, local_map_ms = 0, matching_ms = 0, total_backend_ms = 0, loop_ms = 0;
  size_t max_pending_scans = 0;       ///< most scans queued waiting for IMU
  // Loop closure: keyframes with a candidate in range, registrations that converged, accepted loops, and
  // the rejections by fitness and by the drift gate.
  size_t loop_candidates = 0, loop_registered = 0, loop_closures = 0, loop_rejected_fitness = 0,
         loop_rejected_gate = 0, loop_rejected_ambiguous = 0,
         loop_rejected_inconsistent = 0,  ///< passed every test but disagreed with the registration before it
         loop_pending = 0;                ///< passed every test, no registration before it to agree with yet
  // Revisits (revisit_closer.hpp): keyframes with an old one in range, registrations that converged, those
  // refused by loop closure's tests, those refused as inconsistent with the previous one, and factors added.
  size_t revisit_candidates = 0, revisit_registered = 0, revisit_rejected = 0, revisit_inconsistent = 0,
         revisit_factors = 0;
  double revisit_ms = 0;
  // GNSS: fixes received, factors added, fixes refused by the covariance gate, and whether the ENU frame
  // was aligned to the map (it needs gnss.align_distance of travel with fixes).
  size_t gnss_fixes = 0, gnss_factors = 0, gnss_rejected_covariance = 0;
  bool gnss_aligned = false;
  std::vector<std::string> warnings;
};

class Estimator {
 public:
  explicit Estimator(const EstimatorConfig& config);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  void addImu(const ImuSample& sample);
  void addLegOdometry(const LegOdometry& odom);
  /// A GNSS position in a local ENU frame (io/gnss converts NavSatFix); time-ordered.
  void addGnss(const GnssPosition& fix);
  /// IMU bias of the newest keyframe (zero before the first one).
  ImuBias currentBias() const;
  /// Queues a scan; it is processed once the IMU covers its sweep. Returns the results of scans processed now.
  /// Taken by value: pass std::move(scan) when the caller is done with it, and the queue keeps its points
  /// without a copy.
  std::vector<ScanResult> addScan(Scan scan);
  /// Processes queued scans and runs the final whole-graph optimization. Call once at the end.
  std::vector<ScanResult> finish();

  /// Every processed scan's result, in order.
  const std::vector<ScanResult>& scanResults() const;
  /// T_world_base at every processed scan, re-anchored on the smoothed keyframes.
  Trajectory trajectory() const;
  /// T_world_base at every processed scan as estimated online (before later smoothing).
  Trajectory onlineTrajectory() const;
  /// The LiDAR lane's keyframe poses (smoothed after finish()).
  Trajectory keyframePoses() const;
  /// The kinematic lane's keyframe poses y_k (empty when the lane is off).
  Trajectory kinematicPoses() const;
  /// Every loop-closure attempt that had a candidate, in order (empty with loop closure off).
  const std::vector<LoopRecord>& loopAttempts() const;
  /// Every revisit registration tried (revisits.csv): RevisitCloser::attempts.
  const std::vector<LoopRecord>& revisitAttempts() const;
  /// Global map: keyframe clouds at their smoothed poses, voxel-downsampled; x y z intensity.
  std::vector<Eigen::Vector4f> globalMap() const;
  /// The global map at voxel `leaf` (m) instead of map.map_leaf.
  std::vector<Eigen::Vector4f> globalMap(double leaf) const;
  /// Keyframe k's deskewed cloud (downsampled at map.map_leaf) in the LiDAR frame, and T_world_lidar at k.
  const std::vector<Eigen::Vector4f>& keyframeCloud(size_t k) const;
  Pose3 keyframeLidarPose(size_t k) const;

  const EstimatorDiagnostics& diagnostics() const;
  const EstimatorConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace legslam
