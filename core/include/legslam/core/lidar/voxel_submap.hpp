#pragma once
// A submap kept as running voxel sums: keyframes' points join, leave and move without the whole submap being
// merged and downsampled again at every keyframe. centroids() is what voxelDownsample of the members' world
// points gives (each voxel's mean), in an order fixed by the sequence of calls, so runs are deterministic.
#include <Eigen/Core>
#include <map>
#include <vector>

#include <tsl/robin_map.h>

#include "legslam/core/lidar/voxel_grid.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam {

class VoxelSubmap {
 public:
  explicit VoxelSubmap(double leaf);

  /// Adds member `id`'s points (sensor frame) at pose T (world <- sensor). remove() and move() must be given
  /// the same points: they are transformed again with the pose they were added at.
  void add(int id, const std::vector<Eigen::Vector3f>& points, const Pose3& T);
  void remove(int id, const std::vector<Eigen::Vector3f>& points);
  /// Re-places a member at a new pose (remove + add).
  void move(int id, const std::vector<Eigen::Vector3f>& points, const Pose3& T);
  bool contains(int id) const { return members_.count(id) > 0; }
  /// The pose member `id` was placed at.
  const Pose3& poseOf(int id) const { return members_.at(id).pose; }
  /// Member ids, ascending.
  std::vector<int> memberIds() const;

  /// One point per occupied voxel: the mean of the members' points in it.
  std::vector<Eigen::Vector3f> centroids() const;
  size_t voxelCount() const { return slot_of_.size(); }

 private:
  struct Voxel {
    Eigen::Vector3d sum{Eigen::Vector3d::Zero()};
    uint32_t count = 0;
    uint64_t key = 0;  ///< its key in slot_of_
  };
  /// A member: its pose, and the voxel (index into voxels_) each of its points went to, so that taking it out
  /// needs no hash lookups (kNoVoxel for a point that was not finite in the world frame).
  struct Member {
    Pose3 pose;
    std::vector<uint32_t> voxel_of;
  };
  static constexpr uint32_t kNoVoxel = UINT32_MAX;
  void insert(const std::vector<Eigen::Vector3f>& points, Member* member, bool hinted);
  void takeOut(const std::vector<Eigen::Vector3f>& points, const Member& member);

  float inv_leaf_;
  std::map<int, Member> members_;  ///< the members, the poses they are placed at and their points' voxels
  tsl::robin_map<uint64_t, uint32_t, VoxelKeyHash> slot_of_;  ///< voxel key -> index into voxels_
  std::vector<Voxel> voxels_;
  std::vector<uint32_t> free_slots_;  ///< emptied voxels_ entries, reused by new voxels
};

}  // namespace legslam
