#pragma once
// Voxel-grid downsampling without PCL.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace legslam {

/// One point per occupied cubic voxel of edge `leaf` (m): the centroid of the points inside it. The output
/// is in order of each voxel's first point in the input, so the result is deterministic. leaf <= 0 copies.
std::vector<Eigen::Vector3f> voxelDownsample(const std::vector<Eigen::Vector3f>& pts, double leaf);

/// The same for x y z intensity points: intensity is averaged too.
std::vector<Eigen::Vector4f> voxelDownsample(const std::vector<Eigen::Vector4f>& xyzi, double leaf);

/// floor(x) as an integer for finite x well inside the int64 range. Inline and without libm's floorf, which
/// is a function call on the baseline x86-64 target: voxel keys are computed for every point of every scan
/// and every keyframe that enters or leaves the submap.
inline int64_t floorToInt(float x) {
  const auto i = static_cast<int64_t>(x);  // truncates toward zero
  return i - static_cast<int64_t>(static_cast<float>(i) > x);
}

/// Packs the voxel of p (21 bits per axis: +-1M voxels, +-200 km at 0.2 m) into one key.
inline uint64_t voxelKey(const Eigen::Vector3f& p, float inv_leaf) {
  constexpr int64_t kOffset = 1 << 20;
  constexpr uint64_t kMask = (1u << 21) - 1;
  const auto ix = static_cast<uint64_t>(floorToInt(p.x() * inv_leaf) + kOffset) & kMask;
  const auto iy = static_cast<uint64_t>(floorToInt(p.y() * inv_leaf) + kOffset) & kMask;
  const auto iz = static_cast<uint64_t>(floorToInt(p.z() * inv_leaf) + kOffset) & kMask;
  return (ix << 42) | (iy << 21) | iz;
}

/// Hash for voxel keys: std::hash of an integer is the identity and robin_map keeps the low bits, which would
/// hold only z; mix first.
struct VoxelKeyHash {
  size_t operator()(uint64_t k) const {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<size_t>(k);
  }
};

/// The points whose distance from the origin lies in [min_range, max_range] (non-finite points dropped).
std::vector<Eigen::Vector3f> cropRange(const std::vector<Eigen::Vector3f>& pts, double min_range, double max_range);

}  // namespace legslam
