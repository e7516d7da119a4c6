// kd-tree k-nearest-neighbour search against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <thread>

#include "legslam/core/lidar/local_map.hpp"
#include "legslam/core/lidar/plane_fit.hpp"

namespace legslam {
namespace {

TEST(LocalMap, KnnMatchesBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-30.f, 30.f);
  std::vector<Eigen::Vector3f> planes(5000), edges(800);
  for (auto& p : planes) p = Eigen::Vector3f(u(rng), u(rng), 0.05f * u(rng));
  for (auto& p : edges) p = Eigen::Vector3f(u(rng), u(rng), u(rng));
  LocalMap map;
  map.build(edges, planes);
  ASSERT_EQ(map.planeCount(), planes.size());
  ASSERT_EQ(map.edgeCount(), edges.size());

  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3f q(u(rng), u(rng), 0.2f * u(rng));
    for (const bool use_edges : {false, true}) {
      const auto& pts = use_edges ? edges : planes;
      std::vector<std::pair<float, uint32_t>> brute;
      for (uint32_t i = 0; i < pts.size(); ++i) brute.emplace_back((pts[i] - q).squaredNorm(), i);
      std::sort(brute.begin(), brute.end());
      Neighbors nb;
      const int k = 1 + trial % 8;
      if (use_edges) {
        map.knnEdges(q, k, &nb);
      } else {
        map.knnPlanes(q, k, &nb);
      }
      ASSERT_EQ(nb.count, k);
      for (int j = 0; j < k; ++j) {
        EXPECT_NEAR(nb.sq_dist[j], brute[j].first, 1e-3f * (1 + brute[j].first));
        EXPECT_EQ(nb.index[j], brute[j].second);
      }
    }
  }
}

// A distance bound returns the brute-force neighbours within it (inclusive), up to k: fewer when fewer are that
// close, none when none is.
TEST(LocalMap, BoundedKnnReturnsOnlyPointsWithinTheBound) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  std::vector<Eigen::Vector3f> pts(3000);
  for (auto& p : pts) p = Eigen::Vector3f(u(rng), u(rng), 0.1f * u(rng));
  PointIndex index;
  index.build(pts);
  int partial = 0, empty = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Vector3f q(u(rng), u(rng), 0.2f * u(rng));
    const float max_sq = 0.05f * float(trial % 40);
    const int k = 1 + trial % 6;
    std::vector<std::pair<float, uint32_t>> brute;
    for (uint32_t i = 0; i < pts.size(); ++i) {
      const float d2 = (pts[i] - q).squaredNorm();
      if (d2 <= max_sq) brute.emplace_back(d2, i);
    }
    std::sort(brute.begin(), brute.end());
    Neighbors nb;
    index.knn(q, k, &nb, max_sq);
    ASSERT_EQ(nb.count, std::min<int>(k, static_cast<int>(brute.size())));
    for (int j = 0; j < nb.count; ++j) EXPECT_EQ(nb.index[j], brute[j].second);
    partial += nb.count > 0 && nb.count < k;
    empty += nb.count == 0;
  }
  EXPECT_GT(partial, 10);
  EXPECT_GT(empty, 10);
  // A point exactly at the bound is included.
  Neighbors nb;
  index.knn(pts[7] + Eigen::Vector3f(0.5f, 0, 0), 1, &nb, (Eigen::Vector3f(0.5f, 0, 0)).squaredNorm());
  ASSERT_GE(nb.count, 1);
}

TEST(LocalMap, EmptyAndSmallMaps) {
  LocalMap map;
  map.build({}, {Eigen::Vector3f(1, 2, 3), Eigen::Vector3f(0, 0, 0)});
  Neighbors nb;
  map.knnEdges(Eigen::Vector3f::Zero(), 5, &nb);
  EXPECT_EQ(nb.count, 0);
  map.knnPlanes(Eigen::Vector3f(1, 2, 2), 5, &nb);
  ASSERT_EQ(nb.count, 2);
  EXPECT_EQ(nb.index[0], 0u);
  EXPECT_NEAR(nb.sq_dist[0], 1.f, 1e-6f);
  LocalMap moved = std::move(map);  // the kd-tree must survive a move
  moved.knnPlanes(Eigen::Vector3f(0.1f, 0, 0), 1, &nb);
  ASSERT_EQ(nb.count, 1);
  EXPECT_EQ(nb.index[0], 1u);
}

}  // namespace
}  // namespace legslam

namespace legslam {
namespace {

// A floor and two walls with a little noise: most points get a valid surfel, corners do not.
std::vector<Eigen::Vector3f> roomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 10.f);
  std::normal_distribution<float> noise(0.f, 0.01f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) {
    const float a = u(rng), b = u(rng) * 0.3f;
    switch (i % 3) {
      case 0: pts.emplace_back(u(rng), a, noise(rng)); break;
      case 1: pts.emplace_back(noise(rng), a, b); break;
      default: pts.emplace_back(a, noise(rng), b); break;
    }
  }
  return pts;
}

TEST(LocalMap, LazySurfelsEqualTheEagerFitInAnyOrderAndFromManyThreads) {
  const std::vector<Eigen::Vector3f> planes = roomPoints(6000, 5);
  const PlaneFitConfig fit;
  LocalMap eager;
  eager.build({}, planes);
  eager.computePlaneSurfels(5, 1.0, fit);
  ASSERT_EQ(eager.fittedSurfels(), planes.size());

  LocalMap lazy;
  lazy.build({}, planes);
  lazy.usePlaneSurfels(5, 1.0, fit);
  EXPECT_EQ(lazy.fittedSurfels(), 0u);
  // Reverse order on two threads at once, each point asked for by both.
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&lazy, n = planes.size()] {
      for (size_t i = n; i-- > 0;) lazy.planeSurfel(static_cast<uint32_t>(i));
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(lazy.fittedSurfels(), planes.size());  // each fitted once
  size_t valid = 0;
  for (uint32_t i = 0; i < planes.size(); ++i) {
    const PlaneSurfel &a = eager.planeSurfel(i), &b = lazy.planeSurfel(i);
    ASSERT_EQ(a.valid, b.valid) << i;
    EXPECT_EQ(a.centroid, b.centroid) << i;
    EXPECT_EQ(a.normal, b.normal) << i;
    valid += a.valid;
  }
  EXPECT_GT(valid, planes.size() / 2);
  // A rebuild forgets the fits but keeps surfels on.
  lazy.build({}, roomPoints(100, 6));
  EXPECT_TRUE(lazy.hasPlaneSurfels());
  EXPECT_EQ(lazy.fittedSurfels(), 0u);
}

}  // namespace
}  // namespace legslam
