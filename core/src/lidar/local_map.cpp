#include "legslam/core/lidar/local_map.hpp"

#include <nanoflann.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "legslam/core/lidar/plane_fit.hpp"

namespace legslam {

namespace {
struct CloudAdaptor {
  const std::vector<Eigen::Vector3f>* pts;
  size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return (*pts)[i][static_cast<Eigen::Index>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3,
                                                   uint32_t>;
}  // namespace

struct PointIndex::Tree {
  std::vector<Eigen::Vector3f> points;
  CloudAdaptor adaptor{&points};
  std::unique_ptr<KdTree> kd;
};

PointIndex::PointIndex() : tree_(std::make_unique<Tree>()) {}
PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

const std::vector<Eigen::Vector3f>& PointIndex::points() const { return tree_->points; }

void PointIndex::build(std::vector<Eigen::Vector3f> points) {
  if (!tree_) tree_ = std::make_unique<Tree>();
  tree_->kd.reset();
  tree_->points = std::move(points);
  tree_->adaptor.pts = &tree_->points;
  if (tree_->points.empty()) return;
  // Leaf size 10: measured fastest for 5-NN queries on LiDAR feature maps (bench_lidar).
  tree_->kd = std::make_unique<KdTree>(3, tree_->adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

void PointIndex::knn(const Eigen::Vector3f& q, int k, Neighbors* out, float max_sq_dist) const {
  out->count = 0;
  if (!tree_ || !tree_->kd) return;
  k = std::clamp(k, 0, Neighbors::kMax);
  if (k == 0) return;
  nanoflann::KNNResultSet<float, uint32_t, uint32_t> result(static_cast<uint32_t>(k));
  result.init(out->index.data(), out->sq_dist.data());
  // The result set's worst distance starts as the bound (nanoflann keeps it in the last slot until k points
  // are found); nanoflann accepts only points strictly closer, so the bound is nudged up to include it.
  if (max_sq_dist < std::numeric_limits<float>::infinity())
    out->sq_dist[static_cast<size_t>(k - 1)] = std::nextafter(max_sq_dist, std::numeric_limits<float>::infinity());
  tree_->kd->findNeighbors(result, q.data(), nanoflann::SearchParams());
  out->count = static_cast<int>(result.size());
}

struct LocalMap::SurfelCache {
  int k = 5;
  float max_sq = 1.0f;
  PlaneFitConfig fit;
  std::vector<PlaneSurfel> surfels;
  // Per point: 0 not fitted, 1 being fitted by one thread, 2 fitted. Only the thread that moves a point from 0
  // to 1 writes its surfel; readers wait for 2 (acquire), so the fits need no lock.
  std::unique_ptr<std::atomic<uint8_t>[]> state;
  std::atomic<size_t> fitted{0};

  void reset(size_t n) {
    surfels.assign(n, PlaneSurfel{});
    state = std::make_unique<std::atomic<uint8_t>[]>(n);  // value-initialized: 0
    fitted = 0;
  }
};

LocalMap::LocalMap() = default;
LocalMap::~LocalMap() = default;
LocalMap::LocalMap(LocalMap&&) noexcept = default;
LocalMap& LocalMap::operator=(LocalMap&&) noexcept = default;

void LocalMap::build(std::vector<Eigen::Vector3f> edges_world, std::vector<Eigen::Vector3f> planes_world) {
  edges_.build(std::move(edges_world));
  planes_.build(std::move(planes_world));
  if (surfels_) surfels_->reset(planes_.size());
}

void LocalMap::usePlaneSurfels(int knn, double max_neighbor_dist, const PlaneFitConfig& fit) {
  if (!surfels_) surfels_ = std::make_unique<SurfelCache>();
  surfels_->k = std::clamp(knn, 3, Neighbors::kMax);
  surfels_->max_sq = static_cast<float>(max_neighbor_dist * max_neighbor_dist);
  surfels_->fit = fit;
  surfels_->reset(planes_.size());
}

bool LocalMap::hasPlaneSurfels() const { return surfels_ != nullptr; }

size_t LocalMap::fittedSurfels() const { return surfels_ ? surfels_->fitted.load() : 0; }

const PlaneSurfel& LocalMap::planeSurfel(uint32_t i) const {
  SurfelCache& c = *surfels_;
  std::atomic<uint8_t>& st = c.state[i];
  uint8_t expected = 0;
  if (st.load(std::memory_order_acquire) == 2) return c.surfels[i];
  if (st.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) {
    const auto& pts = planes_.points();
    Neighbors nb;
    Eigen::Vector3d centroid, normal;
    planes_.knn(pts[i], c.k, &nb, c.max_sq);
    if (nb.count == c.k && nb.sq_dist[c.k - 1] <= c.max_sq && fitPlane(pts, nb, c.fit, &centroid, &normal)) {
      c.surfels[i] = {centroid.cast<float>(), normal.cast<float>(), true};
    }
    c.fitted.fetch_add(1, std::memory_order_relaxed);
    st.store(2, std::memory_order_release);
    return c.surfels[i];
  }
  while (st.load(std::memory_order_acquire) != 2) std::this_thread::yield();  // another thread is fitting it
  return c.surfels[i];
}

void LocalMap::prefetchPlaneSurfel(uint32_t i) const {
  if (!surfels_ || i >= surfels_->surfels.size()) return;
  // A surfel (28 bytes) may straddle two cache lines: its first and last byte are asked for.
  const char* s = reinterpret_cast<const char*>(&surfels_->surfels[i]);
  __builtin_prefetch(s);
  __builtin_prefetch(s + sizeof(PlaneSurfel) - 1);
  __builtin_prefetch(&surfels_->state[i]);
}

void LocalMap::computePlaneSurfels(int knn, double max_neighbor_dist, const PlaneFitConfig& fit) {
  usePlaneSurfels(knn, max_neighbor_dist, fit);
  for (uint32_t i = 0; i < planes_.size(); ++i) planeSurfel(i);
}

}  // namespace legslam
