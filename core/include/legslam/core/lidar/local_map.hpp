#pragma once
// World-frame edge and plane feature maps with k-nearest-neighbour search (nanoflann kd-trees).
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

namespace legslam {

/// k nearest neighbours of a query: indices into the map's point array and squared distances, nearest first.
/// Only the first `count` entries hold values: the arrays are left uninitialised, a search fills what it finds
/// (zeroing 128 bytes for every query showed in the matcher's profile).
struct Neighbors {
  static constexpr int kMax = 16;
  int count = 0;
  std::array<uint32_t, kMax> index;
  std::array<float, kMax> sq_dist;
};

/// A kd-tree over a fixed set of points.
class PointIndex {
 public:
  PointIndex();
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  void build(std::vector<Eigen::Vector3f> points);
  /// k <= Neighbors::kMax nearest points to q, only those within max_sq_dist (squared distance, inclusive):
  /// out->count < k when fewer lie that close. The bound prunes the tree search, and callers that reject
  /// neighbours beyond a distance anyway get the same answer faster. Thread-safe (const).
  void knn(const Eigen::Vector3f& q, int k, Neighbors* out,
           float max_sq_dist = std::numeric_limits<float>::infinity()) const;
  const std::vector<Eigen::Vector3f>& points() const;
  size_t size() const { return points().size(); }

 private:
  struct Tree;  // owns the points (the kd-tree refers to them, so they live at a stable address)
  std::unique_ptr<Tree> tree_;
};

struct PlaneFitConfig;

/// A plane fitted around one map point (its own k nearest neighbours), for 1-NN point-to-plane matching.
struct PlaneSurfel {
  Eigen::Vector3f centroid{Eigen::Vector3f::Zero()};
  Eigen::Vector3f normal{Eigen::Vector3f::Zero()};
  bool valid = false;  ///< the neighbourhood passed the plane checks
};

class LocalMap {
 public:
  LocalMap();
  ~LocalMap();
  LocalMap(LocalMap&&) noexcept;
  LocalMap& operator=(LocalMap&&) noexcept;

  /// Replaces the map's content. Points are in the world frame (downsample them before, e.g. voxelDownsample).
  /// Plane surfels stay switched on (with the same parameters), none fitted yet.
  void build(std::vector<Eigen::Vector3f> edges_world, std::vector<Eigen::Vector3f> planes_world);

  size_t edgeCount() const { return edges_.size(); }
  size_t planeCount() const { return planes_.size(); }
  const std::vector<Eigen::Vector3f>& edges() const { return edges_.points(); }
  const std::vector<Eigen::Vector3f>& planes() const { return planes_.points(); }

  void knnEdges(const Eigen::Vector3f& q, int k, Neighbors* out,
                float max_sq_dist = std::numeric_limits<float>::infinity()) const {
    edges_.knn(q, k, out, max_sq_dist);
  }
  void knnPlanes(const Eigen::Vector3f& q, int k, Neighbors* out,
                 float max_sq_dist = std::numeric_limits<float>::infinity()) const {
    planes_.knn(q, k, out, max_sq_dist);
  }

  /// Plane surfels: a plane fitted around a plane point from its own k nearest neighbours (within
  /// max_neighbor_dist), so that the matcher can use a 1-NN lookup instead of a k-NN search and a fit per
  /// feature and iteration. Each surfel is fitted the first time a match asks for it and kept until the next
  /// build(): a submap serves ten or so scans, which touch a few thousand of its tens of thousands of points.
  void usePlaneSurfels(int knn, double max_neighbor_dist, const PlaneFitConfig& fit);
  bool hasPlaneSurfels() const;
  /// The surfel of plane point i, fitted now if it was not yet. Thread-safe; its value does not depend on
  /// when or in which order surfels are asked for.
  const PlaneSurfel& planeSurfel(uint32_t i) const;
  /// Asks the CPU to load plane point i's surfel and its fitted state into cache, ahead of planeSurfel(i):
  /// the matcher looks up surfels of scattered map points, and each lookup otherwise waits for memory.
  void prefetchPlaneSurfel(uint32_t i) const;
  /// usePlaneSurfels, then every surfel fitted at once (benchmarks; the values are the lazy ones).
  void computePlaneSurfels(int knn, double max_neighbor_dist, const PlaneFitConfig& fit);
  /// Surfels fitted since the last build().
  size_t fittedSurfels() const;

 private:
  struct SurfelCache;  // parameters, surfels and their per-point fitted/fitting state (local_map.cpp)
  PointIndex edges_, planes_;
  std::unique_ptr<SurfelCache> surfels_;
};

}  // namespace legslam
