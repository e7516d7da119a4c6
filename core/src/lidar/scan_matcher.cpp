#include "legslam/core/lidar/scan_matcher.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>

#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

namespace {

using NormalEquations = MatchLinearization;

// Accumulates one residual block r (rows x 1) with Jacobian J (rows x 6) under the Cauchy kernel: the IRLS
// weight w = rho'(d^2) = 1 / (1 + d^2 / s^2) makes g the exact gradient of the robust cost.
// full: also the cost and the unweighted J^T J, which the matcher needs only at its first step.
template <int Rows>
inline void accumulate(const Eigen::Matrix<double, Rows, 6>& J, const Eigen::Matrix<double, Rows, 1>& r,
                       double inv_scale2, bool full, NormalEquations* ne) {
  const double d2 = r.squaredNorm();
  const double w = 1.0 / (1.0 + d2 * inv_scale2);
  const Matrix6d JtJ = J.transpose() * J;
  ne->H.noalias() += w * JtJ;
  ne->g.noalias() += w * J.transpose() * r;
  if (full) {
    ne->H_geometric += JtJ;
    ne->cost += 0.5 / inv_scale2 * std::log1p(d2 * inv_scale2);
  }
  ne->weighted_sq += w * d2;
  ne->weight_sum += w;
}

// One feature matched to the map: a line (point c, direction u) or a plane (point c, normal n).
struct Correspondence {
  Eigen::Vector3d p;  // feature in the sensor frame
  Eigen::Vector3d c;  // centroid of the map neighbours
  Eigen::Vector3d d;  // line direction (edge) or plane normal
  bool edge;
};

// What a feature's last neighbour search found, so that the search at the next, nearby pose can be skipped
// when it would provably return the same neighbours. The k neighbours' indices live in a flat array beside it.
struct NeighbourMemo {
  Eigen::Vector3f query{Eigen::Vector3f::Zero()};  // where it was searched (world frame)
  float bound = 0;  // distance from there to the nearest map point that is not among the k (or the search radius)
  int count = 0;    // k when an answer is remembered, 0 when not
  int searched = 0, reused = 0;  // this feature's searches made and skipped (summed for MatchResult)
};

// An edge feature's line as last fitted: its neighbours' indices in the order they were summed, and the fit.
// The fit depends on nothing else (the map is fixed during a match), so the same neighbours in the same order
// give it again bit for bit, without the moments and the eigen solve.
struct EdgeLine {
  int count = 0;  // neighbours of the fit, 0 before the first
  std::array<uint32_t, Neighbors::kMax> index;
  Eigen::Vector3d mean, direction;
  bool is_line = false;  // passed the eigenvalue test
};

// The memos of one scan's features over the searches of one match() call.
struct SearchMemory {
  int k = 0;
  std::vector<NeighbourMemo> memo;
  std::vector<uint32_t> slots;  // k indices per feature
  std::vector<EdgeLine> lines;  // per edge feature

  void reset(size_t edges, size_t planes, int k_neighbours) {
    k = k_neighbours;
    memo.assign(edges + planes, NeighbourMemo{});
    slots.assign((edges + planes) * static_cast<size_t>(k), 0);
    lines.assign(edges, EdgeLine{});
  }
};

// Squared distance as nanoflann's L2_Simple_Adaptor computes it (float, x then y then z), so that reused
// neighbours are ordered and range-checked exactly as a fresh search would do it.
inline float squaredDistance(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const float dx = a.x() - b.x(), dy = a.y() - b.y(), dz = a.z() - b.z();
  float r = dx * dx;
  r += dy * dy;
  r += dz * dz;
  return r;
}

// The k nearest map points within the search radius, as search(q, k, nb, max_sq) returns them. With a memo:
// when every remembered neighbour lies within (bound - delta) of q, delta being how far the query moved since
// the memo's search, no other map point can be nearer (triangle inequality: any other point was at least
// `bound` from the old query, so at least bound - delta from the new one), and the remembered set is returned,
// sorted by distance, without searching. A fresh search asks for k + 1 neighbours to learn the bound.
template <class Search>
void nearestWithMemo(const Search& search, const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& q, int k,
                     float max_sq, Neighbors* nb, NeighbourMemo* memo, uint32_t* slots) {
  constexpr float kMargin = 1e-4f;  // m: far above float rounding of distances at map coordinates
  if (memo != nullptr && memo->count == k) {
    const float limit = memo->bound - (q - memo->query).norm() - kMargin;
    bool holds = limit > 0;
    for (int j = 0; holds && j < k; ++j) {
      nb->index[j] = slots[j];
      nb->sq_dist[j] = squaredDistance(q, pts[slots[j]]);
      holds = nb->sq_dist[j] <= limit * limit;
    }
    if (holds) {
      for (int j = 1; j < k; ++j) {  // insertion sort by distance, as the search's result set keeps them
        for (int i = j; i > 0 && nb->sq_dist[i - 1] > nb->sq_dist[i]; --i) {
          std::swap(nb->sq_dist[i - 1], nb->sq_dist[i]);
          std::swap(nb->index[i - 1], nb->index[i]);
        }
      }
      nb->count = k;
      ++memo->reused;
      return;
    }
  }
  const bool remember = memo != nullptr && k < Neighbors::kMax;
  search(q, remember ? k + 1 : k, nb, max_sq);
  if (!remember) return;
  ++memo->searched;
  memo->count = 0;
  if (nb->count < k) return;
  memo->query = q;
  memo->count = k;
  memo->bound = nb->count > k ? std::sqrt(nb->sq_dist[k]) : std::sqrt(max_sq);
  std::copy(nb->index.begin(), nb->index.begin() + k, slots);
  nb->count = k;
}

// Neighbour search for single features at pose T: the LOAM / LIO-SAM line and plane tests on the k nearest
// map points. Thread-safe (const map; each feature writes only its own memo).
class Associator {
  // The map's searches as nearestWithMemo calls them (defined first: their return types are deduced).
  auto edgeSearch() const {
    return [this](const Eigen::Vector3f& x, int k, Neighbors* n, float r2) { map_.knnEdges(x, k, n, r2); };
  }
  auto planeSearch() const {
    return [this](const Eigen::Vector3f& x, int k, Neighbors* n, float r2) { map_.knnPlanes(x, k, n, r2); };
  }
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

  // line (optional) keeps the feature's last fit from one association to the next.
  bool edge(const Eigen::Vector3f& pf, Correspondence* out, NeighbourMemo* memo, uint32_t* slots,
            EdgeLine* line) const {
    const Eigen::Vector3d p = pf.cast<double>();
    const Eigen::Vector3d q = R_ * p + t_;
    Neighbors nb;
    nearestWithMemo(edgeSearch(), map_.edges(), q.cast<float>(), k_, max_sq_, &nb, memo, slots);
    if (nb.count < k_ || nb.sq_dist[k_ - 1] > max_sq_) return false;
    EdgeLine fresh;
    const bool same_neighbours = line != nullptr && line->count == k_ &&
                                 std::equal(line->index.begin(), line->index.begin() + k_, nb.index.begin());
    if (!same_neighbours) {
      if (line == nullptr) line = &fresh;
      Eigen::Matrix3d cov;
      neighbourMoments(map_.edges(), nb, &line->mean, &cov);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
      eig.computeDirect(cov);
      const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
      line->is_line = lambda(2) > cfg_.line_eigen_ratio * lambda(1);
      line->direction = eig.eigenvectors().col(2);
      line->count = k_;
      std::copy(nb.index.begin(), nb.index.begin() + k_, line->index.begin());
    }
    if (!line->is_line) return false;
    const Eigen::Vector3d& mean = line->mean;
    const Eigen::Vector3d& u = line->direction;
    const Eigen::Vector3d e = q - mean;
    if ((e - u * u.dot(e)).squaredNorm() > cfg_.max_residual * cfg_.max_residual) return false;
    *out = {p, mean, u, true};
    return true;
  }

  bool surfelsUsed() const { return cfg_.use_map_surfels && map_.hasPlaneSurfels(); }

  // A plane feature matched through map surfels, in two halves so that a caller can search many features
  // first and read their surfels after (planeSurfelNear prefetches each surfel it finds).
  struct SurfelQuery {
    Eigen::Vector3d p, q;    // feature in the sensor and the world frame
    uint32_t nearest = 0;    // nearest map plane point
    bool found = false;      // one lies within the search radius
  };
  void planeSurfelNear(const Eigen::Vector3f& pf, SurfelQuery* sq, NeighbourMemo* memo, uint32_t* slots) const {
    sq->p = pf.cast<double>();
    sq->q = R_ * sq->p + t_;
    Neighbors nb;
    nearestWithMemo(planeSearch(), map_.planes(), sq->q.cast<float>(), 1, max_sq_, &nb, memo, slots);
    sq->found = nb.count >= 1 && nb.sq_dist[0] <= max_sq_;
    if (!sq->found) return;
    sq->nearest = nb.index[0];
    map_.prefetchPlaneSurfel(sq->nearest);
  }
  bool planeFromSurfel(const SurfelQuery& sq, Correspondence* out) const {
    if (!sq.found) return false;
    const PlaneSurfel& s = map_.planeSurfel(sq.nearest);
    if (!s.valid) return false;
    return planeCheck(sq.p, sq.q, s.centroid.cast<double>(), s.normal.cast<double>(), out);
  }

  // A plane feature matched without surfels: a plane fitted to its k nearest map points (LIO-SAM's way).
  bool planeByFit(const Eigen::Vector3f& pf, Correspondence* out, NeighbourMemo* memo, uint32_t* slots) const {
    const Eigen::Vector3d p = pf.cast<double>();
    const Eigen::Vector3d q = R_ * p + t_;
    Neighbors nb;
    Eigen::Vector3d c, n;
    nearestWithMemo(planeSearch(), map_.planes(), q.cast<float>(), k_, max_sq_, &nb, memo, slots);
    if (nb.count < k_ || nb.sq_dist[k_ - 1] > max_sq_) return false;
    if (!fitPlane(map_.planes(), nb, cfg_.plane_fit, &c, &n)) return false;
    return planeCheck(p, q, c, n, out);
  }

 private:
  bool planeCheck(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& c,
                  const Eigen::Vector3d& n, Correspondence* out) const {
    if (std::abs(n.dot(q - c)) > cfg_.max_residual) return false;
    *out = {p, c, n, false};
    return true;
  }

  const LocalMap& map_;
  const MatcherConfig& cfg_;
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
  int k_;
  float max_sq_;
};

// All correspondences at pose T, edges first, each group in feature order (also when searched in parallel).
// memory (optional) carries each feature's last search from one call to the next within a match.
std::vector<Correspondence> associate(const FeatureCloud& scan, const LocalMap& map, const Pose3& T,
                                      const MatcherConfig& cfg, SearchMemory* memory = nullptr) {
  const Associator assoc(map, T, cfg);
  const size_t ne = assoc.edgesUsable() ? scan.edges.size() : 0;
  const size_t np = assoc.planesUsable() ? scan.planes.size() : 0;
  const size_t ns = scan.edges.size();  // memo slots: edges first, then planes (fixed whatever is usable)
  const auto slot_of = [&](size_t i) { return i < ne ? i : ns + (i - ne); };
  const auto memo_of = [&](size_t i) { return memory ? &memory->memo[slot_of(i)] : nullptr; };
  const auto slots_of = [&](size_t i) {
    return memory ? &memory->slots[slot_of(i) * static_cast<size_t>(memory->k)] : nullptr;
  };
  // Features [begin, end) in order, emit(i, matched, correspondence) for each. With surfels, a block's plane
  // features are searched first and their surfels read after, so that each surfel's load (prefetched when its
  // map point is found) overlaps the other searches instead of stalling the feature that found it. The result
  // is the same as one feature at a time: searches do not read surfels, and a surfel's value does not depend
  // on when it is fitted.
  const bool two_phase = assoc.surfelsUsed();
  const auto run = [&](size_t begin, size_t end, auto&& emit) {
    constexpr size_t kBlock = 32;
    std::array<Associator::SurfelQuery, kBlock> queries;
    Correspondence c;
    for (size_t b = begin; b < end; b += kBlock) {
      const size_t e = std::min(end, b + kBlock);
      if (two_phase) {
        for (size_t i = std::max(b, ne); i < e; ++i)
          assoc.planeSurfelNear(scan.planes[i - ne], &queries[i - b], memo_of(i), slots_of(i));
      }
      for (size_t i = b; i < e; ++i) {
        bool ok;
        if (i < ne)
          ok = assoc.edge(scan.edges[i], &c, memo_of(i), slots_of(i), memory ? &memory->lines[i] : nullptr);
        else if (two_phase) ok = assoc.planeFromSurfel(queries[i - b], &c);
        else ok = assoc.planeByFit(scan.planes[i - ne], &c, memo_of(i), slots_of(i));
        emit(i, ok, c);
      }
    }
  };
  std::vector<Correspondence> out;
  if (cfg.threads <= 1) {
    out.reserve(ne + np);
    run(0, ne + np, [&](size_t, bool ok, const Correspondence& c) {
      if (ok) out.push_back(c);
    });
    return out;
  }
  // Each feature writes its own slot, then the valid slots are compacted in order: deterministic.
  std::vector<Correspondence> slots(ne + np);
  std::vector<uint8_t> valid(ne + np, 0);
  tbb::task_arena arena(cfg.threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ne + np, 256), [&](const tbb::blocked_range<size_t>& r) {
      run(r.begin(), r.end(), [&](size_t i, bool ok, const Correspondence& c) {
        valid[i] = ok;
        if (ok) slots[i] = c;
      });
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
// full = false leaves cost and H_geometric at zero (see accumulate).
NormalEquations evaluate(const std::vector<Correspondence>& corrs, const Pose3& T, const MatcherConfig& cfg,
                         bool full = true) {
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
      accumulate<3>(J, P * (q - c.c), inv_scale2, full, &ne);
      ++ne.edges;
    } else {
      Eigen::Matrix<double, 1, 6> J;
      J.leftCols<3>() = c.d.transpose() * dq_dphi;
      J.rightCols<3>() = c.d.transpose() * R;
      accumulate<1>(J, Eigen::Matrix<double, 1, 1>(c.d.dot(q - c.c)), inv_scale2, full, &ne);
      ++ne.planes;
    }
  }
  return ne;
}

}  // namespace

std::vector<FeatureMatch> matchFeatures(const FeatureCloud& scan, const LocalMap& map, const Pose3& T,
                                        const MatcherConfig& cfg) {
  MatcherConfig c = cfg;
  c.use_map_surfels = false;
  const Associator assoc(map, T, c);
  std::vector<FeatureMatch> out(scan.edges.size() + scan.planes.size());
  Correspondence corr;
  const auto keep = [&](FeatureMatch& m) {
    m.matched = true;
    m.direction = corr.d.cast<float>();
  };
  if (assoc.edgesUsable()) {
    for (size_t i = 0; i < scan.edges.size(); ++i) {
      if (assoc.edge(scan.edges[i], &corr, nullptr, nullptr, nullptr)) keep(out[i]);
    }
  }
  if (assoc.planesUsable()) {
    for (size_t i = 0; i < scan.planes.size(); ++i) {
      if (assoc.planeByFit(scan.planes[i], &corr, nullptr, nullptr)) keep(out[scan.edges.size() + i]);
    }
  }
  return out;
}

MatchLinearization linearizeScanToMap(const FeatureCloud& scan, const LocalMap& map, const Pose3& T,
                                      const MatcherConfig& cfg) {
  return evaluate(associate(scan, map, T, cfg), T, cfg);
}

ScanMatcher::ScanMatcher(const MatcherConfig& config) : config_(config) {}

MatchResult ScanMatcher::match(const FeatureCloud& scan, const LocalMap& map, const Pose3& initial,
                               const MatchPrior* prior) const {
  MatchResult res;
  res.pose = initial;
  if (static_cast<int>(scan.edges.size()) < config_.min_edges ||
      static_cast<int>(scan.planes.size()) < config_.min_planes)
    return res;

  Pose3 T = initial;
  NormalEquations ne;
  SearchMemory memory;
  if (config_.reuse_neighbours)
    memory.reset(scan.edges.size(), scan.planes.size(), std::min(config_.knn, Neighbors::kMax));
  const int max_steps = std::max(1, config_.max_iterations);
  const int steps_per_association = std::max(1, config_.steps_per_association);
  while (res.iterations < max_steps && !res.converged) {
    const std::vector<Correspondence> corrs =
        associate(scan, map, T, config_, config_.reuse_neighbours ? &memory : nullptr);
    if (static_cast<int>(corrs.size()) < config_.min_matches) {
      res.pose = T;
      res.edge_matches = res.plane_matches = 0;
      for (const auto& c : corrs) ++(c.edge ? res.edge_matches : res.plane_matches);
      return res;  // not ok: too few correspondences
    }
    for (int step = 0; step < steps_per_association && res.iterations < max_steps; ++step) {
      ne = evaluate(corrs, T, config_, res.iterations == 0);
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
      if (nd == 6 && !prior) break;
      Eigen::MatrixXd B = Eigen::MatrixXd::Identity(6, 6);
      if (nd > 0 && !prior) {
        // The frozen directions are world-frame motions of the initial pose, carried to the current pose's
        // tangent with the adjoint, so that the same world motion stays frozen while the pose changes.
        const Eigen::MatrixXd D =
            adjoint(T).inverse() * adjoint(initial) * res.degenerate_directions.leftCols(nd);
        const Eigen::HouseholderQR<Eigen::MatrixXd> qr(D);
        const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(6, 6);
        B = Q.rightCols(6 - nd);  // orthonormal complement of the frozen directions
      }
      Vector6d xi;
      if (prior) {
        // No direction is frozen: each is weighed between the scan and the prior by their information, so a
        // weakly observed direction follows the prediction as far as the prediction is certain.
        const Vector6d e = Pose3::log(initial.inverse() * T);
        xi = (ne.H + prior->information).ldlt().solve(-(ne.g + prior->information * e));
      } else if (nd == 0) {
        xi = ne.H.ldlt().solve(-ne.g);
      } else {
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
    if (!prior && res.degenerate_count == 6) break;
  }
  for (const NeighbourMemo& m : memory.memo) {
    res.searches += m.searched;
    res.searches_reused += m.reused;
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
