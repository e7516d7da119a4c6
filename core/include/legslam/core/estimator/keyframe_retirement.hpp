#pragma once
// Keyframe retirement: what keeps memory bounded by the map, not by the hours walked. A keyframe's clouds
// (its features and its downsampled cloud, ~0.1 MB) are what a long run accumulates; its pose and factors
// stay in the graph. Where the robot passes the same place again and again (laps, a patrol, standing), the
// keyframes of each keyframe_density cell of the first pass and of the latest settled pass keep their clouds:
// the first pass is the map's reference for loop closure and revisits, the latest the place as it looks now
// and what the submap uses (the newest keyframe of each cell). The passes in between release theirs.
#include <Eigen/Core>
#include <vector>

namespace legslam {

/// A keyframe as retirement sees it.
struct RetirementCandidate {
  double t;
  Eigen::Vector3d position;  ///< current estimate (world)
  bool has_clouds;           ///< not retired yet
  bool in_use;               ///< in the submap now: never retired (its features are in the voxel sums)
};

struct RetirementConfig {
  /// s, only keyframes older than this are retired (0: never retire). On three and five 706 m factory laps
  /// the final solve was as good with it as without or better (ATE 0.287 -> 0.276 m, 0.703 -> 0.238 m), memory
  /// 505 -> 448 MB and 809 -> 626 MB (docs/performance.md).
  double settle_time = 60.0;
  double pass_gap = 30.0;     ///< s, keyframes of one cell this far apart in time belong to different passes
  int pass_keyframes = 6;     ///< a kept pass keeps at most this many (standing or turning on the spot)
};

/// Indices of the keyframes whose clouds to release now (in increasing order); passes are counted on a grid
/// of `cell` metres (the submap's keyframe_density).
std::vector<int> keyframesToRetire(const std::vector<RetirementCandidate>& keyframes,
                                   const RetirementConfig& c, double cell);

}  // namespace legslam
