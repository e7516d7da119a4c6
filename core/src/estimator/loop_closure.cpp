#include "legslam/core/estimator/loop_closure.hpp"

#include <algorithm>
#include <limits>

#include "legslam/core/lidar/local_map.hpp"
#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

LoopDetector::LoopDetector(const LoopClosureConfig& config, const MatcherConfig& matcher, const Pose3& T_base_lidar,
                           double edge_leaf, double surf_leaf)
    : config_(config), matcher_(matcher), T_base_lidar_(T_base_lidar), edge_leaf_(edge_leaf), surf_leaf_(surf_leaf) {}

int LoopDetector::findCandidate(const std::vector<LoopKeyframe>& keyframes) const {
  if (keyframes.size() < 2) return -1;
  const LoopKeyframe& now = keyframes.back();
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < keyframes.size(); ++i) {
    if (now.t - keyframes[i].t < config_.min_time_gap) break;  // keyframes are in time order
    if (now.path_length - keyframes[i].path_length < config_.min_path_gap) break;
    const double d = (keyframes[i].T_world_base.t - now.T_world_base.t).norm();
    if (d <= config_.search_radius && d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

LocalMap LoopDetector::candidateSubmap(const std::vector<LoopKeyframe>& keyframes, int candidate) const {
  // The candidate's neighbours in time, placed by their current estimates.
  const LoopKeyframe& now = keyframes.back();
  const int n = static_cast<int>(keyframes.size()) - 1;
  const int lo = std::max(0, candidate - config_.submap_keyframes);
  const int hi = std::min(n - 1, candidate + config_.submap_keyframes);
  std::vector<Eigen::Vector3f> edges, planes;
  for (int i = lo; i <= hi; ++i) {
    const LoopKeyframe& kf = keyframes[static_cast<size_t>(i)];
    // Only the old visit.
    if (now.t - kf.t < config_.min_time_gap || now.path_length - kf.path_length < config_.min_path_gap) continue;
    const Pose3 T = kf.T_world_base * T_base_lidar_;
    const Eigen::Matrix3f R = T.R().cast<float>();
    const Eigen::Vector3f t = T.t.cast<float>();
    for (const auto& p : kf.features->edges) edges.push_back(R * p + t);
    for (const auto& p : kf.features->planes) planes.push_back(R * p + t);
  }
  LocalMap map;
  map.build(voxelDownsample(edges, edge_leaf_), voxelDownsample(planes, surf_leaf_));
  return map;
}

LoopAttempt LoopDetector::measure(const std::vector<LoopKeyframe>& keyframes, int candidate, const MatchResult& m,
                                  double gate) const {
  LoopAttempt a;
  a.candidate = candidate;
  a.gate = gate;
  if (!m.ok || m.degenerate) return a;
  const LoopKeyframe& now = keyframes.back();
  a.registered = true;
  a.rmse = m.rmse;
  const Pose3 corrected = m.pose * T_base_lidar_.inverse();
  a.correction = (corrected.t - now.T_world_base.t).norm();
  a.T_candidate_newest = keyframes[static_cast<size_t>(candidate)].T_world_base.inverse() * corrected;
  return a;
}

LoopAttempt LoopDetector::track(const std::vector<LoopKeyframe>& keyframes, int candidate, double gate) const {
  const MatchResult m = fineRegistration(*keyframes.back().features, candidateSubmap(keyframes, candidate),
                                         keyframes.back().T_world_base * T_base_lidar_);
  LoopAttempt a = measure(keyframes, candidate, m, gate);
  a.accepted = a.registered && a.rmse <= config_.max_rmse && a.correction <= a.gate;
  return a;
}

LoopAttempt LoopDetector::verify(const std::vector<LoopKeyframe>& keyframes, int candidate) const {
  const LoopKeyframe& now = keyframes.back();
  const LocalMap map = candidateSubmap(keyframes, candidate);
  const MatchResult m = registerFrom(*now.features, map, now.T_world_base * T_base_lidar_);
  const double gate = std::max(config_.gate_min, config_.gate_fraction * (now.path_length - keyframes[candidate].path_length));
  LoopAttempt a = measure(keyframes, candidate, m, gate);
  if (!a.registered || a.rmse > config_.max_rmse || a.correction > a.gate) return a;
  if (config_.ambiguity_shift > 0) {
    a.inliers = inliers(*now.features, map, m.pose);
    const double s = config_.ambiguity_shift;
    for (const Eigen::Vector3d& shift : {Eigen::Vector3d(s, 0, 0), Eigen::Vector3d(-s, 0, 0), Eigen::Vector3d(0, s, 0),
                                        Eigen::Vector3d(0, -s, 0)}) {
      Pose3 start = m.pose;
      start.t += shift;
      const MatchResult alt = registerFrom(*now.features, map, start);
      if (!alt.ok || alt.degenerate || (alt.pose.t - m.pose.t).norm() < 0.5 * s) continue;
      // An alternative the odometry's drift could not explain is no rival.
      const double alt_correction = ((alt.pose * T_base_lidar_.inverse()).t - now.T_world_base.t).norm();
      if (alt_correction > a.gate) continue;
      const int alt_inliers = inliers(*now.features, map, alt.pose);
      if (alt_inliers >= config_.ambiguity_ratio * a.inliers) {
        a.ambiguous = true;
        a.alternative_inliers = alt_inliers;
        return a;
      }
    }
  }
  a.accepted = true;
  return a;
}

int LoopDetector::inliers(const FeatureCloud& features, const LocalMap& map, const Pose3& T_world_lidar) const {
  MatcherConfig c = matcher_;
  c.use_map_surfels = false;
  c.max_residual = config_.inlier_distance;
  const MatchLinearization lin = linearizeScanToMap(features, map, T_world_lidar, c);
  return lin.edges + lin.planes;
}

MatchResult LoopDetector::registerFrom(const FeatureCloud& features, const LocalMap& map, const Pose3& start) const {
  // Coarse pass with a wide neighbour search (the drift can be metres), then the usual fine pass.
  MatcherConfig coarse = matcher_;
  coarse.use_map_surfels = false;
  coarse.max_neighbor_dist = config_.coarse_search;
  coarse.max_residual = config_.coarse_search;
  coarse.robust_scale = std::max(matcher_.robust_scale, 0.3 * config_.coarse_search);
  const MatchResult m1 = ScanMatcher(coarse).match(features, map, start);
  if (!m1.ok) return m1;
  return fineRegistration(features, map, m1.pose);
}

MatchResult LoopDetector::fineRegistration(const FeatureCloud& features, const LocalMap& map, const Pose3& start) const {
  MatcherConfig fine = matcher_;
  fine.use_map_surfels = false;
  return ScanMatcher(fine).match(features, map, start);
}

LoopAttempt LoopDetector::tryClose(const std::vector<LoopKeyframe>& keyframes) const {
  const int c = findCandidate(keyframes);
  if (c < 0) return {};
  return verify(keyframes, c);
}

}  // namespace legslam
