#include "legslam/core/lidar/voxel_grid.hpp"

#include <tsl/robin_map.h>

#include <cmath>
#include <cstdint>

namespace legslam {

namespace {
/// Centroid of each voxel (over all N coordinates of the point; the first three pick the voxel).
template <int N>
std::vector<Eigen::Matrix<float, N, 1>> voxelAverage(const std::vector<Eigen::Matrix<float, N, 1>>& pts, double leaf) {
  if (leaf <= 0.0) return pts;
  const float inv_leaf = static_cast<float>(1.0 / leaf);
  tsl::robin_map<uint64_t, uint32_t, VoxelKeyHash> slot_of;
  slot_of.reserve(pts.size() / 2 + 16);
  std::vector<Eigen::Matrix<double, N, 1>> sum;  // double sums: centroids stay exact for far-away points
  std::vector<uint32_t> count;
  sum.reserve(pts.size() / 2 + 16);
  count.reserve(pts.size() / 2 + 16);
  // Consecutive points of a scan (neighbouring columns of a ring) mostly share a voxel: the last voxel is
  // checked before the hash map.
  uint64_t last_key = 0;
  uint32_t last_slot = UINT32_MAX;
  for (const auto& p : pts) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3f xyz = p.template head<3>();
    const uint64_t key = voxelKey(xyz, inv_leaf);
    if (last_slot == UINT32_MAX || key != last_key) {
      auto [it, inserted] = slot_of.try_emplace(key, static_cast<uint32_t>(sum.size()));
      last_key = key;
      last_slot = it->second;
      if (inserted) {
        sum.push_back(p.template cast<double>());
        count.push_back(1);
        continue;
      }
    }
    sum[last_slot] += p.template cast<double>();
    ++count[last_slot];
  }
  std::vector<Eigen::Matrix<float, N, 1>> out(sum.size());
  for (size_t i = 0; i < sum.size(); ++i) out[i] = (sum[i] / count[i]).template cast<float>();
  return out;
}
}  // namespace

std::vector<Eigen::Vector3f> voxelDownsample(const std::vector<Eigen::Vector3f>& pts, double leaf) {
  return voxelAverage<3>(pts, leaf);
}

std::vector<Eigen::Vector4f> voxelDownsample(const std::vector<Eigen::Vector4f>& xyzi, double leaf) {
  return voxelAverage<4>(xyzi, leaf);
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
