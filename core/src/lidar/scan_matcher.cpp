#include "legslam/core/lidar/scan_matcher.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

namespace {

using NormalEquations = MatchLinearization;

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

// Accumulates one residual block r (rows x 1) with Jacobian J (rows x 6) under the Cauchy kernel: the IRLS
// weight w = rho'(d^2) = 1 / (1 + d^2 / s^2) makes g the exact gradient of the robust cost.
template <int Rows>
inline void accumulate(const Eigen::Matrix<double, Rows, 6>& J, const Eigen::Matrix<double, Rows, 1>& r,
                       double inv_scale2, NormalEquations* ne) {
  const double d2 = r.squaredNorm();
  const double w = 1.0 / (1.0 + d2 * inv_scale2);
  const Matrix6d JtJ = J.transpose() * J;
  ne->H.noalias() += w * JtJ;
  ne->H_geometric += JtJ;
  ne->g.noalias() += w * J.transpose() * r;
  ne->cost += 0.5 / inv_scale2 * std::log1p(d2 * inv_scale2);
  ne->weighted_sq += w * d2;
  ne->weight_sum += w;
}

// Adjoint of T in the [rot; trans] ordering: maps a right-perturbation direction at T to the world frame.
inline Matrix6d adjoint(const Pose3& T) {
  const Eigen::Matrix3d R = T.R();
  Matrix6d A = Matrix6d::Zero();
  A.topLeftCorner<3, 3>() = R;
  A.bottomRightCorner<3, 3>() = R;
  A.bottomLeftCorner<3, 3>() = so3::hat(T.t) * R;
  return A;
}

// One feature matched to the map: a line (point c, direction u) or a plane (point c, normal n).
struct Correspondence {
  Eigen::Vector3d p;  // feature in the sensor frame
  Eigen::Vector3d c;  // centroid of the map neighbours
  Eigen::Vector3d d;  // line direction (edge) or plane normal
  bool edge;
};

// Neighbour search at pose T: the LOAM / LIO-SAM line and plane tests on the k nearest map points.
std::vector<Correspondence> associate(const FeatureCloud& scan, const LocalMap& map, const Pose3& T,
                                      const MatcherConfig& cfg) {
  std::vector<Correspondence> out;
  out.reserve(scan.edges.size() + scan.planes.size());
  const Eigen::Matrix3d R = T.R();
  const int k = std::min(cfg.knn, Neighbors::kMax);
  const float max_sq = static_cast<float>(cfg.max_neighbor_dist * cfg.max_neighbor_dist);
  const double max_r2 = cfg.max_residual * cfg.max_residual;
  Neighbors nb;
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;

  if (map.edgeCount() >= static_cast<size_t>(k)) {
    for (const Eigen::Vector3f& pf : scan.edges) {
      const Eigen::Vector3d p = pf.cast<double>();
      const Eigen::Vector3d q = R * p + T.t;
      map.knnEdges(q.cast<float>(), k, &nb);
      if (nb.count < k || nb.sq_dist[k - 1] > max_sq) continue;
      neighbourMoments(map.edges(), nb, &mean, &cov);
      eig.computeDirect(cov);
      const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
      if (!(lambda(2) > cfg.line_eigen_ratio * lambda(1))) continue;
      const Eigen::Vector3d u = eig.eigenvectors().col(2);
      const Eigen::Vector3d e = q - mean;
      if ((e - u * u.dot(e)).squaredNorm() > max_r2) continue;
      out.push_back({p, mean, u, true});
    }
  }
  if (map.planeCount() >= static_cast<size_t>(k)) {
    const double max_plane = cfg.plane_max_residual;
    for (const Eigen::Vector3f& pf : scan.planes) {
      const Eigen::Vector3d p = pf.cast<double>();
      const Eigen::Vector3d q = R * p + T.t;
      map.knnPlanes(q.cast<float>(), k, &nb);
      if (nb.count < k || nb.sq_dist[k - 1] > max_sq) continue;
      neighbourMoments(map.planes(), nb, &mean, &cov);
      eig.computeDirect(cov);
      const Eigen::Vector3d lambda = eig.eigenvalues();
      // Nearly collinear neighbours (one ring far away) leave the normal undetermined about their line.
      if (lambda(1) < cfg.plane_min_spread_ratio * lambda(2)) continue;
      // A thin set, not a collinear set plus an off-plane point (which passes the residual check at a corner).
      if (lambda(0) > cfg.plane_max_thickness_ratio * lambda(1)) continue;
      const Eigen::Vector3d n = eig.eigenvectors().col(0);
      // Four collinear points (one ring) and one point off their line always fit a plane exactly, usually the
      // wrong one (a wall's ring plus a ground point). Require support on both sides of the centroid along
      // the second in-plane axis.
      const Eigen::Vector3d e1 = eig.eigenvectors().col(1);
      const double side_eps = 0.1 * std::sqrt(std::max(lambda(1), 0.0));
      int below = 0, above = 0;
      for (int j = 0; j < nb.count; ++j) {
        const double s = e1.dot(map.planes()[nb.index[j]].cast<double>() - mean);
        below += s < -side_eps;
        above += s > side_eps;
      }
      if (std::min(below, above) < cfg.plane_min_side_support) continue;
      bool planar = true;
      for (int j = 0; j < nb.count && planar; ++j)
        planar = std::abs(n.dot(map.planes()[nb.index[j]].cast<double>() - mean)) <= max_plane;
      if (!planar) continue;
      if (std::abs(n.dot(q - mean)) > cfg.max_residual) continue;
      out.push_back({p, mean, n, false});
    }
  }
  return out;
}

// Normal equations of the robust point-to-line / point-to-plane cost over fixed correspondences at pose T,
// with respect to the right perturbation T * Exp([phi; rho]): d(T p)/d[phi; rho] = [-R hat(p), R].
NormalEquations evaluate(const std::vector<Correspondence>& corrs, const Pose3& T, const MatcherConfig& cfg) {
  NormalEquations ne;
  const Eigen::Matrix3d R = T.R();
  const double inv_scale2 = 1.0 / (cfg.robust_scale * cfg.robust_scale);
  for (const Correspondence& c : corrs) {
    const Eigen::Vector3d q = R * c.p + T.t;
    const Eigen::Matrix3d dq_dphi = -R * so3::hat(c.p);
    if (c.edge) {
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - c.d * c.d.transpose();
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>() = P * dq_dphi;
      J.rightCols<3>() = P * R;
      accumulate<3>(J, P * (q - c.c), inv_scale2, &ne);
      ++ne.edges;
    } else {
      Eigen::Matrix<double, 1, 6> J;
      J.leftCols<3>() = c.d.transpose() * dq_dphi;
      J.rightCols<3>() = c.d.transpose() * R;
      accumulate<1>(J, Eigen::Matrix<double, 1, 1>(c.d.dot(q - c.c)), inv_scale2, &ne);
      ++ne.planes;
    }
  }
  return ne;
}

}  // namespace

MatchLinearization linearizeScanToMap(const FeatureCloud& scan, const LocalMap& map, const Pose3& T,
                                      const MatcherConfig& cfg) {
  return evaluate(associate(scan, map, T, cfg), T, cfg);
}

ScanMatcher::ScanMatcher(const MatcherConfig& config) : config_(config) {}

MatchResult ScanMatcher::match(const FeatureCloud& scan, const LocalMap& map, const Pose3& initial) const {
  MatchResult res;
  res.pose = initial;
  if (static_cast<int>(scan.edges.size()) < config_.min_edges ||
      static_cast<int>(scan.planes.size()) < config_.min_planes)
    return res;

  Pose3 T = initial;
  NormalEquations ne;
  const int max_steps = std::max(1, config_.max_iterations);
  const int steps_per_association = std::max(1, config_.steps_per_association);
  while (res.iterations < max_steps && !res.converged) {
    const std::vector<Correspondence> corrs = associate(scan, map, T, config_);
    if (static_cast<int>(corrs.size()) < config_.min_matches) {
      res.pose = T;
      res.edge_matches = res.plane_matches = 0;
      for (const auto& c : corrs) ++(c.edge ? res.edge_matches : res.plane_matches);
      return res;  // not ok: too few correspondences
    }
    for (int step = 0; step < steps_per_association && res.iterations < max_steps; ++step) {
      ne = evaluate(corrs, T, config_);
      if (res.iterations == 0) {
        // Degeneracy from the first linearization (as in LIO-SAM): weakly constrained eigen-directions are
        // frozen for the whole solve, so the initial guess (the prior) keeps them. The unweighted J^T J
        // measures what the scene's geometry constrains, independently of how far the initial guess is off.
        Eigen::SelfAdjointEigenSolver<Matrix6d> eig(ne.H_geometric);
        res.eigenvalues = eig.eigenvalues();
        for (int i = 0; i < 6; ++i) {
          if (res.eigenvalues(i) < config_.degeneracy_threshold)
            res.degenerate_directions.col(res.degenerate_count++) = eig.eigenvectors().col(i);
        }
        res.degenerate = res.degenerate_count > 0;
      }
      ++res.iterations;
      const int nd = res.degenerate_count;
      if (nd == 6) break;
      Vector6d xi;
      if (nd == 0) {
        xi = ne.H.ldlt().solve(-ne.g);
      } else {
        // The frozen directions are world-frame motions of the initial pose, carried to the current pose's
        // tangent with the adjoint, so that the same world motion stays frozen while the pose changes.
        const Eigen::MatrixXd D = adjoint(T).inverse() * adjoint(initial) * res.degenerate_directions.leftCols(nd);
        const Eigen::HouseholderQR<Eigen::MatrixXd> qr(D);
        const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(6, 6);
        const Eigen::MatrixXd B = Q.rightCols(6 - nd);  // orthonormal complement of the frozen directions
        // Gauss-Newton step restricted to the constrained subspace: xi = B y, (B^T H B) y = -B^T g.
        xi = B * (B.transpose() * ne.H * B).ldlt().solve(-B.transpose() * ne.g);
      }
      if (!xi.allFinite()) break;
      T = T.retract(xi);
      const bool small = xi.head<3>().norm() < config_.convergence_rot && xi.tail<3>().norm() < config_.convergence_trans;
      if (small) {
        // Converged when a fresh search did not move the pose; otherwise search again.
        res.converged = step == 0;
        break;
      }
    }
    if (res.degenerate_count == 6) break;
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
