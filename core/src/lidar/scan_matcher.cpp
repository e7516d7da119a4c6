#include "legslam/core/lidar/scan_matcher.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

namespace {

using NormalEquations = MatchLinearization;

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

// Neighbour search for single features at pose T: the LOAM / LIO-SAM line and plane tests on the k nearest
// map points. Thread-safe (const map, no shared state).
class Associator {
 public:
  Associator(const LocalMap& map, const Pose3& T, const MatcherConfig& cfg)
      : map_(map),
        cfg_(cfg),
        R_(T.R()),
        t_(T.t),
        k_(std::min(cfg.knn, Neighbors::kMax)),
        max_sq_(static_cast<float>(cfg.max_neighbor_dist * cfg.max_neighbor_dist)) {}

  bool edgesUsable() const { return map_.edgeCount() >= static_cast<size_t>(k_); }
  bool planesUsable() const { return map_.planeCount() >= static_cast<size_t>(k_); }

  bool edge(const Eigen::Vector3f& pf, Correspondence* out) const {
    const Eigen::Vector3d p = pf.cast<double>();
    const Eigen::Vector3d q = R_ * p + t_;
    Neighbors nb;
    map_.knnEdges(q.cast<float>(), k_, &nb);
    if (nb.count < k_ || nb.sq_dist[k_ - 1] > max_sq_) return false;
    Eigen::Vector3d mean;
    Eigen::Matrix3d cov;
    neighbourMoments(map_.edges(), nb, &mean, &cov);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov);
    const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
    if (!(lambda(2) > cfg_.line_eigen_ratio * lambda(1))) return false;
    const Eigen::Vector3d u = eig.eigenvectors().col(2);
    const Eigen::Vector3d e = q - mean;
    if ((e - u * u.dot(e)).squaredNorm() > cfg_.max_residual * cfg_.max_residual) return false;
    *out = {p, mean, u, true};
    return true;
  }

  bool plane(const Eigen::Vector3f& pf, Correspondence* out) const {
    const Eigen::Vector3d p = pf.cast<double>();
    const Eigen::Vector3d q = R_ * p + t_;
    Neighbors nb;
    Eigen::Vector3d c, n;
    if (cfg_.use_map_surfels && map_.hasPlaneSurfels()) {
      map_.knnPlanes(q.cast<float>(), 1, &nb);
      if (nb.count < 1 || nb.sq_dist[0] > max_sq_) return false;
      const PlaneSurfel& s = map_.planeSurfel(nb.index[0]);
      if (!s.valid) return false;
      c = s.centroid.cast<double>();
      n = s.normal.cast<double>();
    } else {
      map_.knnPlanes(q.cast<float>(), k_, &nb);
      if (nb.count < k_ || nb.sq_dist[k_ - 1] > max_sq_) return false;
      if (!fitPlane(map_.planes(), nb, cfg_.plane_fit, &c, &n)) return false;
    }
    if (std::abs(n.dot(q - c)) > cfg_.max_residual) return false;
    *out = {p, c, n, false};
    return true;
  }

 private:
  const LocalMap& map_;
  const MatcherConfig& cfg_;
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
  int k_;
  float max_sq_;
};

// All correspondences at pose T, edges first, each group in feature order (also when searched in parallel).
std::vector<Correspondence> associate(const FeatureCloud& scan, const LocalMap& map, const Pose3& T,
                                      const MatcherConfig& cfg) {
  const Associator assoc(map, T, cfg);
  const size_t ne = assoc.edgesUsable() ? scan.edges.size() : 0;
  const size_t np = assoc.planesUsable() ? scan.planes.size() : 0;
  auto one = [&](size_t i, Correspondence* c) {
    return i < ne ? assoc.edge(scan.edges[i], c) : assoc.plane(scan.planes[i - ne], c);
  };
  std::vector<Correspondence> out;
  if (cfg.threads <= 1) {
    out.reserve(ne + np);
    Correspondence c;
    for (size_t i = 0; i < ne + np; ++i) {
      if (one(i, &c)) out.push_back(c);
    }
    return out;
  }
  // Each feature writes its own slot, then the valid slots are compacted in order: deterministic.
  std::vector<Correspondence> slots(ne + np);
  std::vector<uint8_t> valid(ne + np, 0);
  tbb::task_arena arena(cfg.threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ne + np, 256), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i < r.end(); ++i) valid[i] = one(i, &slots[i]);
    });
  });
  out.reserve(ne + np);
  for (size_t i = 0; i < slots.size(); ++i) {
    if (valid[i]) out.push_back(slots[i]);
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
      // The first step after a fresh search confirms convergence with the looser confirm_factor tolerance.
      const double tol = step == 0 ? config_.confirm_factor : 1.0;
      const bool small = xi.head<3>().norm() < tol * config_.convergence_rot &&
                         xi.tail<3>().norm() < tol * config_.convergence_trans;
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
  map.usePlaneSurfels(config.knn, config.max_neighbor_dist, config.plane_fit);
  const FeatureCloud features = planarFeaturesFromCloud(source, source_leaf);
  config.min_edges = 0;
  return ScanMatcher(config).match(features, map, initial_T_target_source);
}

}  // namespace legslam
