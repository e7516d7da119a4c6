// Voxel-grid downsampling against a brute-force grouping.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <tuple>

#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {
namespace {

TEST(VoxelGrid, CentroidPerVoxelInFirstAppearanceOrder) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  std::vector<Eigen::Vector3f> pts(20000);
  for (auto& p : pts) p = Eigen::Vector3f(u(rng), u(rng), 0.1f * u(rng));
  const double leaf = 0.7;
  const auto out = voxelDownsample(pts, leaf);

  // Oracle: group by integer voxel coordinates with std::map, remember first appearance.
  using Key = std::tuple<long, long, long>;
  std::map<Key, std::pair<Eigen::Vector3d, int>> groups;
  std::map<Key, size_t> first;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Key k{long(std::floor(pts[i].x() / leaf)), long(std::floor(pts[i].y() / leaf)),
                long(std::floor(pts[i].z() / leaf))};
    auto& g = groups.try_emplace(k, Eigen::Vector3d::Zero(), 0).first->second;
    g.first += pts[i].cast<double>();
    ++g.second;
    first.emplace(k, i);
  }
  std::vector<std::pair<size_t, Eigen::Vector3d>> expected;
  for (const auto& [k, g] : groups) expected.emplace_back(first[k], g.first / g.second);
  std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) { return a.first < b.first; });

  ASSERT_EQ(out.size(), expected.size());
  for (size_t i = 0; i < out.size(); ++i) EXPECT_LT((out[i].cast<double>() - expected[i].second).norm(), 1e-5);
  EXPECT_EQ(voxelDownsample(pts, leaf), out);  // deterministic
}

TEST(VoxelGrid, NegativeCoordinatesAndNonPositiveLeaf) {
  const std::vector<Eigen::Vector3f> pts{{-0.05f, 0.05f, 0.f}, {0.05f, 0.05f, 0.f}, {0.06f, 0.04f, 0.f}};
  const auto out = voxelDownsample(pts, 0.1);
  ASSERT_EQ(out.size(), 2u);  // x = -0.05 lies in voxel -1, the others in voxel 0
  EXPECT_NEAR(out[0].x(), -0.05f, 1e-6);
  EXPECT_NEAR(out[1].x(), 0.055f, 1e-6);
  EXPECT_EQ(voxelDownsample(pts, 0.0), pts);
}

}  // namespace
}  // namespace legslam
