#pragma once
// The whole estimator's configuration: one struct per module, each with documented defaults.
// io/config_loader maps the YAML file onto these key by key (docs/config.md lists every key).
#include "legslam/core/estimator/lidar_tracker.hpp"
#include "legslam/core/estimator/loop_closure.hpp"
#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/imu/imu_types.hpp"
#include "legslam/core/kinematic/leg_odometry_buffer.hpp"
#include "legslam/core/lidar/feature_extractor.hpp"
#include "legslam/core/lidar/lidar_model.hpp"
#include "legslam/core/lidar/scan_matcher.hpp"

namespace legslam {

/// Where the sensors sit on the robot: T_base_sensor.
struct Extrinsics {
  Pose3 base_lidar;  ///< T_base_lidar
  Pose3 base_imu;    ///< T_base_imu
  Eigen::Vector3d base_gnss{Eigen::Vector3d::Zero()};  ///< GNSS antenna in the base frame, m
};

/// GNSS position factors (used when topics.gnss is set), gated as LIO-SAM gates them.
struct GnssConfig {
  double max_covariance = 2.0;   ///< m^2, fixes with a larger horizontal variance are skipped (LIO-SAM: 2)
  double min_distance = 5.0;     ///< m between two keyframes given a GNSS factor (LIO-SAM: 5 m)
  double max_time_diff = 0.2;    ///< s, a fix this close to a keyframe's time is used for it
  bool use_elevation = false;    ///< also constrain z (LIO-SAM's useGpsElevation; off: GNSS z is poor)
  double default_sigma = 1.0;    ///< m, when a fix carries no covariance
  /// m travelled with fixes before the ENU frame is aligned to the map (yaw and translation, refitted at
  /// every new factor) and the first factors are added
  double align_distance = 20.0;
};

struct ImuConfig {
  ImuNoiseParams noise;             ///< continuous-time densities and gravity
  bool use_orientation = false;     ///< initialize roll/pitch from the message orientation when valid
  double init_window = 0.5;         ///< s of IMU averaged for the initial gravity alignment
  /// s: when the IMU is at rest at the first scan, initialization waits for the standstill to end (at most this
  /// long) and takes gravity and the gyro bias from all of it (imu_standstill.hpp); 0 = off (init_window only)
  double standstill_init_max = 5.0;
  double max_gap = 0.1;             ///< s, an IMU gap longer than this inside a keyframe interval is reported
  double gap_noise_scale = 50.0;    ///< noise density factor of the IMU factor across such a gap (extrapolated)
  double bias_prior_acc_sigma = 0.1;    ///< m/s^2, prior on the initial accelerometer bias
  double bias_prior_gyro_sigma = 0.01;  ///< rad/s, prior on the initial gyroscope bias
};

struct KeyframeConfig {
  double distance = 1.0;      ///< m, new keyframe after this much motion (LIO-SAM: 1 m)
  double angle = 0.2;         ///< rad, or this much rotation (LIO-SAM: 0.2 rad)
  double max_interval = 5.0;  ///< s, or this much time (keeps IMU factors short while standing)
};

struct LocalMapConfig {
  double radius = 50.0;            ///< m, keyframes this close form the submap (LIO-SAM: 50 m)
  double keyframe_density = 2.0;   ///< m, submap keyframe positions are thinned on this grid (LIO-SAM: 2 m)
  double recent_time = 10.0;       ///< s, the keyframes of the last seconds are always in the submap
  double edge_leaf = 0.2;          ///< m, submap edge voxel (LIO-SAM: 0.2)
  double surf_leaf = 0.4;          ///< m, submap plane voxel (LIO-SAM: 0.4)
  double map_leaf = 0.2;           ///< m, voxel of the saved global map
};

struct LidarOdometryConfig {
  /// sigmas of the LiDAR-odometry between factor [rot rad x3; trans m x3]
  Vector6d sigmas = (Vector6d() << 0.002, 0.002, 0.002, 0.02, 0.02, 0.02).finished();
  double degenerate_inflation = 10.0;  ///< sigma factor when the scan match was degenerate
  /// Without the IMU prior (tracking.imu_prior false): a match degenerate in more directions than this (of 6)
  /// is not used: the pose stays the IMU prediction.
  /// Such a match (a narrow view of one wall) fixes too little; accepting it would anchor the next keyframe's
  /// LiDAR factor to a pose that was mostly predicted.
  int max_degenerate_directions = 2;
  double max_speed = 5.0;              ///< m/s, a match implying more than this is rejected (divergence guard)
  double max_correction = 1.0;         ///< m, a match moving the pose further than this from the IMU guess is rejected
  /// The match's IMU prior, the LiDAR factor's weighting, map admission and the lost state (lidar_tracker.hpp).
  LidarTrackingConfig tracking;
};

/// kSymmetric (beyond the paper): the kinematic lane is coupled to the LiDAR lane in all six degrees of freedom
/// (symmetric_coupling_sigmas, body frame), and its leg-odometry steps are weighted by the odometry's own
/// covariance growth (contact quality) when it reports one.
enum class FusionMode { kOff, kSerial, kParallel, kSymmetric };

struct KinematicConfig {
  FusionMode mode = FusionMode::kParallel;
  /// World-frame z by default: on the simulated 706 m factory loop the body-frame coupling with the paper's
  /// loose sigmas let the kinematic lane drift tens of metres sideways, and its body-frame z then mixed that
  /// offset with the tilt (max |dz| 3.8 m); the world-frame coupling held it to 0.15 m (docs/results.md).
  CouplingFrame coupling_frame = CouplingFrame::kWorld;
  /// Coupling sigmas [rot x3 rad; trans x3 m] of the body-frame variant: tight on z, loose elsewhere (the
  /// paper's selective noise).
  Vector6d body_coupling_sigmas = (Vector6d() << 1.0, 1.0, 1.0, 10.0, 10.0, 0.02).finished();
  /// ... and of the world-frame variant: only world z is meant to couple; the other five are nearly free (they
  /// only fix the kinematic lane's gauge), so the lane's own horizontal drift never pulls the LiDAR lane.
  Vector6d world_coupling_sigmas = (Vector6d() << 10.0, 10.0, 10.0, 1000.0, 1000.0, 0.02).finished();
  const Vector6d& couplingSigmas() const {
    return coupling_frame == CouplingFrame::kBody ? body_coupling_sigmas : world_coupling_sigmas;
  }
  /// Coupling sigmas of the symmetric mode [rot x3 rad; trans x3 m], body frame: all six axes count.
  Vector6d symmetric_coupling_sigmas = (Vector6d() << 0.01, 0.01, 0.01, 0.05, 0.05, 0.02).finished();
  /// Floor on the covariance-derived step sigmas of the symmetric mode [rot; trans] (a step that the
  /// odometry calls perfect still has this much noise).
  Vector6d min_step_sigmas = (Vector6d() << 0.002, 0.002, 0.002, 0.01, 0.01, 0.005).finished();
  /// leg-odometry between-factor sigmas per keyframe step [rot; trans]
  Vector6d odometry_sigmas = (Vector6d() << 0.01, 0.01, 0.02, 0.05, 0.05, 0.01).finished();
  bool elevation_priors = true;
  double elevation_prior_sigma = 0.05;  ///< m, elevation prior on y_k from the contact-chain height
  LegOdometryBufferConfig buffer;       ///< time offset, gaps, resets
};

struct EstimatorConfig {
  LidarModel lidar;
  FeatureConfig features;
  MatcherConfig matcher;
  ImuConfig imu;
  Extrinsics extrinsics;
  KeyframeConfig keyframes;
  LocalMapConfig map;
  LidarOdometryConfig lidar_odometry;
  SmootherConfig smoother;
  KinematicConfig kinematic;
  LoopClosureConfig loop;
  GnssConfig gnss;
};

const char* toString(FusionMode mode);
FusionMode fusionModeFromString(const std::string& s);  ///< throws legslam::Error for an unknown name

}  // namespace legslam
