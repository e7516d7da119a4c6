// Scan-to-map matching on ray-cast scenes: recovery of a known offset, gradient against numeric
// differentiation, degeneracy in a corridor.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <iostream>

#include "core/test_lidar_scene.hpp"
#include "legslam/core/lidar/deskew.hpp"
#include "legslam/core/lidar/feature_extractor.hpp"
#include "legslam/core/lidar/scan_matcher.hpp"
#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {
namespace {

using test::poseXYZYaw;
using test::roomWithBoxes;

// A world-frame feature map from scans taken at the given poses (as a keyframe map would be).
LocalMap buildMap(const test::Scene& scene, const LidarModel& model, const std::vector<Pose3>& poses,
                  const FeatureExtractor& extractor) {
  std::vector<Eigen::Vector3f> edges, planes;
  for (const Pose3& T : poses) {
    const FeatureCloud f = extractor.extract(test::scanScene(scene, model, T));
    const Eigen::Matrix3f R = T.R().cast<float>();
    const Eigen::Vector3f t = T.t.cast<float>();
    for (const auto& p : f.edges) edges.push_back(R * p + t);
    for (const auto& p : f.planes) planes.push_back(R * p + t);
  }
  LocalMap map;
  map.build(voxelDownsample(edges, 0.2), voxelDownsample(planes, 0.4));
  return map;
}

double rotationErrorDeg(const Pose3& a, const Pose3& b) {
  return so3::log(a.q.conjugate() * b.q).norm() * 180.0 / M_PI;
}

// Both plane-matching modes: a plane fit of each feature's k neighbours (LIO-SAM), and 1-NN to precomputed
// map surfels.
// The room with boxes, its feature extractor, and a map from two keyframes in it.
class RoomMatch : public ::testing::TestWithParam<bool> {
 protected:
  LocalMap roomMap() const {
    return buildMap(scene, model, {poseXYZYaw(0, 0, 0, 0), poseXYZYaw(1.5, 0.5, 0.1, 10, 1, 0)}, extractor);
  }
  LidarModel model;
  const test::Scene scene = roomWithBoxes();
  FeatureExtractor extractor{model, FeatureConfig{}};
};

TEST_P(RoomMatch, RecoversOffsetInRoomWithBoxes) {
  const bool surfels = GetParam();
  LocalMap map = roomMap();
  ASSERT_GT(map.edgeCount(), 50u);
  ASSERT_GT(map.planeCount(), 1000u);
  const MatcherConfig cfg;
  if (surfels) map.computePlaneSurfels(cfg.knn, cfg.max_neighbor_dist, cfg.plane_fit);

  const Pose3 truth = poseXYZYaw(0.8, 0.3, 0.05, 5, 1, -1);
  const FeatureCloud scan = extractor.extract(test::scanScene(scene, model, truth));
  // 0.3 m and 3 deg away from the truth.
  Vector6d offset;
  offset << Eigen::Vector3d(0.5, -0.6, 0.8).normalized() * (3.0 * M_PI / 180), Eigen::Vector3d(0.2, -0.2, 0.1);
  const Pose3 initial = truth.retract(offset);
  ASSERT_NEAR(offset.tail<3>().norm(), 0.3, 1e-12);

  const ScanMatcher matcher(cfg);
  const MatchResult r = matcher.match(scan, map, initial);
  EXPECT_TRUE(r.ok);
  EXPECT_TRUE(r.converged);
  EXPECT_FALSE(r.degenerate) << r.eigenvalues.transpose();
  EXPECT_LT((r.pose.t - truth.t).norm(), 0.01);
  EXPECT_LT(rotationErrorDeg(r.pose, truth), 0.1);
  EXPECT_GT(r.edge_matches, 20);
  EXPECT_GT(r.plane_matches, 500);
  EXPECT_LT(r.rmse, 0.03);
  // Information is symmetric positive definite and agrees with a fresh linearization at the solution.
  const MatchLinearization lin = linearizeScanToMap(scan, map, r.pose, cfg);
  EXPECT_LT((r.information - lin.H).norm(), 0.05 * lin.H.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix6d>(r.information).eigenvalues().minCoeff(), 100.0);
}

INSTANTIATE_TEST_SUITE_P(PlaneModes, RoomMatch, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "MapSurfels" : "PerFeatureFit"; });

// The whole front end on a scan taken while moving (1 m/s, turning and rocking like a walking robot):
// deskewing, features, matching against a keyframe map from varied heights and attitudes.
TEST(ScanMatcher, DeskewedScanFromAMovingSensorMatchesToMillimetres) {
  LidarModel model;
  const test::Scene scene = roomWithBoxes();
  FeatureExtractor extractor(model, FeatureConfig{});
  std::vector<Pose3> keyframes;
  for (int k = 0; k < 5; ++k)
    keyframes.push_back(poseXYZYaw(0.4 * k, 0.1 * k, 0.04 * ((k % 3) - 1), 2.0 * k, (k % 2) ? 0.6 : -0.6, 0.5 * ((k % 3) - 1)));
  LocalMap map = buildMap(scene, model, keyframes, extractor);
  const MatcherConfig cfg;
  map.computePlaneSurfels(cfg.knn, cfg.max_neighbor_dist, cfg.plane_fit);

  const Pose3 start = poseXYZYaw(0.9, 0.25, 0.02, 4, 0.3, -0.4);
  const auto motion = constantVelocityMotion(Eigen::Vector3d(0.15, -0.2, 0.6), Eigen::Vector3d(1.0, 0.1, 0.05));
  const Scan raw = test::scanScene(scene, model, [&](double dt) { return start * motion(dt); });
  Vector6d offset;  // an IMU-predicted guess: 5 cm, 0.6 deg off
  offset << 0.006, -0.005, 0.008, 0.03, -0.03, 0.02;
  const Pose3 initial = start.retract(offset);

  Scan deskewed = raw;
  deskewScan(deskewed, motion);
  const MatchResult good = ScanMatcher(cfg).match(extractor.extract(deskewed), map, initial);
  ASSERT_TRUE(good.ok);
  EXPECT_TRUE(good.converged);
  EXPECT_LT((good.pose.t - start.t).norm(), 0.005);
  EXPECT_LT(rotationErrorDeg(good.pose, start), 0.05);

  // Without deskewing the same scan is off by centimetres: the test above means something.
  const MatchResult skewed = ScanMatcher(cfg).match(extractor.extract(raw), map, initial);
  EXPECT_GT((skewed.pose.t - start.t).norm() + rotationErrorDeg(skewed.pose, start) * M_PI / 180 * 10, 0.03);
  std::cout << "moving sensor: deskewed error " << (good.pose.t - start.t).norm() << " m, "
            << rotationErrorDeg(good.pose, start) << " deg; not deskewed " << (skewed.pose.t - start.t).norm() << " m, "
            << rotationErrorDeg(skewed.pose, start) << " deg\n";
}

TEST(ScanMatcher, ParallelSearchGivesIdenticalResults) {
  LidarModel model;
  const test::Scene scene = roomWithBoxes();
  FeatureExtractor extractor(model, FeatureConfig{});
  const LocalMap map = buildMap(scene, model, {poseXYZYaw(0, 0, 0, 0)}, extractor);
  const FeatureCloud scan = extractor.extract(test::scanScene(scene, model, poseXYZYaw(0.5, 0.2, 0, 3)));
  MatcherConfig serial, parallel;
  parallel.threads = 2;
  const Pose3 initial = poseXYZYaw(0.6, 0.1, 0.05, 1);
  const MatchResult a = ScanMatcher(serial).match(scan, map, initial);
  const MatchResult b = ScanMatcher(parallel).match(scan, map, initial);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.plane_matches, b.plane_matches);
  EXPECT_EQ(a.pose.t, b.pose.t);  // bitwise: the same sums in the same order
  EXPECT_EQ(a.pose.q.coeffs(), b.pose.q.coeffs());
  EXPECT_EQ(a.information, b.information);
}

// Reusing a feature's neighbours when the pose moved too little to change them is exact: the same match,
// bit for bit, with per-feature k-NN plane fits and with surfels, and many searches after the first skipped.
TEST_P(RoomMatch, ReusedNeighboursGiveTheSameMatchAsFreshSearches) {
  const bool surfels = GetParam();
  LocalMap map = roomMap();
  MatcherConfig fresh;
  fresh.reuse_neighbours = false;
  MatcherConfig reuse;
  reuse.reuse_neighbours = true;
  if (surfels) map.usePlaneSurfels(reuse.knn, reuse.max_neighbor_dist, reuse.plane_fit);
  const FeatureCloud scan = extractor.extract(test::scanScene(scene, model, poseXYZYaw(0.8, 0.3, 0.05, 5, 1, -1)));
  // An IMU-like guess (1 cm, 0.1 deg off) and a poor one (0.3 m, 3 deg): the later searches reuse most
  // neighbours after the first, and few when the pose travels far between searches.
  const std::vector<Pose3> guesses = {poseXYZYaw(0.81, 0.295, 0.05, 5.1, 1, -1), poseXYZYaw(0.6, 0.5, 0.0, 2, 0, 0)};
  for (size_t g = 0; g < guesses.size(); ++g) {
    const Pose3& initial = guesses[g];
    const MatchResult a = ScanMatcher(fresh).match(scan, map, initial);
    const MatchResult b = ScanMatcher(reuse).match(scan, map, initial);
    ASSERT_TRUE(a.ok);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.edge_matches, b.edge_matches);
    EXPECT_EQ(a.plane_matches, b.plane_matches);
    EXPECT_EQ(a.pose.t, b.pose.t);
    EXPECT_EQ(a.pose.q.coeffs(), b.pose.q.coeffs());
    EXPECT_EQ(a.information, b.information);
    EXPECT_EQ(a.searches_reused, 0);
    const int features = static_cast<int>(scan.edges.size() + scan.planes.size());
    EXPECT_GE(b.searches, features);  // the first association searches every feature
    if (g == 0) {
      EXPECT_GT(b.searches_reused, features / 3) << "searches " << b.searches;
    }
    std::cout << (surfels ? "surfels" : "plane fits") << ": " << b.searches << " searches, " << b.searches_reused
              << " reused over " << b.iterations << " iterations\n";
  }
}

TEST(ScanMatcher, GradientMatchesNumericDifferentiationOfTheRobustCost) {
  LidarModel model;
  const test::Scene scene = roomWithBoxes();
  FeatureExtractor extractor(model, FeatureConfig{});
  const LocalMap map = buildMap(scene, model, {poseXYZYaw(0, 0, 0, 0)}, extractor);
  const FeatureCloud scan = extractor.extract(test::scanScene(scene, model, poseXYZYaw(0.5, 0.2, 0, 3)));
  MatcherConfig cfg;
  const Pose3 T = poseXYZYaw(0.55, 0.17, 0.02, 3.5, 0.3, -0.2);
  const double eps = 1e-6;
  std::vector<Pose3> probes{T};
  for (int i = 0; i < 6; ++i) {
    for (const double sign : {-1.0, 1.0}) {
      Vector6d d = Vector6d::Zero();
      d(i) = sign * eps;
      probes.push_back(T.retract(d));
    }
  }
  // Keep the features whose correspondence exists at all probe poses or at none (a feature whose neighbour
  // set flips between probes would make the cost jump).
  FeatureCloud stable;
  auto keep = [&](const Eigen::Vector3f& p, bool edge) {
    FeatureCloud one;
    (edge ? one.edges : one.planes).push_back(p);
    const int base = linearizeScanToMap(one, map, T, cfg).edges + linearizeScanToMap(one, map, T, cfg).planes;
    for (const Pose3& P : probes) {
      const MatchLinearization l = linearizeScanToMap(one, map, P, cfg);
      if (l.edges + l.planes != base) return;
    }
    (edge ? stable.edges : stable.planes).push_back(p);
  };
  for (const auto& p : scan.edges) keep(p, true);
  for (const auto& p : scan.planes) keep(p, false);
  EXPECT_GT(stable.edges.size() + stable.planes.size(), 0.98 * (scan.edges.size() + scan.planes.size()));

  const MatchLinearization lin = linearizeScanToMap(stable, map, T, cfg);
  ASSERT_GT(lin.edges, 10);
  ASSERT_GT(lin.planes, 200);
  for (int i = 0; i < 6; ++i) {
    const MatchLinearization minus = linearizeScanToMap(stable, map, probes[1 + 2 * i], cfg);
    const MatchLinearization plus = linearizeScanToMap(stable, map, probes[2 + 2 * i], cfg);
    const double numeric = (plus.cost - minus.cost) / (2 * eps);
    EXPECT_NEAR(numeric, lin.g(i), 1e-3 * std::max(1.0, std::abs(lin.g(i)))) << "component " << i;
  }
  // H is the Gauss-Newton J^T W J: symmetric, positive semi-definite, and H_geometric >= H (weights <= 1).
  EXPECT_LT((lin.H - lin.H.transpose()).norm(), 1e-9 * lin.H.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix6d>(lin.H_geometric - lin.H).eigenvalues().minCoeff(), -1e-6);
}

TEST(ScanMatcher, CorridorAlongTrackTranslationIsDegenerateAndLeftUntouched) {
  LidarModel model;
  test::Scene corridor;  // infinitely long along x
  corridor.planes.push_back({Eigen::Vector3d::UnitZ(), -1.5});
  corridor.planes.push_back({Eigen::Vector3d::UnitY(), 3.0});
  corridor.planes.push_back({-Eigen::Vector3d::UnitY(), 3.0});
  FeatureExtractor extractor(model, FeatureConfig{});
  // A keyframe map of five scans along the corridor (a single 16-ring scan leaves the ground sparse).
  const LocalMap map = buildMap(corridor, model,
                                {poseXYZYaw(-3, 0, 0, 0), poseXYZYaw(-1.5, 0.2, 0.1, 1), poseXYZYaw(0, 0, 0, 0),
                                 poseXYZYaw(1.5, -0.2, -0.1, -1), poseXYZYaw(3, 0, 0, 0)},
                                extractor);
  const Pose3 truth = poseXYZYaw(1.0, 0.3, 0.0, 2);
  const FeatureCloud scan = extractor.extract(test::scanScene(corridor, model, truth));
  const Pose3 initial = poseXYZYaw(1.3, 0.1, 0.1, 5, 1.0, -1.0);

  MatcherConfig cfg;
  cfg.min_edges = 0;
  const MatchResult r = ScanMatcher(cfg).match(scan, map, initial);
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.degenerate);
  EXPECT_EQ(r.degenerate_count, 1) << r.eigenvalues.transpose();
  // The degenerate direction is the along-corridor translation: in the initial pose's frame that is R0^T e_x.
  const Vector6d d = r.degenerate_directions.col(0);
  EXPECT_LT(d.head<3>().norm(), 1e-3);
  EXPECT_GT(std::abs(d.tail<3>().dot(initial.R().transpose() * Eigen::Vector3d::UnitX())), 0.999);
  // Constrained components recovered, the along-track position kept from the initial guess.
  // The solution moved nowhere along the frozen direction, and so kept the along-track position.
  EXPECT_LT(std::abs(initial.localCoordinates(r.pose).dot(d)), 1e-3);
  EXPECT_NEAR(r.pose.t.x(), initial.t.x(), 0.01);
  EXPECT_NEAR(r.pose.t.y(), truth.t.y(), 0.01);
  EXPECT_NEAR(r.pose.t.z(), truth.t.z(), 0.01);
  EXPECT_LT(rotationErrorDeg(r.pose, truth), 0.1);
  // The strongly constrained directions are far above the threshold.
  EXPECT_LT(r.eigenvalues(0), cfg.degeneracy_threshold / 10);
  EXPECT_GT(r.eigenvalues(1), cfg.degeneracy_threshold) << r.eigenvalues.transpose();
}

TEST(ScanMatcher, CorridorWithAPriorKeepsTheAlongTrackPositionOfThePrediction) {
  // The same corridor, matched as a MAP estimate: nothing is frozen, the along-track position follows the
  // prediction (the scan has no say there), the constrained components follow the scan.
  LidarModel model;
  test::Scene corridor;
  corridor.planes.push_back({Eigen::Vector3d::UnitZ(), -1.5});
  corridor.planes.push_back({Eigen::Vector3d::UnitY(), 3.0});
  corridor.planes.push_back({-Eigen::Vector3d::UnitY(), 3.0});
  FeatureExtractor extractor(model, FeatureConfig{});
  const LocalMap map = buildMap(corridor, model,
                                {poseXYZYaw(-3, 0, 0, 0), poseXYZYaw(-1.5, 0.2, 0.1, 1), poseXYZYaw(0, 0, 0, 0),
                                 poseXYZYaw(1.5, -0.2, -0.1, -1), poseXYZYaw(3, 0, 0, 0)},
                                extractor);
  const Pose3 truth = poseXYZYaw(1.0, 0.3, 0.0, 2);
  const FeatureCloud scan = extractor.extract(test::scanScene(corridor, model, truth));
  const Pose3 initial = poseXYZYaw(1.3, 0.1, 0.1, 5, 1.0, -1.0);
  MatcherConfig cfg;
  cfg.min_edges = 0;
  MatchPrior prior;  // a prediction good to 0.5 deg and 0.1 m, in units of a 5 cm point sigma
  Vector6d sigma;
  sigma << Eigen::Vector3d::Constant(0.5 * M_PI / 180), Eigen::Vector3d::Constant(0.1);
  prior.information = 0.05 * 0.05 * Matrix6d(sigma.cwiseProduct(sigma).cwiseInverse().asDiagonal());
  const MatchResult r = ScanMatcher(cfg).match(scan, map, initial, &prior);
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.degenerate) << "still reported";
  EXPECT_NEAR(r.pose.t.x(), initial.t.x(), 0.01);
  EXPECT_NEAR(r.pose.t.y(), truth.t.y(), 0.01);
  EXPECT_NEAR(r.pose.t.z(), truth.t.z(), 0.01);
  EXPECT_LT(rotationErrorDeg(r.pose, truth), 0.1);
}

TEST_P(RoomMatch, WithAPriorTheMatchMinimisesTheScanCostPlusThePrior) {
  LocalMap map = roomMap();
  MatcherConfig cfg;
  if (GetParam()) map.computePlaneSurfels(cfg.knn, cfg.max_neighbor_dist, cfg.plane_fit);
  const Pose3 truth = poseXYZYaw(0.8, 0.3, 0.05, 5, 1, -1);
  const FeatureCloud scan = extractor.extract(test::scanScene(scene, model, truth));
  Vector6d offset;
  offset << 0.01, -0.008, 0.012, 0.06, -0.05, 0.04;
  const Pose3 initial = truth.retract(offset);
  cfg.convergence_rot = 1e-7;  // converge tightly, so that the optimality condition can be read off
  cfg.convergence_trans = 1e-7;
  cfg.confirm_factor = 1.0;
  const ScanMatcher matcher(cfg);
  const MatchResult free_match = matcher.match(scan, map, initial);
  for (const double weight : {1e-3, 1e2, 1e4, 1e9}) {
    MatchPrior prior;
    prior.information = weight * Matrix6d::Identity();
    const MatchResult r = matcher.match(scan, map, initial, &prior);
    ASSERT_TRUE(r.ok) << weight;
    // Optimality: the robust cost's gradient balances the prior's, g + information * Log(initial^-1 T) = 0.
    const MatchLinearization lin = linearizeScanToMap(scan, map, r.pose, cfg);
    const Vector6d e = initial.localCoordinates(r.pose);
    const Vector6d total = lin.g + prior.information * e;
    EXPECT_LT(total.norm(), 1e-3 * std::max(lin.g.norm(), 1.0)) << weight << ": " << total.transpose();
    if (weight < 1.0) {
      EXPECT_LT((r.pose.t - free_match.pose.t).norm(), 1e-3) << "a weak prior leaves the scan";
    }
    if (weight > 1e8) {
      EXPECT_LT(e.norm(), 1e-4) << "a strong prior holds the prediction";
    }
  }
}

TEST(ScanMatcher, TooFewFeaturesIsNotOk) {
  LidarModel model;
  LocalMap map;
  map.build({}, {Eigen::Vector3f(1, 0, 0)});
  FeatureCloud scan;
  scan.planes.assign(50, Eigen::Vector3f(1, 0, 0));
  const MatchResult r = ScanMatcher(MatcherConfig{}).match(scan, map, poseXYZYaw(1, 2, 3, 4));
  EXPECT_FALSE(r.ok);
  EXPECT_NEAR((r.pose.t - Eigen::Vector3d(1, 2, 3)).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace legslam
