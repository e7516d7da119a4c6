#pragma once
// Legs of the simulated quadruped: a trot foot-placement model, analytic inverse kinematics of the leg chain in
// config/robots/quadruped.urdf, quasi-static joint efforts and contact forces, and the gait controller's FK
// leg odometry with its error sources.
//
// Leg odometry model (what an onboard gait controller publishes, nav_msgs/Odometry in frame "odom"):
//   * the odom frame coincides with the world frame at t = 0 (the estimator aligns it at its first keyframe);
//   * horizontal displacement, measured in the heading frame, is scaled by (1 + scale_error) and rotated by
//     the odometry's own yaw, which integrates the true yaw rate plus yaw_rate_bias: xy drifts like a real
//     FK odometry (a few % of the distance, a slow bend);
//   * elevation follows a contact chain: each new stance foothold's height is the previous one's plus the
//     true terrain change plus N(0, step_height_sigma), so z random-walks per step, with no gravity-axis
//     bias; each step's error is ramped in over the stance so z stays continuous;
//   * roll/pitch come from the controller's attitude filter: truth plus small white noise, plus an optional
//     constant body-fixed tilt (attitude_bias_rad) that the contact chain then sees: a controller levelling
//     with a real IMU inherits the accelerometer's bias and the IMU's mounting error as such a tilt
//     (controllerTiltFromImu), and its elevation climbs by that tilt times the distance walked;
//   * optional slips (default off): a stance foot slides back by slip_magnitude over slip_duration_s and the
//     odometry, which assumes stance feet fixed, over-reports the displacement by the same amount; with
//     slip_height, the controller's contact chain also climbs at each slip (a loaded foot sinking into soft
//     ground, taken for fixed), by 0.5-1.5 times slip_height.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "legslam/core/measurements.hpp"
#include "legslam/sim/motion.hpp"

namespace legslam::sim {

/// The leg chain of config/robots/quadruped.urdf (all in metres, base frame x forward, y left, z up).
struct LegGeometry {
  double hip_x = 0.19;         ///< hip abduction joint ahead (+) / behind (-) the base origin
  double hip_y = 0.05;         ///< hip abduction joint left (+) / right (-) of the base origin
  double hip_to_thigh_y = 0.08;  ///< lateral offset hip joint -> thigh joint (outwards)
  double thigh_length = 0.30;  ///< thigh joint -> knee (calf joint)
  double calf_length = 0.30;   ///< knee -> foot point
};

/// Leg order everywhere: FL, FR, RL, RR.
constexpr int kLegCount = 4;
const std::array<std::string, kLegCount>& legNames();
/// "FL_hip_joint", "FL_thigh_joint", "FL_calf_joint", "FR_hip_joint", ... (12 names).
std::vector<std::string> jointNames();
/// "FL_foot", "FR_foot", "RL_foot", "RR_foot".
std::vector<std::string> footNames();

/// Foot position in the base frame for joint angles q = (hip, thigh, calf) of leg `leg` (URDF chain).
Eigen::Vector3d legForwardKinematics(const LegGeometry& g, int leg, const Eigen::Vector3d& q);
/// Joint angles (knee bent backwards, calf < 0) placing the foot at p_base. A point out of reach is clamped
/// to the workspace boundary (leg straight); *reachable (optional) tells whether it was reachable.
Eigen::Vector3d legInverseKinematics(const LegGeometry& g, int leg, const Eigen::Vector3d& p_base,
                                     bool* reachable = nullptr);
/// d(foot position)/dq, central differences of legForwardKinematics (error ~1e-10).
Eigen::Matrix3d legJacobian(const LegGeometry& g, int leg, const Eigen::Vector3d& q);

struct LegSimConfig {
  double rate_hz = 200.0;              ///< leg odometry, joint states and foot contacts
  LegGeometry geometry;
  double mass = 35.0;                  ///< kg, whole robot (quasi-static contact forces and efforts)
  double swing_height = 0.08;          ///< m, apex of the swing foot arc (scaled by the gait weight)
  double stance_width_extra = 0.0;     ///< m, feet placed this much further out than the thigh joints
  // Leg odometry errors.
  double scale_error = 0.025;          ///< horizontal displacement over-reported by 2.5 %
  double yaw_rate_bias_deg_s = 0.2;    ///< deg/s added to the yaw rate the odometry integrates
  double step_height_sigma = 0.004;    ///< m, contact-chain height error per step
  double step_xy_sigma = 0.003;        ///< m, horizontal foothold error per step
  double attitude_noise_deg = 0.05;    ///< white noise on the odometry's roll and pitch
  /// rad, constant error (roll, pitch) of the controller's attitude about the base's x and y axes; the
  /// contact chain's height steps are measured through it. Default 0: the controller knows the true tilt.
  Eigen::Vector2d attitude_bias_rad{Eigen::Vector2d::Zero()};
  // Covariance the odometry publishes (ROS order x y z rx ry rz, diagonal sigmas).
  double cov_sigma_xy = 0.02, cov_sigma_z = 0.01, cov_sigma_rot = 0.01;
  // Slip events (off by default).
  double slip_rate_per_min = 0.0;      ///< Poisson rate of slips
  double slip_magnitude = 0.05;        ///< m a slipping stance foot slides back
  double slip_duration_s = 0.2;        ///< s a slip lasts
  /// m, mean height the controller's contact chain gains at each slip (uniform in 0.5-1.5 times it; 0: none).
  /// Only the controller's odometry: the joints see the foot's true motion.
  double slip_height = 0.0;
};

/// The (roll, pitch) error, rad, of an attitude filter that levels the base with the accelerometer of an IMU
/// mounted at R_base_imu_true but believed at R_base_imu_nominal, whose accelerometer has the bias acc_bias
/// (IMU frame, m/s^2), while the base stands at R_world_base: the filter takes the measured specific force for
/// "up". This is the tilt a gait controller's odometry settles to on a real robot.
Eigen::Vector2d controllerTiltFromImu(const Eigen::Matrix3d& R_world_base, const Eigen::Matrix3d& R_base_imu_true,
                                      const Eigen::Matrix3d& R_base_imu_nominal, const Eigen::Vector3d& acc_bias,
                                      double gravity);

class LegSimulator {
 public:
  /// ground: terrain height; seed: per-step errors and slip events. Throws legslam::Error naming the field.
  LegSimulator(const LegSimConfig& config, const GaitTrajectory& trajectory,
               std::function<double(double, double)> ground, uint64_t seed);

  /// Leg odometry at trajectory time t; call at increasing t (the odometry integrates). t = 0 first.
  LegOdometry odometry(double t);
  /// 12 joints (names from jointNames()): positions by IK, velocities by central differences of the IK of
  /// the smooth foot motion, efforts tau = -J^T f (f = ground reaction force on the foot, base frame).
  JointState joints(double t) const;
  /// Contacts as sensor_msgs/JointState: names footNames(), position = 1 in contact / 0 in swing,
  /// effort = normal force (N), velocity = 0.
  JointState contacts(double t) const;

  /// Foot positions in the world frame (truth, including slips).
  std::array<Eigen::Vector3d, kLegCount> footPositions(double t) const;
  /// True when leg is in contact at t.
  bool inContact(int leg, double t) const;
  /// Touchdown times of steps that carried an odometry error (both diagonal pairs), for tests.
  const std::vector<double>& stepTimes() const { return step_times_; }
  size_t slipCount() const { return slips_.size(); }
  const LegSimConfig& config() const { return config_; }

 private:
  struct Slip {
    double t0;
    int leg;
    Eigen::Vector2d direction;  // unit, world, the way the foot slides
    double height = 0.0;        // m the controller's contact chain climbs by it
  };
  Eigen::Vector3d foothold(int leg, long k) const;         // stance k of leg (precomputed)
  bool steps(int leg, long k) const;                        // swing after stance k lifts the foot
  Eigen::Vector3d nominalFoothold(int leg, long k) const;  // under the body at mid-stance, on the terrain
  Eigen::Vector3d nominalFootBase(int leg) const;
  Eigen::Vector2d slipOffset(int leg, double t) const;  // foot slide so far (world xy)
  // What all slips so far did to the controller's odometry: the slide it reads as forward motion (x) and
  // the climb of its contact chain (y).
  Eigen::Vector2d odomSlipEffect(double t) const;
  std::array<double, kLegCount> normalForces(double t) const;

  LegSimConfig config_;
  const GaitTrajectory& traj_;
  std::function<double(double, double)> ground_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<Slip> slips_;
  std::array<std::vector<Eigen::Vector3d>, kLegCount> footholds_;  // index k + 1
  std::array<std::vector<bool>, kLegCount> stepped_;              // index k + 1
  std::vector<double> step_times_;
  std::vector<Eigen::Vector3d> step_errors_;  // per step: (dx, dy) in the heading frame, dz
  std::vector<Eigen::Vector3d> step_error_sums_;  // sum of the errors of the steps before step i
  // Odometry integration state.
  bool started_ = false;
  double last_t_ = 0.0;
  Pose3 last_true_;
  double odom_yaw_ = 0.0;
  Eigen::Vector2d odom_xy_{Eigen::Vector2d::Zero()};
  double last_slip_ = 0.0;
  double tilt_z_ = 0.0;  // elevation the attitude bias has added to the contact chain so far
};

}  // namespace legslam::sim
