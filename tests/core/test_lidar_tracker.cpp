// LidarTracker: the LiDAR pose's covariance carried along the prediction (checked by sampling), shrunk by a
// match, the LiDAR factor's weight, the innovation and the weakened prior.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "legslam/core/estimator/lidar_tracker.hpp"

namespace legslam {
namespace {

Matrix6d randomCovariance(std::mt19937& rng, double rot, double trans) {
  std::normal_distribution<double> g;
  Matrix6d L = Matrix6d::Zero();
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c <= r; ++c) L(r, c) = g(rng) * (r < 3 ? rot : trans) * 0.3;
  Vector6d d;
  d << Eigen::Vector3d::Constant(rot), Eigen::Vector3d::Constant(trans);
  L.diagonal() = d;
  return L * L.transpose();
}

Pose3 somePose(double x, double y, double z, const Eigen::Vector3d& rpy) { return {quaternionFromRpy(rpy), {x, y, z}}; }

TEST(LidarTracker, PredictionCarriesTheCovarianceAlongTheIncrement) {
  // Sampled: perturb the last pose on the right, apply the same increment, and read the perturbation at the
  // predicted pose. Its covariance is the carried one (the growth switched off).
  std::mt19937 rng(5);
  LidarTrackingConfig cfg;
  cfg.prior_rot_rate = 1e-9;
  cfg.prior_trans_rate = 1e-9;
  LidarTracker tracker(cfg);
  const Matrix6d P = randomCovariance(rng, 0.01, 0.05);
  tracker.reset(P);
  const Pose3 last = somePose(3, -2, 1, {0.1, -0.05, 1.2});
  const Pose3 D = somePose(0.9, 0.3, -0.05, {0.02, 0.03, 0.4});  // a large step, so that Ad(D^-1) matters
  const Pose3 guess = last * D;
  const MatchPrior prior = tracker.predict(last, guess, 0.1);
  const Eigen::LLT<Matrix6d> chol(P);
  std::normal_distribution<double> g;
  Matrix6d sampled = Matrix6d::Zero();
  const int n = 40000;
  for (int i = 0; i < n; ++i) {
    Vector6d z;
    for (int k = 0; k < 6; ++k) z(k) = g(rng);
    const Vector6d xi = chol.matrixL() * z;
    const Vector6d at_guess = guess.localCoordinates(last.retract(xi) * D);
    sampled += at_guess * at_guess.transpose() / n;
  }
  const Matrix6d predicted = cfg.point_sigma * cfg.point_sigma * prior.information.inverse();
  EXPECT_LT((sampled - predicted).norm(), 0.03 * predicted.norm()) << sampled << "\n\n" << predicted;
}

TEST(LidarTracker, PredictionGrowsOverTimeAndMuchMoreOverAnImuGap) {
  LidarTrackingConfig cfg;
  LidarTracker tracker(cfg);
  tracker.reset(Matrix6d::Zero());
  const Pose3 T = somePose(0, 0, 0, {0, 0, 0});
  tracker.predict(T, T, 0.4);
  tracker.update(nullptr);  // nothing matched: the prediction carries on
  EXPECT_NEAR(tracker.sigmaRot(), cfg.prior_rot_rate * std::sqrt(0.4), 1e-12);
  EXPECT_NEAR(tracker.sigmaTrans(), cfg.prior_trans_rate * std::sqrt(0.4), 1e-12);
  tracker.reset(Matrix6d::Zero());
  tracker.predict(T, T, 0.1, /*imu_gap=*/0.1);
  tracker.update(nullptr);
  EXPECT_NEAR(tracker.sigmaTrans(),
              std::sqrt(cfg.prior_trans_rate * cfg.prior_trans_rate * 0.1 + std::pow(cfg.gap_trans_rate * 0.1, 2)),
              1e-12);
  EXPECT_FALSE(tracker.wellLocalized());
}

TEST(LidarTracker, AMatchShrinksTheCovarianceByItsInformation) {
  std::mt19937 rng(7);
  LidarTrackingConfig cfg;
  LidarTracker tracker(cfg);
  tracker.reset(randomCovariance(rng, 0.002, 0.02));
  const Pose3 last = somePose(1, 2, 0, {0, 0, 0.3});
  const Pose3 guess = last * somePose(0.1, 0, 0, {0, 0, 0.01});
  const MatchPrior prior = tracker.predict(last, guess, 0.1);
  MatchResult m;
  m.information = randomCovariance(rng, 30.0, 10.0);  // J^T W J of a scan, unit sigma
  tracker.update(&m);
  const double s2 = cfg.point_sigma * cfg.point_sigma;
  const Matrix6d expected = ((m.information + prior.information) / s2).inverse();
  EXPECT_LT((tracker.covariance() - expected).norm(), 1e-9 * expected.norm());
  EXPECT_TRUE(tracker.wellLocalized());
}

TEST(LidarTracker, InnovationIsTheCorrectionsMahalanobisDistance) {
  LidarTrackingConfig cfg;
  cfg.prior_rot_rate = 0.01;
  cfg.prior_trans_rate = 0.1;
  LidarTracker tracker(cfg);
  tracker.reset(Matrix6d::Zero());
  const Pose3 guess = somePose(5, 0, 0, {0, 0, 1.0});
  tracker.predict(guess, guess, 1.0);  // sigmas 0.01 rad and 0.1 m per axis
  Vector6d e;
  e << 0.01, 0, 0, 0.2, 0, 0;  // one sigma in roll, two along x
  EXPECT_NEAR(tracker.innovation(guess, guess.retract(e)), 1.0 + 4.0, 1e-6);
  // Distrusting the prediction scales it so that the innovation seen becomes a typical one (6 dof).
  const double big = 600.0;
  const MatchPrior weaker = tracker.distrustPrediction(big);
  EXPECT_NEAR(tracker.innovation(guess, guess.retract(e)), 5.0 * 6.0 / big, 1e-6);
  EXPECT_NEAR(weaker.information(3, 3), cfg.point_sigma * cfg.point_sigma / (0.01 * big / 6.0), 1e-9);
}

TEST(LidarTracker, FactorWeightIsTheFloorPlusTheMatchCovarianceInTheBaseFrame) {
  std::mt19937 rng(11);
  LidarTrackingConfig cfg;
  const LidarTracker tracker(cfg);
  MatchResult m;
  m.information = randomCovariance(rng, 50.0, 20.0);
  const Pose3 T_lidar_base = somePose(-0.1, 0, -0.25, {0, 0.05, 0});
  Vector6d floor;
  floor << 0.002, 0.002, 0.002, 0.02, 0.02, 0.02;
  const Matrix6d U = tracker.factorSqrtInformation(m, T_lidar_base, floor);
  const Matrix6d A = adjoint(T_lidar_base);
  const Matrix6d H_base = A.transpose() * m.information * A / (cfg.point_sigma * cfg.point_sigma);
  const Matrix6d cov = H_base.inverse() + Matrix6d(floor.cwiseProduct(floor).asDiagonal());
  EXPECT_LT((U.transpose() * U - cov.inverse()).norm(), 1e-6 * cov.inverse().norm());
  // A direction the scan did not observe at all (a corridor's axis) gets (almost) no weight.
  MatchResult blind = m;
  Vector6d along = Vector6d::Zero();
  along(3) = 1.0;  // LiDAR x
  const Matrix6d project = Matrix6d::Identity() - along * along.transpose();
  blind.information = project * m.information * project;
  const Matrix6d Ub = tracker.factorSqrtInformation(blind, Pose3::identity(), floor);
  EXPECT_LT((Ub * along).norm(), 1e-2) << "an unobserved direction must get (almost) no weight";
}

}  // namespace
}  // namespace legslam
