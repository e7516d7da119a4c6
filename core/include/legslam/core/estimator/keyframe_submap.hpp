#pragma once
// The submap the scans are matched against: which keyframes form it (the last recent_time seconds, and within
// radius the newest keyframe of each keyframe_density cell), kept as voxel sums that follow the chosen
// keyframes and their current poses, and served as a LocalMap (k-d trees, plane surfels).
#include <vector>

#include "legslam/core/estimator/estimator_config.hpp"
#include "legslam/core/lidar/local_map.hpp"
#include "legslam/core/lidar/voxel_submap.hpp"

namespace legslam {

/// A keyframe as the submap sees it.
struct SubmapKeyframe {
  double t;
  Pose3 T_world_base;            ///< current estimate
  bool registered;               ///< its scan was matched (a predicted pose would smear its features)
  const FeatureCloud* features;  ///< lidar frame; null once retired (keyframe_retirement.hpp)
};

class KeyframeSubmap {
 public:
  KeyframeSubmap(const LocalMapConfig& map, const MatcherConfig& matcher, const Pose3& T_base_lidar)
      : map_config_(map), matcher_config_(matcher), T_base_lidar_(T_base_lidar), edges_(map.edge_leaf),
        planes_(map.surf_leaf) {}

  /// Chooses the submap's keyframes around `here` and brings the map up to date with their poses.
  void rebuild(const std::vector<SubmapKeyframe>& keyframes, const Eigen::Vector3d& here);
  const LocalMap& map() const { return map_; }
  /// Whether keyframe i's features are in the submap now.
  bool uses(int i) const { return planes_.contains(i); }

 private:
  LocalMapConfig map_config_;
  MatcherConfig matcher_config_;
  Pose3 T_base_lidar_;
  VoxelSubmap edges_, planes_;  ///< the chosen keyframes as voxel sums
  LocalMap map_;
};

}  // namespace legslam
