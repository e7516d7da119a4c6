#include "legslam/core/lidar/voxel_submap.hpp"

#include <algorithm>

namespace legslam {

VoxelSubmap::VoxelSubmap(double leaf) : inv_leaf_(static_cast<float>(1.0 / leaf)) {}

void VoxelSubmap::insert(const std::vector<Eigen::Vector3f>& points, Member* member, bool hinted) {
  const Eigen::Matrix3f R = member->pose.R().cast<float>();
  const Eigen::Vector3f t = member->pose.t.cast<float>();
  std::vector<uint32_t>& voxel_of = member->voxel_of;
  // hinted: voxel_of still holds where the points were before a move. A live voxel with the point's key is
  // the one slot_of_ would give (a voxel is live, count > 0, exactly while its key maps to it), and a small
  // move leaves most points in their voxel: those skip the hash lookup.
  if (!hinted || voxel_of.size() != points.size()) {
    hinted = false;
    voxel_of.assign(points.size(), kNoVoxel);
  }
  constexpr size_t kAhead = 8;
  for (size_t i = 0; i < points.size(); ++i) {
    if (hinted && i + kAhead < points.size() && voxel_of[i + kAhead] != kNoVoxel)
      __builtin_prefetch(&voxels_[voxel_of[i + kAhead]]);
    const uint32_t before = voxel_of[i];
    voxel_of[i] = kNoVoxel;
    const Eigen::Vector3f p = R * points[i] + t;  // the same float operations as in takeOut
    if (!p.allFinite()) continue;
    const uint64_t key = voxelKey(p, inv_leaf_);
    if (before != kNoVoxel && voxels_[before].count > 0 && voxels_[before].key == key) {
      Voxel& v = voxels_[before];
      v.sum += p.cast<double>();
      ++v.count;
      voxel_of[i] = before;
      continue;
    }
    auto [it, inserted] = slot_of_.try_emplace(key, 0u);
    if (inserted) {
      if (free_slots_.empty()) {
        it.value() = static_cast<uint32_t>(voxels_.size());
        voxels_.emplace_back();
      } else {
        it.value() = free_slots_.back();
        free_slots_.pop_back();
      }
      voxels_[it->second].key = key;
    }
    Voxel& v = voxels_[it->second];
    v.sum += p.cast<double>();
    ++v.count;
    voxel_of[i] = it->second;
  }
}

void VoxelSubmap::takeOut(const std::vector<Eigen::Vector3f>& points, const Member& member) {
  const Eigen::Matrix3f R = member.pose.R().cast<float>();
  const Eigen::Vector3f t = member.pose.t.cast<float>();
  constexpr size_t kAhead = 8;  // the voxels are scattered in memory: each is asked for a few points early
  const size_t n = std::min(points.size(), member.voxel_of.size());
  for (size_t i = 0; i < n; ++i) {
    if (i + kAhead < n && member.voxel_of[i + kAhead] != kNoVoxel)
      __builtin_prefetch(&voxels_[member.voxel_of[i + kAhead]]);
    const uint32_t slot = member.voxel_of[i];
    if (slot == kNoVoxel) continue;
    Voxel& v = voxels_[slot];
    if (--v.count == 0) {
      v.sum.setZero();
      free_slots_.push_back(slot);
      slot_of_.erase(v.key);
    } else {
      const Eigen::Vector3f p = R * points[i] + t;  // as in insert: the same bits are taken out
      v.sum -= p.cast<double>();
    }
  }
}

void VoxelSubmap::add(int id, const std::vector<Eigen::Vector3f>& points, const Pose3& T) {
  if (contains(id)) remove(id, points);
  Member& m = members_[id];
  m.pose = T;
  insert(points, &m, false);
}

void VoxelSubmap::remove(int id, const std::vector<Eigen::Vector3f>& points) {
  const auto it = members_.find(id);
  if (it == members_.end()) return;
  takeOut(points, it->second);
  members_.erase(it);
}

void VoxelSubmap::move(int id, const std::vector<Eigen::Vector3f>& points, const Pose3& T) {
  const auto it = members_.find(id);
  if (it == members_.end()) return add(id, points, T);
  takeOut(points, it->second);
  it->second.pose = T;
  insert(points, &it->second, true);
}

std::vector<int> VoxelSubmap::memberIds() const {
  std::vector<int> ids;
  ids.reserve(members_.size());
  for (const auto& [id, member] : members_) ids.push_back(id);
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
