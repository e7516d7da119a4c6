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

// The same grouping with std::map on the library's own voxel keys: the centroids must be equal bit for bit
// (double sums in input order, voxels in order of first appearance).
template <int N>
std::vector<Eigen::Matrix<float, N, 1>> oracle(const std::vector<Eigen::Matrix<float, N, 1>>& pts, double leaf) {
  const float inv_leaf = static_cast<float>(1.0 / leaf);
  std::map<uint64_t, size_t> slot;
  std::vector<std::pair<Eigen::Matrix<double, N, 1>, int>> sums;
  for (const auto& p : pts) {
    const auto [it, inserted] = slot.try_emplace(voxelKey(p.template head<3>(), inv_leaf), sums.size());
    if (inserted) sums.emplace_back(Eigen::Matrix<double, N, 1>::Zero(), 0);
    sums[it->second].first += p.template cast<double>();
    ++sums[it->second].second;
  }
  std::vector<Eigen::Matrix<float, N, 1>> out;
  for (const auto& [sum, n] : sums) out.push_back((sum / n).template cast<float>());
  return out;
}

// Bit for bit against the oracle: a scan-like input that shrinks tenfold, one where nearly every point is its
// own voxel (the hash table grows during the call), a large one, a tiny one, and x y z intensity points.
TEST(VoxelGrid, CentroidsEqualAnOrderedGroupingBitForBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-30.f, 30.f);
  const auto cloud = [&](size_t n, float z_scale) {
    std::vector<Eigen::Vector3f> pts(n);
    for (auto& p : pts) p = Eigen::Vector3f(u(rng), u(rng), z_scale * u(rng));
    return pts;
  };
  const std::vector<std::pair<size_t, double>> calls = {{25000, 0.4}, {6000, 0.001}, {200000, 0.01}, {20, 0.5}, {1, 1.0}};
  for (size_t c = 0; c < calls.size(); ++c) {
    SCOPED_TRACE(c);
    const auto pts = cloud(calls[c].first, 0.1f);
    const auto out = voxelDownsample(pts, calls[c].second);
    const auto want = oracle(pts, calls[c].second);
    ASSERT_EQ(out.size(), want.size());
    EXPECT_TRUE(out == want);
  }
  std::vector<Eigen::Vector4f> xyzi(5000);
  for (auto& p : xyzi) p = Eigen::Vector4f(u(rng), u(rng), u(rng), u(rng));
  EXPECT_TRUE(voxelDownsample(xyzi, 2.0) == oracle(xyzi, 2.0));
  EXPECT_TRUE(voxelDownsample(std::vector<Eigen::Vector3f>{}, 0.4).empty());
}

}  // namespace
}  // namespace legslam
