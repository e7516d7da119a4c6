// The incrementally kept submap against the batch it replaces: voxelDownsample of the members' world points.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

#include "legslam/core/lidar/voxel_grid.hpp"
#include "legslam/core/lidar/voxel_submap.hpp"

namespace legslam {
namespace {

std::vector<Eigen::Vector3f> cloud(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-8.f, 8.f);
  std::vector<Eigen::Vector3f> pts(3000);
  for (auto& p : pts) p = Eigen::Vector3f(u(rng), u(rng), 0.3f * u(rng));
  return pts;
}

Pose3 pose(double yaw, double x, double y) {
  return Pose3(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(x, y, 0.1));
}

std::vector<Eigen::Vector3f> sorted(std::vector<Eigen::Vector3f> v) {
  std::sort(v.begin(), v.end(), [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  return v;
}

// What the submap must hold: the members' points at their poses, merged and voxel-downsampled.
std::vector<Eigen::Vector3f> batch(const std::vector<std::vector<Eigen::Vector3f>>& clouds,
                                   const std::map<int, Pose3>& members, double leaf) {
  std::vector<Eigen::Vector3f> world;
  for (const auto& [id, T] : members) {
    const Eigen::Matrix3f R = T.R().cast<float>();
    const Eigen::Vector3f t = T.t.cast<float>();
    for (const auto& p : clouds[id]) world.push_back(R * p + t);
  }
  return voxelDownsample(world, leaf);
}

void expectSameCentroids(const std::vector<Eigen::Vector3f>& got, const std::vector<Eigen::Vector3f>& want) {
  ASSERT_EQ(got.size(), want.size());
  const auto a = sorted(got), b = sorted(want);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-5f) << i;
}

// Keyframe clouds cloud(first_seed), cloud(first_seed + 1), ...; the first `joined` of them added to the
// submap at the poses pose_of(id), which `members` keeps as the batch's reference.
struct SubmapFixture {
  double leaf = 0.4;
  std::vector<std::vector<Eigen::Vector3f>> clouds;
  VoxelSubmap map{leaf};
  std::map<int, Pose3> members;

  template <class PoseOf>
  SubmapFixture(unsigned first_seed, int count, int joined, PoseOf pose_of) {
    for (int i = 0; i < count; ++i) clouds.push_back(cloud(first_seed + static_cast<unsigned>(i)));
    for (int id = 0; id < joined; ++id) {
      members[id] = pose_of(id);
      map.add(id, clouds[id], members[id]);
    }
  }
  void expectBatch() const { expectSameCentroids(map.centroids(), batch(clouds, members, leaf)); }
};

TEST(VoxelSubmap, FollowsAddsMovesAndRemovesLikeTheBatchDownsample) {
  SubmapFixture f(0, 6, 4, [](int id) { return pose(0.1 * id, 1.5 * id, -0.5 * id); });
  auto& [leaf, clouds, map, members] = f;
  f.expectBatch();
  EXPECT_EQ(map.memberIds(), (std::vector<int>{0, 1, 2, 3}));

  members[2] = pose(0.25, 3.1, -0.9);  // the smoother moved it
  map.move(2, clouds[2], members[2]);
  map.remove(0, clouds[0]);
  members.erase(0);
  members[5] = pose(-0.4, -2, 2);
  map.add(5, clouds[5], members[5]);
  f.expectBatch();
  EXPECT_TRUE(map.contains(5));
  EXPECT_FALSE(map.contains(0));
  EXPECT_EQ(map.poseOf(2).t, members[2].t);

  for (const auto& [id, T] : members) map.remove(id, clouds[id]);
  EXPECT_TRUE(map.centroids().empty());
  EXPECT_EQ(map.voxelCount(), 0u);
}

// The smoother's window moves its keyframes by millimetres at every update: most points stay in their voxel
// (which the submap reuses without a hash lookup), a few cross into a neighbour, some voxels empty and their
// slots are reused by others. Checked against the batch after every step, with a keyframe joining and one
// leaving in between.
TEST(VoxelSubmap, SmallRepeatedMovesStayEqualToTheBatch) {
  SubmapFixture f(10, 4, 3, [](int id) { return pose(0.05 * id, 0.7 * id, 0.2 * id); });
  auto& [leaf, clouds, map, members] = f;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> mm(-0.004, 0.004);
  for (int step = 0; step < 12; ++step) {
    for (auto& [id, T] : members) {
      T = Pose3(T.q * Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * mm(rng), Eigen::Vector3d::UnitZ())),
                T.t + Eigen::Vector3d(mm(rng), mm(rng), mm(rng)));
      map.move(id, clouds[id], T);
    }
    if (step == 4) {
      members[3] = pose(-0.1, -0.5, 0.3);
      map.add(3, clouds[3], members[3]);
    }
    if (step == 8) {
      map.remove(0, clouds[0]);
      members.erase(0);
    }
    SCOPED_TRACE(step);
    f.expectBatch();
  }
}

TEST(VoxelSubmap, SameCallsSameOrder) {
  const auto a = cloud(1), b = cloud(2);
  auto run = [&] {
    VoxelSubmap m(0.2);
    m.add(0, a, pose(0, 0, 0));
    m.add(1, b, pose(0.3, 1, 0));
    m.remove(0, a);
    m.add(2, a, pose(-0.2, 0, 1));
    return m.centroids();
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace legslam
