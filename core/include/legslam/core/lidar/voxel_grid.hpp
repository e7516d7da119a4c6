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

/// The points whose distance from the origin lies in [min_range, max_range] (non-finite points dropped).
/// The same for x y z intensity points: intensity is averaged too.
std::vector<Eigen::Vector4f> voxelDownsample(const std::vector<Eigen::Vector4f>& xyzi, double leaf);

/// Packs the voxel of p (21 bits per axis: +-1M voxels, +-200 km at 0.2 m) into one key.
uint64_t voxelKey(const Eigen::Vector3f& p, float inv_leaf);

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

std::vector<Eigen::Vector3f> cropRange(const std::vector<Eigen::Vector3f>& pts, double min_range, double max_range);

}  // namespace legslam
