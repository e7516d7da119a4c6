#pragma once
// Scan-to-map registration of edge and planar features (LOAM / LIO-SAM style) on SE(3), with degeneracy
// detection: directions the scene does not constrain are not updated and are reported.
//
// Typical use per scan: deskewScan -> FeatureExtractor::extract -> ScanMatcher::match against a LocalMap built
// from the surrounding keyframes' world-frame features (voxelDownsample'd; LocalMap::usePlaneSurfels once, and
// its surfels are fitted as matches need them) with the IMU-predicted pose as the initial guess.
// MatchResult::information is J^T W J for residuals in metres with unit sigma: divide it by the variance of
// a residual (e.g. rmse^2, or a configured sigma^2) to weight a LiDAR odometry factor, and treat the
// degenerate_directions as unobserved.
#include <vector>

#include "legslam/core/lidar/feature_extractor.hpp"
#include "legslam/core/lidar/local_map.hpp"
#include "legslam/core/lidar/plane_fit.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam {

struct MatcherConfig {
  int max_iterations = 30;           ///< Gauss-Newton steps at most (LIO-SAM: 30)
  /// Gauss-Newton steps on fixed correspondences between two neighbour searches; the search is repeated until a
  /// fresh search no longer moves the pose. 1 = search before every step (as LIO-SAM); larger saves searches.
  int steps_per_association = 4;
  int knn = 5;                       ///< neighbours per feature (LIO-SAM: 5)
  double max_neighbor_dist = 1.0;    ///< the k-th neighbour must be this close, m (LIO-SAM: 1 m)
  double line_eigen_ratio = 3.0;     ///< edge neighbours form a line when the largest eigenvalue is this many times the middle one
  PlaneFitConfig plane_fit;          ///< checks on the neighbours' plane fit
  /// When the map has plane surfels (LocalMap::usePlaneSurfels), match each planar feature to the surfel of
  /// its nearest map point (1-NN) instead of fitting its k neighbours (LIO-SAM's way).
  bool use_map_surfels = true;
  double robust_scale = 0.1;         ///< Cauchy kernel scale on point-to-line / point-to-plane distance, m
  double max_residual = 1.0;         ///< correspondences with a larger distance are dropped, m
  /// Eigenvalue of the unweighted J^T J (first iteration; one row per matched feature, residuals in m, tangent
  /// [rad; m]) below which a direction is degenerate. LIO-SAM uses 100 on scans with several thousand features; legslam matches ~1000 downsampled
  /// features of a 16-ring scan, where 100 flags well-constrained streets as degenerate (measured on the
  /// simulated factory loop: 417 of 923 scans, ATE 1.05 m; with 25: none, ATE 0.03 m).
  double degeneracy_threshold = 25.0;
  int min_edges = 10;                ///< fewer edge features than this: the scan is not matched (ok = false)
  int min_planes = 100;              ///< fewer planar features than this: not matched
  int min_matches = 50;              ///< fewer valid correspondences than this: the match is not ok (LIO-SAM: 50)
  double convergence_rot = 0.05 * 3.14159265358979323846 / 180.0;  ///< stop when the update rotates less, rad (0.05 deg)
  double convergence_trans = 0.0005;  ///< and translates less, m (0.05 cm)
  /// A fresh neighbour search confirms convergence when its first step is below this many times the two
  /// tolerances above (1 = as tight as the steps between searches). 4 saves a third of the searches; on the
  /// full simulated loops (factory 706 m, cocopark 606 m, modes off and parallel) ATE moved by -10 % to +3 %
  /// and dz by under 5 mm, while the runs got 11-45 % faster (docs/performance.md).
  double confirm_factor = 4.0;
  /// Skip a feature's neighbour search when the pose moved so little since its last search in the same match
  /// that the same neighbours are provably still the nearest (kept within a margin below the distance of the
  /// next nearest point), and an edge feature's line fit when its neighbours come back the same and in the same
  /// order. Exact: the result is the same as with fresh searches and fits; it only saves time.
  bool reuse_neighbours = true;
  /// Threads for the neighbour search (TBB); 1 = serial. Results do not depend on it (bench_lidar measures
  /// what it pays).
  int threads = 1;
};

struct MatchResult {
  Pose3 pose;  ///< T_world_sensor
  bool converged = false;
  bool degenerate = false;
  int iterations = 0;
  int edge_matches = 0, plane_matches = 0;
  Vector6d eigenvalues = Vector6d::Zero();  ///< of the unweighted J^T J at the first iteration, ascending
  Matrix6d degenerate_directions = Matrix6d::Zero();  ///< columns: unit eigenvectors of the degenerate directions, rest zero
  int degenerate_count = 0;                ///< number of degenerate directions
  /// J^T W J at the solution (last linearization), [rot; trans] tangent on the right, residuals in m, unit sigma
  Matrix6d information = Matrix6d::Zero();
  double rmse = 0;  ///< weighted RMS point-to-feature distance at the solution, m
  /// Per-feature neighbour searches made and skipped over all iterations, counted while
  /// MatcherConfig::reuse_neighbours is on (0 otherwise).
  int searches = 0, searches_reused = 0;
  bool ok = false;  ///< enough features and matches
};

/// Normal equations of one linearization of the robust scan-to-map cost at a pose (the correspondences are
/// searched at that pose). cost = sum of (s^2/2) log(1 + d^2/s^2) over the point-to-line and point-to-plane
/// distances d (Cauchy, s = robust_scale); g is its gradient and H the Gauss-Newton J^T W J with respect to
/// the right perturbation T * Exp([phi; rho]).
struct MatchLinearization {
  Matrix6d H = Matrix6d::Zero();
  Matrix6d H_geometric = Matrix6d::Zero();  ///< unweighted J^T J of the same correspondences
  Vector6d g = Vector6d::Zero();
  double cost = 0;
  double weighted_sq = 0, weight_sum = 0;  ///< sum of w d^2 and of w (for the weighted RMS)
  int edges = 0, planes = 0;               ///< correspondences used
};

MatchLinearization linearizeScanToMap(const FeatureCloud& scan_sensor, const LocalMap& map,
                                      const Pose3& T_world_sensor, const MatcherConfig& config);

/// How one feature matches the map at a pose.
struct FeatureMatch {
  bool matched = false;  ///< it has a correspondence within MatcherConfig::max_residual
  Eigen::Vector3f direction{Eigen::Vector3f::Zero()};  ///< world frame: the map line's direction (edge) or plane normal
};
/// Every feature's match at T (edges, then planes; k-neighbour plane fits, not surfels), to compare two
/// alignments feature by feature.
std::vector<FeatureMatch> matchFeatures(const FeatureCloud& scan_sensor, const LocalMap& map,
                                        const Pose3& T_world_sensor, const MatcherConfig& config);

/// A Gaussian prior on the registered pose around the initial guess (the IMU prediction): the match then
/// minimizes the robust point cost plus 1/2 Log(T0^-1 T)^T information Log(T0^-1 T), so directions the scene
/// constrains weakly stay near the prediction in proportion to how uncertain it is, instead of being frozen or
/// left free. `information` is in the matcher's cost units: the prior's information times the variance of a
/// point residual (the point terms are in metres with unit sigma), tangent [rot; trans] at T0.
struct MatchPrior {
  Matrix6d information = Matrix6d::Zero();
};

class ScanMatcher {
 public:
  explicit ScanMatcher(const MatcherConfig& config);

  /// Registers the sensor-frame features to the world-frame map starting from the initial guess. With a
  /// prior, no direction is frozen (the degeneracy test still reports the weak ones).
  MatchResult match(const FeatureCloud& scan_sensor, const LocalMap& map, const Pose3& initial_T_world_sensor,
                    const MatchPrior* prior = nullptr) const;

  const MatcherConfig& config() const { return config_; }

 private:
  MatcherConfig config_;
};

/// Registration of an unorganized source cloud to an unorganized target cloud (no rings): both are
/// voxel-downsampled, all points are planar features, normals come from the target's neighbours (surfels).
/// Returns T_target_source.
MatchResult registerUnorganized(const std::vector<Eigen::Vector3f>& source, const std::vector<Eigen::Vector3f>& target,
                                const Pose3& initial_T_target_source, double source_leaf = 0.5,
                                double target_leaf = 0.25, MatcherConfig config = {});

}  // namespace legslam
