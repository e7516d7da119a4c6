#include "legslam/core/estimator/keyframe_submap.hpp"

#include <tsl/robin_map.h>

#include <algorithm>

#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

void KeyframeSubmap::rebuild(const std::vector<SubmapKeyframe>& keyframes, const Eigen::Vector3d& here) {
  const LocalMapConfig& mc = map_config_;
  const double newest = keyframes.empty() ? 0.0 : keyframes.back().t;
  const double cell = std::max(1e-3, mc.keyframe_density);
  tsl::robin_map<uint64_t, int, VoxelKeyHash> by_cell;  // newest keyframe per density cell
  std::vector<int> chosen;
  for (int i = static_cast<int>(keyframes.size()) - 1; i >= 0; --i) {
    const SubmapKeyframe& kf = keyframes[i];
    if (!kf.registered || !kf.features) continue;
    const Pose3& x = kf.T_world_base;
    if (newest - kf.t <= mc.recent_time) {
      chosen.push_back(i);
      continue;
    }
    if ((x.t - here).norm() > mc.radius) continue;
    if (by_cell.try_emplace(voxelKey(x.t.cast<float>(), static_cast<float>(1.0 / cell)), i).second) {
      chosen.push_back(i);
    }
  }
  std::sort(chosen.begin(), chosen.end());
  // The voxel sums follow the chosen keyframes: those that left are taken out, new ones put in, and those
  // the smoother has moved are re-placed (the fixed-lag window's; older poses stay put until a loop closes).
  // The centroids are those of merging and downsampling the keyframes afresh, at a fifth of the cost.
  for (int i : planes_.memberIds()) {
    if (std::binary_search(chosen.begin(), chosen.end(), i)) continue;
    edges_.remove(i, keyframes[i].features->edges);
    planes_.remove(i, keyframes[i].features->planes);
  }
  for (int i : chosen) {
    const Pose3 T = keyframes[i].T_world_base * T_base_lidar_;
    if (planes_.contains(i) && planes_.poseOf(i).t == T.t && planes_.poseOf(i).q.coeffs() == T.q.coeffs()) {
      continue;
    }
    edges_.move(i, keyframes[i].features->edges, T);
    planes_.move(i, keyframes[i].features->planes, T);
  }
  map_.build(edges_.centroids(), planes_.centroids());
  // A submap serves every scan until the next keyframe: a plane fitted once per map point (when a match
  // first needs it) beats a fit per feature and iteration.
  if (matcher_config_.use_map_surfels && !map_.hasPlaneSurfels()) {
    map_.usePlaneSurfels(matcher_config_.knn, matcher_config_.max_neighbor_dist, matcher_config_.plane_fit);
  }
}

}  // namespace legslam
