// Deskewing against an analytic constant-velocity motion: a known scene scanned while moving is flat again.
#include <gtest/gtest.h>

#include "core/test_lidar_scene.hpp"
#include "legslam/core/lidar/deskew.hpp"

namespace legslam {
namespace {

// Largest distance of the scan's points (moved to the world by T_world_ref) from the ground plane z = -1.5
// among points that hit the ground.
double groundFlatnessError(const Scan& scan, const Pose3& T_world_ref) {
  double worst = 0;
  for (const auto& p : scan.points) {
    const Eigen::Vector3d w = T_world_ref * Eigen::Vector3d(p.x, p.y, p.z);
    if (std::abs(w.z() + 1.5) < 0.5) worst = std::max(worst, std::abs(w.z() + 1.5));
  }
  return worst;
}

TEST(Deskew, ConstantVelocityRestoresFlatGround) {
  test::Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), -1.5});  // ground, 1.5 m below the sensor at start
  LidarModel model;
  model.vertical_fov_max_deg = -2.0;  // all beams look down at the ground
  model.max_range = 60;
  // Fast legged-robot-like motion: 1.5 m/s forward, 0.3 m/s down, pitching and yawing.
  const Eigen::Vector3d w(0.4, 0.8, 1.2), v(1.5, 0.2, -0.3);
  const auto motion = constantVelocityMotion(w, v);
  const Pose3 T_world_ref = Pose3::identity();
  Scan scan = test::scanScene(scene, model, [&](double dt) { return T_world_ref * motion(dt); });
  ASSERT_GT(scan.points.size(), 10000u);

  const double before = groundFlatnessError(scan, T_world_ref);
  EXPECT_GT(before, 0.05) << "the motion must distort the scan for this test to mean anything";
  deskewScan(scan, motion);
  const double after = groundFlatnessError(scan, T_world_ref);
  EXPECT_LT(after, 1e-3);
}

TEST(Deskew, PointsMatchTheirTrueReferencePositionAndKeepTime) {
  test::Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), -1.0});
  scene.planes.push_back({Eigen::Vector3d::UnitX(), 8.0});
  scene.planes.push_back({-Eigen::Vector3d::UnitX(), 8.0});
  scene.planes.push_back({Eigen::Vector3d::UnitY(), 6.0});
  scene.planes.push_back({-Eigen::Vector3d::UnitY(), 6.0});
  LidarModel model;
  const auto motion = constantVelocityMotion(Eigen::Vector3d(0.1, -0.2, 2.0), Eigen::Vector3d(2.0, -0.5, 0.1));
  const Scan raw = test::scanScene(scene, model, motion);
  Scan scan = raw;
  deskewScan(scan, motion);
  ASSERT_EQ(scan.points.size(), raw.points.size());
  double worst = 0;
  for (size_t i = 0; i < raw.points.size(); ++i) {
    const auto& p = raw.points[i];
    const Eigen::Vector3d expected = motion(p.time) * Eigen::Vector3d(p.x, p.y, p.z);
    const Eigen::Vector3d got(scan.points[i].x, scan.points[i].y, scan.points[i].z);
    worst = std::max(worst, (got - expected).norm());
    ASSERT_EQ(scan.points[i].time, p.time);
  }
  EXPECT_LT(worst, 1e-3);
}

TEST(Deskew, ScanWithoutTimeIsLeftAlone) {
  Scan scan;
  scan.has_time = false;
  scan.points.push_back({1, 2, 3, 0, 0.05f, 0});
  deskewScan(scan, constantVelocityMotion(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 0)));
  EXPECT_EQ(scan.points[0].x, 1);
  EXPECT_EQ(scan.points[0].y, 2);
  EXPECT_EQ(scan.points[0].z, 3);
}

}  // namespace
}  // namespace legslam
