// Metrics on synthetic trajectories whose answers are known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "legslam/core/error.hpp"
#include "legslam/eval/alignment.hpp"
#include "legslam/eval/metrics.hpp"

namespace legslam::eval {
namespace {

Eigen::Quaterniond rpy(double roll, double pitch, double yaw) { return quaternionFromRpy({roll, pitch, yaw}); }

// A 1.3-lap loop of radius 20 m with hills, heading along the path, pitch following the slope and a small
// roll sway; 10 Hz for 130 s (about 165 m of path).
Trajectory hillyLoop() {
  Trajectory traj;
  const double omega = 2.0 * M_PI / 100.0;
  for (int k = 0; k <= 1300; ++k) {
    const double t = 1000.0 + 0.1 * k;
    const double a = omega * (t - 1000.0);
    const Eigen::Vector3d p(20.0 * std::cos(a), 20.0 * std::sin(a), 1.5 * std::sin(3.0 * a));
    const double slope = 1.5 * 3.0 * std::cos(3.0 * a) / 20.0;
    traj.push_back({t, Pose3(rpy(0.05 * std::sin(7.0 * a), -std::atan(slope), a + M_PI / 2), p)});
  }
  return traj;
}

Trajectory transformed(const Pose3& T, const Trajectory& traj) {
  Trajectory out;
  for (const auto& p : traj) out.push_back({p.t, T * p.pose});
  return out;
}

TEST(Metrics, YawAndTranslationOffsetIsRemovedExactly) {
  const Trajectory gt = hillyLoop();
  const Trajectory est = transformed(Pose3(rpy(0, 0, 1.1), Eigen::Vector3d(40, -5, 2)), gt);
  const Metrics m = evaluate(est, gt);
  EXPECT_TRUE(m.has_ground_truth);
  EXPECT_EQ(m.matched, gt.size());
  EXPECT_LT(m.dz, 1e-9);
  EXPECT_LT(m.dxy, 1e-9);
  EXPECT_LT(m.max_abs_dz, 1e-9);
  EXPECT_LT(m.ate_rmse, 1e-9);
  EXPECT_LT(m.ate_max, 1e-9);
  EXPECT_LT(m.rpe_per_100m, 1e-9);
  EXPECT_NEAR(m.duration_s, 130.0, 1e-9);
}

TEST(Metrics, RollPitchTiltSurvivesStartAlignment) {
  // The estimate's world is tilted by `tilt` about x (and shifted, and yawed): the start alignment must not
  // undo the tilt, so z errors grow with the distance from the start in y.
  const Trajectory gt = hillyLoop();
  const double tilt = 0.01;
  const Pose3 A(rpy(tilt, 0, 0.4), Eigen::Vector3d(3, 4, 5));
  const Trajectory est = transformed(A, gt);

  // Expected by hand: the start alignment is a yaw Rz, A's rotation is Rz(0.4) Rx(tilt), and no yaw
  // changes z, so z of the start-aligned estimate minus z of the truth is
  // e_z^T Rx(tilt) (p_i - p_0) - (z_i - z_0) = sin(tilt) (y_i - y_0) + (cos(tilt) - 1)(z_i - z_0).
  double expected_max = 0.0, expected_end = 0.0;
  for (const auto& g : gt) {
    const Eigen::Vector3d d = g.pose.t - gt.front().pose.t;
    const double dz = std::sin(tilt) * d.y() + (std::cos(tilt) - 1.0) * d.z();
    expected_max = std::max(expected_max, std::abs(dz));
    expected_end = std::abs(dz);
  }
  const Metrics m = evaluate(est, gt);
  EXPECT_GT(expected_max, 0.15);  // the tilt is visible: 0.01 rad over 20 m of y
  EXPECT_NEAR(m.max_abs_dz, expected_max, 1e-9);
  EXPECT_NEAR(m.dz, expected_end, 1e-9);
  // A rigid tilt is a rigid transform: ATE with Umeyama sees none of it.
  EXPECT_LT(m.ate_rmse, 1e-9);

  // The start-aligned estimate still carries the full tilt of its z axis.
  const Pose3 S = startAlignment(est.front().pose, gt.front().pose);
  EXPECT_NEAR(std::acos((S * A).R()(2, 2)), tilt, 1e-12);
}

TEST(Metrics, StraightLineWithElevationRampByHand) {
  // 200 m along x at 1 m/s, the estimate climbs k metres per metre travelled.
  const double k = 0.001;
  Trajectory gt, est;
  for (int i = 0; i <= 200; ++i) {
    const double x = i;
    gt.push_back({static_cast<double>(i), Pose3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, 0, 0))});
    est.push_back(
        {static_cast<double>(i), Pose3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, 0, k * x))});
  }
  const Metrics m = evaluate(est, gt);
  EXPECT_NEAR(m.dz, 0.2, 1e-12);
  EXPECT_NEAR(m.dxy, 0.0, 1e-12);
  EXPECT_NEAR(m.max_abs_dz, 0.2, 1e-12);
  EXPECT_NEAR(m.path_length_m, 200.0, 1e-12);
  // Every 100 m segment (starts 0..100) drifts k * 100 m up: 0.1 m per 100 m.
  EXPECT_EQ(m.rpe_segments, 101u);
  EXPECT_NEAR(m.rpe_segment_length_m, 100.0, 1e-12);
  EXPECT_NEAR(m.rpe_per_100m, 0.1, 1e-12);
  // Umeyama turns the tilted line onto the true one; what is left is its extra length sqrt(1 + k^2):
  // point i sits |x_i - 100| (sqrt(1 + k^2) - 1) from its partner.
  const double stretch = std::sqrt(1.0 + k * k) - 1.0;
  double sq = 0.0;
  for (int i = 0; i <= 200; ++i) sq += std::pow((i - 100.0) * stretch, 2);
  EXPECT_NEAR(m.ate_rmse, std::sqrt(sq / 201.0), 1e-10);
  EXPECT_NEAR(m.ate_max, 100.0 * stretch, 1e-10);
}

TEST(Metrics, ShortRunUsesTheFullLengthSegmentScaledTo100m) {
  const double k = 0.002;
  Trajectory gt, est;
  for (int i = 0; i <= 50; ++i) {
    gt.push_back({0.5 * i, Pose3(rpy(0, 0, 0.3), Eigen::Vector3d(i, 0, 0))});
    est.push_back({0.5 * i, Pose3(rpy(0, 0, 0.3), Eigen::Vector3d(i, 0, k * i))});
  }
  const Metrics m = evaluate(est, gt);
  EXPECT_EQ(m.rpe_segments, 1u);
  EXPECT_NEAR(m.rpe_segment_length_m, 50.0, 1e-12);
  EXPECT_NEAR(m.rpe_per_100m, 100.0 * k * 50.0 / 50.0, 1e-12);
}

TEST(Metrics, AteOfATwistedSquareIsItsOffsetAfterAnyRigidMotion) {
  // Corners (+-1, +-1, 0) with z offsets +h, -h, +h, -h: the offsets have zero mean and no correlation with
  // the corners, so the best rigid fit is the identity and every error is h, whatever rigid motion the
  // estimate also went through.
  const double h = 0.25;
  const Eigen::Vector3d corners[4] = {{1, 1, 0}, {1, -1, 0}, {-1, -1, 0}, {-1, 1, 0}};
  const Pose3 motion(rpy(0.4, -0.7, 2.0), Eigen::Vector3d(10, 20, -30));
  Trajectory gt, est;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d offset(0, 0, (i % 2 == 0) ? h : -h);
    gt.push_back({double(i), Pose3(Eigen::Quaterniond::Identity(), corners[i])});
    est.push_back({double(i), motion * Pose3(Eigen::Quaterniond::Identity(), corners[i] + offset)});
  }
  const Metrics m = evaluate(est, gt);
  EXPECT_NEAR(m.ate_rmse, h, 1e-12);
  EXPECT_NEAR(m.ate_mean, h, 1e-12);
  EXPECT_NEAR(m.ate_median, h, 1e-12);
  EXPECT_NEAR(m.ate_max, h, 1e-12);
}

TEST(Metrics, SeededNoiseGivesTheExpectedAte) {
  // Isotropic noise sigma per axis: the RMSE of the 3D error tends to sigma * sqrt(3) (minus the few degrees
  // of freedom the alignment absorbs).
  const Trajectory gt = hillyLoop();
  const double sigma = 0.05;
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, sigma);
  const Pose3 T(rpy(0, 0, -0.8), Eigen::Vector3d(1, 2, 3));
  Trajectory est;
  double sq_true = 0.0;
  for (const auto& g : gt) {
    const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
    sq_true += n.squaredNorm();
    est.push_back({g.t, T * Pose3(g.pose.q, g.pose.t + n)});
  }
  const Metrics m = evaluate(est, gt);
  EXPECT_NEAR(m.ate_rmse, sigma * std::sqrt(3.0), 0.1 * sigma * std::sqrt(3.0));
  EXPECT_LE(m.ate_rmse, std::sqrt(sq_true / gt.size()));  // the fit is at least as good as the truth
  EXPECT_LE(m.ate_mean, m.ate_rmse);
  EXPECT_LE(m.ate_rmse, m.ate_max);
}

// Constant velocity along x and constant yaw rate: linear/slerp interpolation is exact for it.
Pose3 uniformMotion(double t) {
  return Pose3(rpy(0, 0, 0.2 * t), Eigen::Vector3d(1.5 * t, -0.5 * t, 0.1 * t));
}

TEST(Association, InterpolatesAtMismatchedStampsAndSkipsOutsideAndGaps) {
  Trajectory gt;
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.1 * k;
    if (t > 3.05 && t < 3.55) continue;  // a 0.6 s gap between 3.0 and 3.6
    gt.push_back({t, uniformMotion(t)});
  }
  Trajectory est;
  for (int k = -5; k < 110; ++k) {
    const double t = 0.1 * k + 0.037;  // between ground-truth stamps
    est.push_back({t, uniformMotion(t)});
  }
  // Plus one estimate exactly at gt's 3.0, the edge of the gap: equal stamps need no interpolation.
  ASSERT_EQ(gt[30].t, 3.0);
  est.insert(est.begin() + 35, {3.0, uniformMotion(3.0)});
  // Estimate stamps in [0.037, 9.937] are inside gt's [0, 10] span (k = 0..99, 100 stamps); the ones in
  // (3.0, 3.6), k = 30..35 (3.037..3.537), fall into the gap.
  const Association a = associate(est, gt);
  EXPECT_EQ(a.skipped_outside, 15u);
  EXPECT_EQ(a.skipped_gap, 6u);
  EXPECT_EQ(a.estimate.size(), 100u - 6u + 1u);
  for (size_t i = 0; i < a.estimate.size(); ++i) {
    const Pose3 expected = uniformMotion(a.estimate[i].t);
    EXPECT_LT((a.ground_truth[i].pose.t - expected.t).norm(), 1e-12);
    EXPECT_LT(a.ground_truth[i].pose.q.angularDistance(expected.q), 1e-12);
    // Distance along the ground truth from its first pose (a straight line at speed |v|).
    EXPECT_NEAR(a.gt_distance[i], a.estimate[i].t * Eigen::Vector3d(1.5, -0.5, 0.1).norm(), 1e-12);
  }
  const Metrics m = evaluate(est, gt);
  EXPECT_EQ(m.matched, a.estimate.size());
  EXPECT_LT(m.ate_rmse, 1e-12);
  EXPECT_LT(m.max_abs_dz, 1e-12);

  EvalOptions wide;
  wide.max_time_gap = 1.0;  // the gap is now interpolated across
  EXPECT_EQ(associate(est, gt, wide).skipped_gap, 0u);
}

TEST(Association, TooFewMatchesNamesBothTrajectories) {
  Trajectory gt, est;
  for (int k = 0; k < 10; ++k) gt.push_back({double(k), uniformMotion(k)});
  for (int k = 0; k < 10; ++k) est.push_back({20.0 + k, uniformMotion(k)});
  est.front().t = 9.0;  // one match only
  EvalOptions options;
  options.estimate_name = "run/trajectory.tum";
  options.ground_truth_name = "data/gt.tum";
  try {
    evaluate(est, gt, options);
    FAIL() << "expected legslam::Error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("run/trajectory.tum"), std::string::npos) << what;
    EXPECT_NE(what.find("data/gt.tum"), std::string::npos) << what;
    EXPECT_NE(what.find("only 1 of 10"), std::string::npos) << what;
  }
}

TEST(Association, NonIncreasingStampsAreAnError) {
  Trajectory gt;
  for (int k = 0; k < 10; ++k) gt.push_back({double(k), uniformMotion(k)});
  Trajectory est = gt;
  est[5].t = est[4].t;
  EXPECT_THROW(evaluate(est, gt), Error);
  EXPECT_THROW(evaluate(gt, est), Error);
}

TEST(Metrics, WithoutGroundTruthUsesTheOwnStartToEndDisplacement) {
  // A 10 m square that ends 0.3 m above and (0.4, -0.3) m beside its start.
  Trajectory est;
  const Eigen::Vector3d corners[5] = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}, {0.4, -0.3, 0.3}};
  for (int i = 0; i < 5; ++i) est.push_back({2.0 * i, Pose3(rpy(0, 0, 0.5 * i), corners[i])});
  const Metrics m = evaluate(est, {});
  EXPECT_FALSE(m.has_ground_truth);
  EXPECT_NEAR(m.dz, 0.3, 1e-12);
  EXPECT_NEAR(m.dxy, 0.5, 1e-12);
  EXPECT_NEAR(m.path_length_m, 30.0 + std::sqrt(0.4 * 0.4 + 10.3 * 10.3 + 0.09), 1e-12);
  EXPECT_NEAR(m.duration_s, 8.0, 1e-12);
  EXPECT_TRUE(std::isnan(m.ate_rmse));
  EXPECT_TRUE(std::isnan(m.max_abs_dz));
  EXPECT_TRUE(std::isnan(m.rpe_per_100m));
  EXPECT_THROW(evaluateWithoutGroundTruth({est.front()}), Error);
}

}  // namespace
}  // namespace legslam::eval
