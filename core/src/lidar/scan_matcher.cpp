#include "legslam/core/lidar/scan_matcher.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

namespace {

struct NormalEquations {
  Matrix6d H = Matrix6d::Zero();
  Vector6d g = Vector6d::Zero();
  double weighted_sq = 0, weight_sum = 0;
  int edges = 0, planes = 0;
};

// Mean and covariance of the neighbours.
inline void neighbourMoments(const std::vector<Eigen::Vector3f>& pts, const Neighbors& nb, Eigen::Vector3d* mean,
                             Eigen::Matrix3d* cov) {
  mean->setZero();
  for (int j = 0; j < nb.count; ++j) *mean += pts[nb.index[j]].cast<double>();
  *mean /= nb.count;
  cov->setZero();
  for (int j = 0; j < nb.count; ++j) {
    const Eigen::Vector3d d = pts[nb.index[j]].cast<double>() - *mean;
    *cov += d * d.transpose();
  }
  *cov /= nb.count;
}

// Accumulates one residual block r (rows x 1) with Jacobian J (rows x 6) and weight w.
template <int Rows>
inline void accumulate(const Eigen::Matrix<double, Rows, 6>& J, const Eigen::Matrix<double, Rows, 1>& r, double w,
                       NormalEquations* ne) {
  ne->H.noalias() += w * J.transpose() * J;
  ne->g.noalias() += w * J.transpose() * r;
  ne->weighted_sq += w * r.squaredNorm();
  ne->weight_sum += w;
}

// Correspondences at pose T and the Gauss-Newton normal equations of the weighted point-to-line and
// point-to-plane distances with respect to a right perturbation T * Exp([phi; rho]).
NormalEquations buildNormalEquations(const FeatureCloud& scan, const LocalMap& map, const Pose3& T,
                                     const MatcherConfig& cfg) {
  NormalEquations ne;
  const Eigen::Matrix3d R = T.R();
  const Eigen::Matrix3f Rf = R.cast<float>();
  const Eigen::Vector3f tf = T.t.cast<float>();
  const int k = std::min(cfg.knn, Neighbors::kMax);
  const float max_sq = static_cast<float>(cfg.max_neighbor_dist * cfg.max_neighbor_dist);
  const double inv_scale2 = 1.0 / (cfg.robust_scale * cfg.robust_scale);
  Neighbors nb;
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;

  if (map.edgeCount() >= static_cast<size_t>(k)) {
    for (const Eigen::Vector3f& p : scan.edges) {
      const Eigen::Vector3f q = Rf * p + tf;
      map.knnEdges(q, k, &nb);
      if (nb.count < k || nb.sq_dist[k - 1] > max_sq) continue;
      neighbourMoments(map.edges(), nb, &mean, &cov);
      eig.computeDirect(cov);
      const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
      if (!(lambda(2) > cfg.line_eigen_ratio * lambda(1))) continue;
      const Eigen::Vector3d u = eig.eigenvectors().col(2);
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - u * u.transpose();
      const Eigen::Vector3d r = P * (q.cast<double>() - mean);
      const double d2 = r.squaredNorm();
      if (d2 > cfg.max_residual * cfg.max_residual) continue;
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>() = -P * R * so3::hat(p.cast<double>());
      J.rightCols<3>() = P * R;
      accumulate<3>(J, r, 1.0 / (1.0 + d2 * inv_scale2), &ne);
      ++ne.edges;
    }
  }
  if (map.planeCount() >= static_cast<size_t>(k)) {
    const double max_plane = cfg.plane_max_residual;
    for (const Eigen::Vector3f& p : scan.planes) {
      const Eigen::Vector3f q = Rf * p + tf;
      map.knnPlanes(q, k, &nb);
      if (nb.count < k || nb.sq_dist[k - 1] > max_sq) continue;
      neighbourMoments(map.planes(), nb, &mean, &cov);
      eig.computeDirect(cov);
      const Eigen::Vector3d n = eig.eigenvectors().col(0);
      bool planar = true;
      for (int j = 0; j < nb.count && planar; ++j)
        planar = std::abs(n.dot(map.planes()[nb.index[j]].cast<double>() - mean)) <= max_plane;
      if (!planar) continue;
      const double r = n.dot(q.cast<double>() - mean);
      if (std::abs(r) > cfg.max_residual) continue;
      Eigen::Matrix<double, 1, 6> J;
      const Eigen::RowVector3d nR = n.transpose() * R;
      J.leftCols<3>() = -nR * so3::hat(p.cast<double>());
      J.rightCols<3>() = nR;
      accumulate<1>(J, Eigen::Matrix<double, 1, 1>(r), 1.0 / (1.0 + r * r * inv_scale2), &ne);
      ++ne.planes;
    }
  }
  return ne;
}

}  // namespace

ScanMatcher::ScanMatcher(const MatcherConfig& config) : config_(config) {}

MatchResult ScanMatcher::match(const FeatureCloud& scan, const LocalMap& map, const Pose3& initial) const {
  MatchResult res;
  res.pose = initial;
  if (static_cast<int>(scan.edges.size()) < config_.min_edges ||
      static_cast<int>(scan.planes.size()) < config_.min_planes)
    return res;

  Eigen::Matrix<double, 6, Eigen::Dynamic> good_basis;  // orthonormal basis of the constrained directions
  Pose3 T = initial;
  NormalEquations ne;
  for (int it = 0; it < std::max(1, config_.max_iterations); ++it) {
    ne = buildNormalEquations(scan, map, T, config_);
    res.iterations = it + 1;
    if (ne.edges + ne.planes < config_.min_matches) {
      res.edge_matches = ne.edges;
      res.plane_matches = ne.planes;
      res.pose = T;
      return res;  // not ok: too few correspondences
    }
    if (it == 0) {
      // Degeneracy from the first linearization (as in LIO-SAM): weakly constrained eigen-directions are
      // frozen for the whole solve, so the initial guess (the prior) keeps them.
      Eigen::SelfAdjointEigenSolver<Matrix6d> eig(ne.H);
      res.eigenvalues = eig.eigenvalues();
      int good = 0;
      for (int i = 0; i < 6; ++i) {
        if (res.eigenvalues(i) < config_.degeneracy_threshold) {
          res.degenerate_directions.col(res.degenerate_count++) = eig.eigenvectors().col(i);
        } else {
          ++good;
        }
      }
      res.degenerate = res.degenerate_count > 0;
      good_basis = eig.eigenvectors().rightCols(good);
    }
    if (good_basis.cols() == 0) break;
    // Gauss-Newton step restricted to the constrained subspace: xi = B y, (B^T H B) y = -B^T g.
    const Eigen::MatrixXd Hr = good_basis.transpose() * ne.H * good_basis;
    const Eigen::VectorXd gr = good_basis.transpose() * ne.g;
    const Vector6d xi = good_basis * Hr.ldlt().solve(-gr);
    if (!xi.allFinite()) break;
    T = T.retract(xi);
    if (xi.head<3>().norm() < config_.convergence_rot && xi.tail<3>().norm() < config_.convergence_trans) {
      res.converged = true;
      break;
    }
  }
  res.pose = T;
  res.edge_matches = ne.edges;
  res.plane_matches = ne.planes;
  res.information = ne.H;  // from the last linearization (the final step is below the convergence tolerance)
  res.rmse = ne.weight_sum > 0 ? std::sqrt(ne.weighted_sq / ne.weight_sum) : 0.0;
  res.ok = true;
  return res;
}

MatchResult registerUnorganized(const std::vector<Eigen::Vector3f>& source, const std::vector<Eigen::Vector3f>& target,
                                const Pose3& initial_T_target_source, double source_leaf, double target_leaf,
                                MatcherConfig config) {
  LocalMap map;
  map.build({}, voxelDownsample(target, target_leaf));
  const FeatureCloud features = planarFeaturesFromCloud(source, source_leaf);
  config.min_edges = 0;
  return ScanMatcher(config).match(features, map, initial_T_target_source);
}

}  // namespace legslam
