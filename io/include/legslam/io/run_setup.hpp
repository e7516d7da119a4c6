#pragma once
// What a run sets up and writes, shared by `legslam run` (apps/) and the online node (ros/): the topics it
// reads for a config, the FK leg odometry from raw joints, and the output files of DESIGN.md's contract.
#include <optional>
#include <string>

#include "legslam/core/estimator/estimator.hpp"
#include "legslam/io/config_loader.hpp"
#include "legslam/io/robot_model.hpp"

namespace legslam::io {

/// The topics a run of `config` reads (the controller's odometry is dropped when the kinematic lane is off or
/// FK replaces it; joints and contacts are dropped unless FK is on), and the FK leg odometry when the config
/// asks for it (robot.leg_odometry_source: joints). Throws Error naming the config when FK lacks its inputs.
struct RunInputs {
  BagTopics topics;
  std::optional<LegOdometryFromJoints> fk;
};
RunInputs runInputsFor(const RunConfig& config);

struct RunOutputOptions {
  std::string out_dir;
  bool write_map = true;
  double map_leaf = 0.0;               ///< voxel of map.pcd, m; 0: the config's map.map_leaf
  bool write_keyframe_clouds = false;  ///< also DIR/keyframe_clouds/NNNNNN.pcd and their poses
};

/// Writes trajectory.tum (the given, final trajectory), trajectory_online.tum, keyframes.tum,
/// kinematic_lane.tum (when the lane ran), scans.csv and, as asked, map.pcd and keyframe_clouds/. Every file
/// is replaced atomically. Returns the map's point count (0 without a map).
size_t writeRunOutputs(const Estimator& estimator, const Trajectory& trajectory, const RunOutputOptions& options);

}  // namespace legslam::io
