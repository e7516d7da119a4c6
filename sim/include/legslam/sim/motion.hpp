#pragma once
// Legged-robot body motion along a world's loop: a quadruped trotting at about 1 m/s with a smooth speed
// profile (start from rest, short stops, slower in turns, stop at the end; laps repeat the loop), heading along the path tangent,
// body height above the terrain with trot bounce, and roll/pitch from the gait and from the slope.
//
// Smoothness: position and orientation are C2 in time (cubic B-splines in arc length composed with a quintic
// Hermite arc-length profile s(t)), so velocity, acceleration, angular velocity and angular acceleration are
// continuous and are evaluated ANALYTICALLY (chain rule through the splines, no finite differences): the IMU
// simulated from them is exactly consistent with pose(t) up to floating-point rounding.
#include <Eigen/Core>
#include <functional>
#include <vector>

#include "legslam/core/math/pose3.hpp"

namespace legslam::sim {

class World;

struct MotionConfig {
  double cruise_speed = 1.0;          ///< m/s on straight segments
  double max_accel = 0.4;             ///< m/s^2, speeding up
  double max_decel = 0.4;             ///< m/s^2, braking for turns and stops
  double turn_lateral_accel = 0.15;   ///< m/s^2, speed limit in turns: v <= sqrt(a_lat * radius)
  double min_turn_speed = 0.4;        ///< m/s, turns never force the speed below this
  int stops = 3;                      ///< short stops spread evenly along the loop (not at start/end)
  int laps = 1;                       ///< times round the loop, with a stop at the start between laps
  double stop_duration_s = 2.5;       ///< s standing (speed < 1 cm/s) at each stop
  double start_hold_s = 2.0;          ///< s standing still before walking (IMU initialization)
  double end_hold_s = 2.0;            ///< s standing still after arriving
  double speed_smoothing_s = 0.3;     ///< s, Gaussian sigma applied to the speed profile (jerk limit)
  double path_smoothing_m = 0.5;      ///< m, Gaussian sigma applied to the loop waypoints
  double heading_smoothing_m = 1.0;   ///< m, Gaussian sigma applied to the tangent heading
  double terrain_smoothing_m = 0.5;   ///< m, Gaussian sigma applied to terrain height and slope along the path
  double body_height = 0.45;          ///< m, base above the terrain under the footprint
  double gait_frequency_hz = 2.0;     ///< trot stride frequency; bounce and roll/pitch oscillate at it
  double bounce_amplitude = 0.015;    ///< m, vertical trot bounce (full amplitude at walking speed)
  double roll_amplitude_deg = 1.5;    ///< gait roll oscillation
  double pitch_amplitude_deg = 1.0;   ///< gait pitch oscillation
  double gait_full_speed = 0.3;       ///< m/s above which the gait oscillations have full amplitude
  double footprint_half_length = 0.19;  ///< m, hips ahead/behind the base (slope estimation)
  double footprint_half_width = 0.13;   ///< m, feet left/right of the base (slope estimation)
};

/// Full kinematic state at one time.
struct BodyState {
  Pose3 pose;                      ///< T_world_base
  Eigen::Vector3d velocity;        ///< world frame, m/s
  Eigen::Vector3d acceleration;    ///< world frame, m/s^2 (kinematic, gravity not included)
  Eigen::Vector3d omega;           ///< angular velocity, base frame, rad/s
  Eigen::Vector3d alpha;           ///< angular acceleration, base frame, rad/s^2
  double speed_along_path = 0.0;   ///< ds/dt, m/s
  double gait_weight = 0.0;        ///< 0 standing still .. 1 trotting (scales swing height and oscillations)
};

class GaitTrajectory {
 public:
  using GroundFn = std::function<double(double, double)>;
  /// loop: closed xy polyline (first == last), roughly uniformly spaced. ground: terrain height z(x, y).
  /// Throws legslam::Error naming the field for a degenerate loop or an out-of-range config value.
  /// duration_limit_s > 0 ends the walk early (it is cut, not re-planned: the loop is then not closed).
  GaitTrajectory(const std::vector<Eigen::Vector2d>& loop, const GroundFn& ground, const MotionConfig& config = {},
                 double duration_limit_s = 0.0);
  GaitTrajectory(const World& world, const MotionConfig& config = {}, double duration_limit_s = 0.0);

  BodyState state(double t) const;
  Pose3 pose(double t) const;                       ///< T_world_base
  Eigen::Vector3d velocity(double t) const;         ///< world
  Eigen::Vector3d acceleration(double t) const;     ///< world
  Eigen::Vector3d angularVelocity(double t) const;  ///< body
  double duration() const { return duration_; }
  /// 3D length of the base's path over [0, duration] (summed at 100 Hz).
  double pathLength() const { return path_length_; }
  /// Stride phase in cycles (f * t); trot pair FL/RR is in stance when frac(phase) < 0.5.
  double gaitPhase(double t) const { return config_.gait_frequency_hz * t; }
  const MotionConfig& config() const { return config_; }

 private:
  struct Jet {
    double v = 0, d = 0, dd = 0;
  };
  struct Hermite {  // quintic Hermite on a uniform time grid: C2, analytic derivatives
    double dt = 0.01;
    std::vector<double> y, dy, ddy;
    Jet eval(double t) const;
  };
  Jet splineScalar(const std::vector<double>& ctrl, double winding, double u) const;
  void splineXY(double u, Eigen::Vector2d& p, Eigen::Vector2d& dp, Eigen::Vector2d& ddp) const;

  MotionConfig config_;
  int n_ = 0;                // control points of the periodic splines
  double ds_per_u_ = 0.5;    // arc length per spline parameter unit
  std::vector<Eigen::Vector2d> ctrl_xy_;
  std::vector<double> ctrl_heading_, ctrl_ground_, ctrl_pitch_, ctrl_roll_;
  double heading_winding_ = 0.0;
  Hermite s_of_t_, weight_of_t_;
  double duration_ = 0.0;
  double path_length_ = 0.0;
};

}  // namespace legslam::sim
