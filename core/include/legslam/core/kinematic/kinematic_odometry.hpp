#pragma once
// legslam's own leg odometry from raw joints (the paper's "FK from raw joint angles" future work): foot
// positions in the base frame (LegKinematics) + contacts + an IMU attitude filter -> T_odom_base samples
// that feed the kinematic lane exactly like the gait controller's odometry would.
//
//   * attitude: gyro integration with a small accelerometer tilt correction (complementary filter); the
//     odom frame is gravity-aligned, yaw starts at 0 (or at setInitialPose); the gyro bias is the mean gyro of
//     the standing start (the body cannot turn while all feet stand still); the accelerometer's horizontal
//     bias and the IMU's mounting error stay in the tilt (no IMU + legs estimator can observe them), and
//     the contact chain climbs by that tilt times the distance walked;
//   * position by stance-foot anchoring: a stance foot does not move in the world, so between two samples
//     the base moves by R_prev * p_foot_prev - R * p_foot (world frame); stance feet are averaged with
//     contact-quality weights; with no usable stance foot the base coasts on the IMU-predicted velocity;
//   * slip detection: the body velocity a stance foot implies, -R (v_foot + w x p_foot), is compared with
//     the IMU-propagated body velocity (integrated specific force, pulled toward the legs' velocity with a
//     time constant); a foot disagreeing by more than slip_velocity is flagged, excluded from the average,
//     and counted once per slip;
//   * contact-quality covariance: each foot's weight grows with its force margin above the break threshold
//     and shrinks with its velocity disagreement; the published covariance grows per step by a variance
//     divided by the summed weight (fewer, lighter or less consistent stance feet -> larger noise).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include "legslam/core/imu/imu_types.hpp"
#include "legslam/core/kinematic/contact_detector.hpp"
#include "legslam/core/kinematic/leg_kinematics.hpp"
#include "legslam/core/measurements.hpp"

namespace legslam {

struct KinematicOdometryConfig {
  ContactDetectorConfig contact;  ///< hysteresis on foot force (or contact flags)
  Pose3 base_imu;                 ///< T_base_imu (the lever arm's accelerations are removed)
  Eigen::Vector3d gravity{0.0, 0.0, -9.80665};  ///< world frame, m/s^2
  double tilt_gain = 0.5;         ///< 1/s, accelerometer correction of roll/pitch (0 = gyro only)
  double tilt_accept = 0.15;      ///< the correction is used while | |a| / g - 1 | stays below this
  double accel_filter_time = 0.1; ///< s, low-pass of the body acceleration removed from the accelerometer
  double gyro_bias_time = 0.0;    ///< s, gyro bias learnt while standing still with this time constant (0 = off:
                                  ///< on the simulated trot it mistook slow body turns for bias)
  double static_foot_velocity = 0.01;  ///< m/s, stance feet slower than this in the base frame mean standing
  double static_gyro = 0.05;      ///< rad/s, and the bias-corrected gyro must stay below this
  double static_hold_time = 0.5;  ///< s, standing must last this long before the bias is learnt
  /// Take the gyro bias as the mean gyro over the standstill before the robot first walks (the usual standing
  /// start), leaving out its last start_gyro_bias_margin s: the body starts to move before the feet do. An
  /// unremoved roll/pitch gyro bias tilts the attitude filter by bias / tilt_gain, and the tilt turns into
  /// elevation drift (simulated full loops, seeds 1 and 2: mean |dz| of the FK lane 2.90 m without, 1.20 m
  /// with). A run that never stands still keeps a zero bias.
  bool start_gyro_bias = true;
  double start_gyro_bias_margin = 0.5;  ///< s
  double settle_time = 0.02;      ///< s after touchdown before a foot anchors the base
  double slip_velocity = 0.35;    ///< m/s, stance-foot velocity disagreement flagged as a slip
  double velocity_blend_time = 0.2;  ///< s, the IMU-propagated reference velocity follows the legs this slowly
  double full_weight_force = 80;  ///< N, force at which a stance foot gets full weight (margin above break)
  double min_weight = 0.05;       ///< weight floor of a stance foot (keeps weak contacts usable)
  // Covariance growth of the published odometry (ROS order x y z rx ry rz), per unit weight.
  double sigma_xy_per_m = 0.03;   ///< m of horizontal error per m travelled
  double sigma_z_per_m = 0.01;    ///< m of vertical error per m travelled
  double sigma_pos_per_sqrt_s = 0.002;  ///< m / sqrt(s) random walk, standing or moving
  double sigma_rot_per_sqrt_s = 0.002;  ///< rad / sqrt(s) attitude random walk
  double coast_sigma_per_s = 0.2; ///< m/s of extra position noise while coasting without stance feet
  /// s: a gap without anchoring feet shorter than this (a trot's hand-over between diagonal pairs) keeps the
  /// legs' last velocity; longer gaps (flight, all feet slipping) coast on the IMU. The IMU's velocity carries
  /// the uncorrected accelerometer bias, and coasting on it at every hand-over made elevation drift
  /// (simulated factory 250 m: dz 0.64 m vs 0.03 m from the controller's odometry).
  double coast_hold_time = 0.15;
};

/// The contact measurement of one foot at a sample: a force, a flag, or both.
struct FootContact {
  double force = std::numeric_limits<double>::quiet_NaN();  ///< normal force, N (NaN: unknown)
  std::optional<bool> flag;                                  ///< contact decided elsewhere (wins over force)
};

struct FootStatus {
  bool contact = false;  ///< after hysteresis
  bool anchoring = false;  ///< used for the position update at this sample
  bool slip = false;     ///< flagged: velocity disagrees with the body motion
  double weight = 0.0;   ///< contact-quality weight (0 in swing)
  double force = 0.0;    ///< N, as measured (NaN when unknown)
  Eigen::Vector3d p_world{Eigen::Vector3d::Zero()};  ///< foot in the odom frame
  Eigen::Vector3d velocity_error{Eigen::Vector3d::Zero()};  ///< implied minus predicted body velocity, m/s
};

/// The outcome of one joint sample.
struct KinematicStep {
  LegOdometry odometry;  ///< T_odom_base, body twist, covariance (ROS order)
  std::vector<FootStatus> feet;
  int stance_feet = 0;   ///< feet in contact
  int anchoring_feet = 0;
  bool coasting = false;  ///< no usable stance foot: the position followed the IMU prediction
  /// Ground heights (odom z) under the anchoring stance feet at this sample.
  std::vector<double> ground_heights;
};

struct KinematicOdometryStats {
  size_t samples = 0, imu = 0;
  size_t slips = 0;          ///< slip events (a foot's flag rising)
  size_t slip_samples = 0;   ///< foot-samples flagged
  size_t coasting_samples = 0;
  size_t contact_switches = 0;
};

class KinematicOdometry {
 public:
  /// feet: how many feet every sample carries. Throws legslam::Error on an invalid config.
  KinematicOdometry(const KinematicOdometryConfig& config, size_t feet);

  /// Starts the odom frame at this base pose instead of (level from the first accelerometer sample, yaw 0).
  void setInitialPose(const Pose3& T_odom_base);
  /// IMU sample in the IMU frame; call in time order, interleaved with addFeet.
  void addImu(const ImuSample& sample);
  /// IMU biases (IMU frame) to remove from the samples from now on, e.g. the estimator's current estimate:
  /// an uncorrected accelerometer bias tilts the attitude, and the tilt turns into elevation drift.
  void setImuBias(const ImuBias& bias) { imu_bias_ = bias; }
  /// One joint sample's foot kinematics and contacts (same size as `feet`). Throws legslam::Error on a
  /// size mismatch.
  KinematicStep addFeet(double t, const std::vector<FootKinematics>& feet, const std::vector<FootContact>& contacts);

  const KinematicOdometryStats& stats() const { return stats_; }
  const KinematicOdometryConfig& config() const { return config_; }

 private:
  struct FootMemory {
    ContactDetector detector;
    bool was_contact = false;
    bool slip = false;
    double touchdown = -std::numeric_limits<double>::infinity();
    Eigen::Vector3d p_base_prev{Eigen::Vector3d::Zero()};
  };
  void initializeAttitude(const Eigen::Vector3d& acc_base);

  KinematicOdometryConfig config_;
  std::vector<FootMemory> memory_;
  KinematicOdometryStats stats_;
  bool attitude_ready_ = false;
  bool pose_given_ = false;
  Eigen::Quaterniond q_world_base_{Eigen::Quaterniond::Identity()};
  Eigen::Quaterniond q_prev_{Eigen::Quaterniond::Identity()};  ///< attitude at the previous joint sample
  Eigen::Vector3d p_world_base_{Eigen::Vector3d::Zero()};
  Eigen::Vector3d v_world_{Eigen::Vector3d::Zero()};
  Eigen::Vector3d gyro_bias_{Eigen::Vector3d::Zero()};   ///< base frame
  ImuBias imu_bias_;  ///< external bias estimate removed from the IMU samples
  double static_since_ = std::numeric_limits<double>::quiet_NaN();
  double last_anchor_t_ = -std::numeric_limits<double>::infinity();  ///< last sample with anchoring feet
  bool static_ = false;                                     ///< the last joint sample found the robot standing
  bool stood_ = false, walked_ = false;  ///< start_gyro_bias: stood still / moved after standing
  struct GyroBin {
    double t_end;
    Eigen::Vector3d sum;
    size_t n;
  };
  std::vector<GyroBin> start_gyro_;  ///< gyro sums of the standing start in 0.1 s bins
  Eigen::Vector3d v_ref_{Eigen::Vector3d::Zero()};        ///< IMU-propagated body velocity, world
  Eigen::Vector3d a_kin_world_{Eigen::Vector3d::Zero()};  ///< filtered body acceleration, world
  Eigen::Vector3d omega_base_{Eigen::Vector3d::Zero()};
  Eigen::Vector3d acc_base_{Eigen::Vector3d::Zero()};  ///< latest specific force, base frame
  bool have_acc_ = false;
  double last_imu_t_ = std::numeric_limits<double>::quiet_NaN();
  double last_t_ = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix<double, 6, 1> variance_{Eigen::Matrix<double, 6, 1>::Zero()};  ///< ROS order
};

}  // namespace legslam
