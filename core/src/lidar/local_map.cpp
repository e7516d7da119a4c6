#include "legslam/core/lidar/local_map.hpp"

#include <nanoflann.hpp>

#include <algorithm>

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

void PointIndex::knn(const Eigen::Vector3f& q, int k, Neighbors* out) const {
  out->count = 0;
  if (!tree_ || !tree_->kd) return;
  k = std::clamp(k, 0, Neighbors::kMax);
  if (k == 0) return;
  nanoflann::KNNResultSet<float, uint32_t, uint32_t> result(static_cast<uint32_t>(k));
  result.init(out->index.data(), out->sq_dist.data());
  tree_->kd->findNeighbors(result, q.data(), nanoflann::SearchParams());
  out->count = static_cast<int>(result.size());
}

void LocalMap::build(std::vector<Eigen::Vector3f> edges_world, std::vector<Eigen::Vector3f> planes_world) {
  edges_.build(std::move(edges_world));
  planes_.build(std::move(planes_world));
  surfels_.clear();
}

void LocalMap::computePlaneSurfels(int knn, double max_neighbor_dist, const PlaneFitConfig& fit) {
  const auto& pts = planes_.points();
  surfels_.assign(pts.size(), PlaneSurfel{});
  const float max_sq = static_cast<float>(max_neighbor_dist * max_neighbor_dist);
  const int k = std::clamp(knn, 3, Neighbors::kMax);
  Neighbors nb;
  Eigen::Vector3d c, n;
  for (size_t i = 0; i < pts.size(); ++i) {
    planes_.knn(pts[i], k, &nb);
    if (nb.count < k || nb.sq_dist[k - 1] > max_sq) continue;
    if (!fitPlane(pts, nb, fit, &c, &n)) continue;
    surfels_[i] = {c.cast<float>(), n.cast<float>(), true};
  }
}

}  // namespace legslam
