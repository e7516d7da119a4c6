#pragma once
// The whole estimator's configuration: one struct per module, each with documented defaults.
// io/config_loader maps the YAML file onto these key by key (docs/config.md lists every key).
#include "legslam/core/estimator/keyframe_retirement.hpp"
#include "legslam/core/estimator/lidar_tracker.hpp"
#include "legslam/core/estimator/loop_closure.hpp"
#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/imu/imu_types.hpp"
#include "legslam/core/kinematic/kinematic_lane.hpp"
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
  RetirementConfig retirement;     ///< which old keyframes release their clouds (keyframe_retirement.hpp)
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
  RevisitConfig revisit;
  GnssConfig gnss;
};

/// The config with the front end settled for the sensor: features.method kAuto resolved from lidar.pattern,
/// and no minimum edge count for the point extractor (it yields planes only). The estimator applies it.
EstimatorConfig withResolvedFrontEnd(EstimatorConfig config);

}  // namespace legslam
