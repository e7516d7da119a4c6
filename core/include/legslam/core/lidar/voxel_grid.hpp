#pragma once
// Voxel-grid downsampling without PCL.
#include <Eigen/Core>
#include <vector>

namespace legslam {

/// One point per occupied cubic voxel of edge `leaf` (m): the centroid of the points inside it. The output
/// is in order of each voxel's first point in the input, so the result is deterministic. leaf <= 0 copies.
std::vector<Eigen::Vector3f> voxelDownsample(const std::vector<Eigen::Vector3f>& pts, double leaf);

/// The points whose distance from the origin lies in [min_range, max_range] (non-finite points dropped).
std::vector<Eigen::Vector3f> cropRange(const std::vector<Eigen::Vector3f>& pts, double min_range, double max_range);

}  // namespace legslam
