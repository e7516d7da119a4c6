#include "legslam/core/lidar/voxel_submap.hpp"

namespace legslam {

VoxelSubmap::VoxelSubmap(double leaf) : inv_leaf_(static_cast<float>(1.0 / leaf)) {}

void VoxelSubmap::accumulate(const std::vector<Eigen::Vector3f>& points, const Pose3& T, int sign) {
  const Eigen::Matrix3f R = T.R().cast<float>();
  const Eigen::Vector3f t = T.t.cast<float>();
  for (const Eigen::Vector3f& local : points) {
    const Eigen::Vector3f p = R * local + t;  // the same float operations on add and remove: the same voxel
    if (!p.allFinite()) continue;
    const uint64_t key = voxelKey(p, inv_leaf_);
    if (sign > 0) {
      auto [it, inserted] = slot_of_.try_emplace(key, 0u);
      if (inserted) {
        if (free_slots_.empty()) {
          it.value() = static_cast<uint32_t>(voxels_.size());
          voxels_.emplace_back();
        } else {
          it.value() = free_slots_.back();
          free_slots_.pop_back();
        }
      }
      Voxel& v = voxels_[it->second];
      v.sum += p.cast<double>();
      ++v.count;
    } else {
      const auto it = slot_of_.find(key);
      if (it == slot_of_.end()) continue;  // cannot happen for points that were added
      Voxel& v = voxels_[it->second];
      if (--v.count == 0) {
        v.sum.setZero();
        free_slots_.push_back(it->second);
        slot_of_.erase(it);
      } else {
        v.sum -= p.cast<double>();
      }
    }
  }
}

void VoxelSubmap::add(int id, const std::vector<Eigen::Vector3f>& points, const Pose3& T) {
  if (contains(id)) remove(id, points);
  pose_of_[id] = T;
  accumulate(points, T, +1);
}

void VoxelSubmap::remove(int id, const std::vector<Eigen::Vector3f>& points) {
  const auto it = pose_of_.find(id);
  if (it == pose_of_.end()) return;
  accumulate(points, it->second, -1);
  pose_of_.erase(it);
}

void VoxelSubmap::move(int id, const std::vector<Eigen::Vector3f>& points, const Pose3& T) {
  const auto it = pose_of_.find(id);
  if (it == pose_of_.end()) return add(id, points, T);
  accumulate(points, it->second, -1);
  it->second = T;
  accumulate(points, T, +1);
}

std::vector<int> VoxelSubmap::memberIds() const {
  std::vector<int> ids;
  ids.reserve(pose_of_.size());
  for (const auto& [id, pose] : pose_of_) ids.push_back(id);
  return ids;
}

std::vector<Eigen::Vector3f> VoxelSubmap::centroids() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(slot_of_.size());
  for (const Voxel& v : voxels_) {  // slot order: set by the sequence of calls alone
    if (v.count > 0) out.push_back((v.sum / v.count).cast<float>());
  }
  return out;
}

}  // namespace legslam
