#include "legslam/core/lidar/voxel_grid.hpp"

#include <tsl/robin_map.h>

#include <cmath>
#include <cstdint>

namespace legslam {

namespace {
// 21 bits per axis: +-1M voxels, i.e. +-200 km at 0.2 m.
inline uint64_t voxelKey(const Eigen::Vector3f& p, float inv_leaf) {
  constexpr int64_t kOffset = 1 << 20;
  constexpr uint64_t kMask = (1u << 21) - 1;
  const auto ix = static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.x() * inv_leaf)) + kOffset) & kMask;
  const auto iy = static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.y() * inv_leaf)) + kOffset) & kMask;
  const auto iz = static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.z() * inv_leaf)) + kOffset) & kMask;
  return (ix << 42) | (iy << 21) | iz;
}

// std::hash of an integer is the identity; robin_map keeps the low bits, which would hold only z. Mix first.
struct VoxelKeyHash {
  size_t operator()(uint64_t k) const {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<size_t>(k);
  }
};
}  // namespace

std::vector<Eigen::Vector3f> voxelDownsample(const std::vector<Eigen::Vector3f>& pts, double leaf) {
  if (leaf <= 0.0) return pts;
  const float inv_leaf = static_cast<float>(1.0 / leaf);
  tsl::robin_map<uint64_t, uint32_t, VoxelKeyHash> slot_of;
  slot_of.reserve(pts.size() / 2 + 16);
  std::vector<Eigen::Vector3d> sum;  // double sums: centroids stay exact for far-away points
  std::vector<uint32_t> count;
  sum.reserve(pts.size() / 2 + 16);
  count.reserve(pts.size() / 2 + 16);
  for (const auto& p : pts) {
    if (!p.allFinite()) continue;
    auto [it, inserted] = slot_of.try_emplace(voxelKey(p, inv_leaf), static_cast<uint32_t>(sum.size()));
    if (inserted) {
      sum.push_back(p.cast<double>());
      count.push_back(1);
    } else {
      sum[it->second] += p.cast<double>();
      ++count[it->second];
    }
  }
  std::vector<Eigen::Vector3f> out(sum.size());
  for (size_t i = 0; i < sum.size(); ++i) out[i] = (sum[i] / count[i]).cast<float>();
  return out;
}

std::vector<Eigen::Vector3f> cropRange(const std::vector<Eigen::Vector3f>& pts, double min_range, double max_range) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(pts.size());
  const double lo2 = min_range * min_range, hi2 = max_range * max_range;
  for (const auto& p : pts) {
    const double r2 = p.squaredNorm();
    if (p.allFinite() && r2 >= lo2 && r2 <= hi2) out.push_back(p);
  }
  return out;
}

}  // namespace legslam
