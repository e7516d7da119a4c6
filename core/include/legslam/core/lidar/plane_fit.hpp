#pragma once
// Plane fit to a point's map neighbours with the checks that keep LOAM-style point-to-plane matching honest.
#include <Eigen/Core>
#include <vector>

#include "legslam/core/lidar/local_map.hpp"

namespace legslam {

struct PlaneFitConfig {
  double max_residual = 0.2;  ///< every neighbour must lie this close to the fitted plane, m (LIO-SAM: 0.2)
  /// Neighbours must spread in two directions: middle eigenvalue of their covariance at least this fraction of
  /// the largest (rejects nearly collinear sets, e.g. one ring far away, whose normal is undetermined).
  double min_spread_ratio = 0.01;
  /// Smallest eigenvalue at most this fraction of the middle one (rejects sets that straddle a corner).
  double max_thickness_ratio = 0.1;
  /// At least this many neighbours on each side of their centroid along the second in-plane axis: four
  /// collinear points of one ring plus one point of another surface fit a (wrong) plane exactly. 0 = off.
  int min_side_support = 2;
};

/// Fits a plane to pts[nb.index[0..count)] (PCA). Returns false when a check fails.
bool fitPlane(const std::vector<Eigen::Vector3f>& pts, const Neighbors& nb, const PlaneFitConfig& config,
              Eigen::Vector3d* centroid, Eigen::Vector3d* normal);

/// Centroid and covariance of pts[nb.index[0..count)].
void neighbourMoments(const std::vector<Eigen::Vector3f>& pts, const Neighbors& nb, Eigen::Vector3d* mean,
                      Eigen::Matrix3d* cov);

}  // namespace legslam
