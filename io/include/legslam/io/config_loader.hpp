#pragma once
// YAML configuration: one file maps onto the config structs key by key (docs/config.md lists every key).
// Unknown keys and out-of-range values are errors that name the file and the key.
#include <string>
#include <vector>

#include "legslam/core/estimator/estimator_config.hpp"
#include "legslam/core/kinematic/kinematic_odometry.hpp"
#include "legslam/io/bag_reader.hpp"

namespace legslam::io {

/// The robot model, used by FK from raw joints.
struct RobotConfig {
  std::string urdf;                     ///< path (relative paths are resolved against the config file)
  std::vector<std::string> foot_links;  ///< foot link names in the URDF
  // --- FK leg odometry from raw joints (kinematic.source: joints) ---
  std::string base_link = "base_link";   ///< URDF link of the base frame
  std::vector<std::string> joint_names;  ///< URDF joint order of joint-state arrays that carry no names
  bool contact_flags = false;            ///< use the foot_contacts flag (position) instead of force hysteresis
  bool contact_from_effort = false;      ///< contact forces from the joint efforts (no foot_contacts topic needed)
  bool estimator_imu_bias = false;       ///< remove the estimator's current IMU bias from the FK odometry's IMU
  KinematicOdometryConfig fk;            ///< contact thresholds, slip threshold, ...
  /// "controller": the gait controller's nav_msgs/Odometry (topics.leg_odometry); "joints": legslam's FK
  /// odometry from topics.joint_states + topics.foot_contacts + IMU through the URDF.
  std::string leg_odometry_source = "controller";
};

/// How inputs reach the estimator (io/input_ordering.hpp, the online node).
struct InputConfig {
  /// s of data time a stream may lag behind the newest input before the order stops waiting for it
  double reorder_window = 2.0;
  /// legslam_node: a scan whose last point is more than this many s of data behind the newest input when its
  /// turn comes, after the node has been busy that long without a pause, is dropped (counted) so that the node
  /// catches up; 0 never drops
  double max_scan_lag = 1.0;
};

struct RunConfig {
  RunConfig();  ///< the defaults, the kinematic lane's elevation weights those of the default odometry source
  BagTopics topics{"/points_raw", "/imu/data", "/leg_odom", "", "", "", ""};
  EstimatorConfig estimator;
  RobotConfig robot;
  InputConfig input;
  std::string source;  ///< the file it was read from ("" for defaults)
};

/// Sets the kinematic lane's elevation weights (elevation_prior_sigma, lidar_climb_sigma, lidar_climb_walk,
/// lidar_z_sigma) to the defaults for robot.leg_odometry_source: a gait controller's contact chain random-walks
/// and gets loose priors under the LiDAR lane's shape, the FK chain from joints KinematicConfig's tight ones.
void useSourceElevationDefaults(RunConfig& config);

/// The LiDAR presets built in from config/lidar/*.yaml (vlp16, os1-64, ...). A config's top-level key
/// `lidar_preset: NAME` lays the preset's sections under the file's own keys, which win.
std::vector<std::string> lidarPresetNames();

/// Reads a YAML config file over the defaults; throws legslam::Error naming the file and key on any problem.
/// Each override is "section.key=value" (value in YAML, e.g. kinematic.coupling_sigmas=[1,1,1,10,10,0.05])
/// and replaces that key of the file.
RunConfig loadConfig(const std::string& path, const std::vector<std::string>& overrides = {});
/// Parses YAML text (source names it in errors).
RunConfig parseConfig(const std::string& yaml_text, const std::string& source,
                      const std::vector<std::string>& overrides = {});
/// The effective configuration as YAML (every key, defaults included), loadable by loadConfig.
std::string dumpConfig(const RunConfig& config);

}  // namespace legslam::io
