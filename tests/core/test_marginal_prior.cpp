// Marginalization for the fixed-lag window: the prior's Jacobians, the window estimate against the batch
// optimum of the same graph, and the failure it exists for (a gyro bias that the window alone cannot see).
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "factor_test_utils.hpp"
#include "legslam/core/backend/marginal_prior.hpp"
#include "legslam/core/backend/smoother.hpp"

namespace legslam {
namespace {

TEST(MarginalPrior, JacobiansMatchNumeric) {
  std::mt19937 rng(3);
  std::vector<double> pose = test::poseBlock(test::randomPose(rng));
  std::vector<double> vec = test::vecBlock(test::randomVector(rng, 3, 1.0));
  MarginalPriorFactor::Block bp{pose.data(), true, 7, test::poseBlock(test::randomPose(rng, 0.3, 0.5))};
  MarginalPriorFactor::Block bv{vec.data(), false, 3, test::vecBlock(test::randomVector(rng, 3, 1.0))};
  const Eigen::MatrixXd J = Eigen::MatrixXd::Random(7, 9);
  const Eigen::VectorXd r0 = Eigen::VectorXd::Random(7);
  const MarginalPriorFactor f({bp, bv}, J, r0);
  EXPECT_LT(test::maxJacobianError(f, {pose, vec}, {true, false}), 1e-6);
}

TEST(MarginalPrior, ResidualIsR0AtTheLinearizationPoint) {
  std::vector<double> vec{1.0, 2.0};
  const Eigen::Vector2d r0(0.5, -0.25);
  const MarginalPriorFactor f({{vec.data(), false, 2, vec}}, Eigen::Matrix2d::Identity() * 3.0, r0);
  const double* params[] = {vec.data()};
  Eigen::Vector2d r;
  ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
  EXPECT_LT((r - r0).norm(), 1e-15);
}

/// A pose chain: noisy odometry between consecutive keyframes and a loose noisy absolute prior on every
/// keyframe (GNSS-like). Returns the newest pose after each window update (online) and after the batch.
struct ChainResult {
  Pose3 online_last;
  Pose3 batch_last;
};

ChainResult runChain(bool marginalize) {
  SmootherConfig cfg;
  cfg.window_keyframes = 8;
  cfg.window_iterations = 20;
  cfg.final_iterations = 50;
  cfg.marginalize = marginalize;
  Smoother s(cfg);
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const Vector6d odo_sigmas = (Vector6d() << 0.01, 0.01, 0.01, 0.05, 0.05, 0.05).finished();
  const Vector6d abs_sigmas = (Vector6d() << 0.05, 0.05, 0.05, 0.5, 0.5, 0.5).finished();
  Pose3 truth, guess;
  const Pose3 step(so3::expQ(Eigen::Vector3d(0.0, 0.0, 0.05)), Eigen::Vector3d(1.0, 0.0, 0.0));
  auto noisy = [&](const Pose3& T, const Vector6d& sigmas) {
    Vector6d d;
    for (int i = 0; i < 6; ++i) d[i] = sigmas[i] * n(rng);
    return T * Pose3::exp(d);
  };
  ChainResult out;
  for (int k = 0; k < 40; ++k) {
    if (k > 0) truth = truth * step;
    const Pose3 z_odo = noisy(step, odo_sigmas);
    if (k > 0) guess = guess * z_odo;
    s.addKeyframe(k, guess, Eigen::Vector3d::Zero(), ImuBias());
    if (k > 0) s.addLidarOdometry(k - 1, k, z_odo, odo_sigmas);
    s.addPosePrior(k, noisy(truth, abs_sigmas), abs_sigmas);
    s.optimizeWindow();
  }
  out.online_last = s.pose(39);
  s.optimizeAll();
  out.batch_last = s.pose(39);
  return out;
}

double distance(const Pose3& a, const Pose3& b) { return Pose3::log(a.inverse() * b).norm(); }

TEST(MarginalPrior, WindowEstimateMatchesTheBatchOptimum) {
  // The newest keyframe's window estimate equals the batch (filtering = smoothing at the newest state);
  // with the boundary held fixed instead, everything older than the window is forgotten.
  const ChainResult with = runChain(true);
  const ChainResult without = runChain(false);
  const double err_with = distance(with.online_last, with.batch_last);
  const double err_without = distance(without.online_last, without.batch_last);
  EXPECT_LT(err_with, 2e-3) << "marginalized window vs batch";
  EXPECT_GT(err_without, 5.0 * err_with) << "fixed boundary vs batch: " << err_without;
}

/// A robot standing still with a gyro that reads a constant 0.002 rad/s bias about z; scan matching says
/// "no rotation" at each keyframe with 2 mrad noise, ten times looser than the IMU's rotation noise over
/// a keyframe. The bias is observable only over many keyframes: the window must remember them.
struct BiasEstimates {
  double online;  ///< the window's estimate of the newest keyframe's gyro z bias
  double batch;   ///< the whole graph's optimum (the best any estimator can do with these data)
};

BiasEstimates estimateGyroBias(bool marginalize) {
  SmootherConfig cfg;
  cfg.window_keyframes = 10;
  cfg.marginalize = marginalize;
  Smoother s(cfg);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  ImuNoiseParams noise;
  noise.gyro_noise = 2e-4;
  noise.gyro_bias_walk = 1e-5;
  noise.acc_noise = 2e-3;
  noise.acc_bias_walk = 1e-4;
  const Eigen::Vector3d true_gyro_bias(0.0, 0.0, 0.002);
  const Vector6d lidar_sigmas = (Vector6d() << 0.002, 0.002, 0.002, 0.02, 0.02, 0.02).finished();
  s.addKeyframe(0, Pose3(), Eigen::Vector3d::Zero(), ImuBias());
  s.addPosePrior(0, Pose3(), Vector6d::Constant(1e-3));
  s.addVelocityPrior(0, Eigen::Vector3d::Zero(), 0.1);
  s.addBiasPrior(0, ImuBias(), 0.1, 0.01);
  for (int k = 1; k <= 120; ++k) {
    const ImuBias b = s.bias(k - 1);
    auto preint = std::make_shared<ImuPreintegration>(noise, b);
    for (int i = 0; i < 200; ++i) preint->integrate(Eigen::Vector3d(0, 0, 9.81), true_gyro_bias, 0.005);
    s.addKeyframe(k, s.pose(k - 1), Eigen::Vector3d::Zero(), b);
    Vector6d d;
    for (int i = 0; i < 6; ++i) d[i] = lidar_sigmas[i] * n(rng);
    s.addLidarOdometry(k - 1, k, Pose3::exp(d), lidar_sigmas);
    s.addImu(k - 1, k, preint, Pose3());
    s.optimizeWindow();
  }
  BiasEstimates out;
  out.online = s.bias(120).gyro.z();
  s.optimizeAll();
  out.batch = s.bias(120).gyro.z();
  return out;
}

TEST(MarginalPrior, GyroBiasConvergesOnlyWithMarginalization) {
  const BiasEstimates with = estimateGyroBias(true);
  const BiasEstimates without = estimateGyroBias(false);
  const double err_with = std::abs(with.online - with.batch);
  const double err_without = std::abs(without.online - without.batch);
  EXPECT_LT(std::abs(with.batch - 0.002), 3e-4) << "batch estimate vs the true bias";
  EXPECT_LT(err_with, 2e-5) << "marginalized window vs batch";
  EXPECT_GT(err_without, 5.0 * err_with) << "fixed boundary " << err_without << " vs marginalized " << err_with;
}

/// A 300 m walk whose odometry over-reads every metre by 0.2 % and climbs 2 mm, a loop closure at keyframe 280
/// back to the start saying where the robot really is, then 20 more keyframes of window updates. The prior the
/// window rebuilds after the loop's whole-graph solve must keep the corrected trajectory: rebuilt from the
/// span's odometry with only its first pose anchored, it pulled the window back towards dead reckoning (0.41 m
/// from the batch optimum of the same graph). Measured: 17 mm.
TEST(MarginalPrior, PriorRebuiltAfterALoopKeepsTheCorrection) {
  SmootherConfig cfg;
  cfg.window_keyframes = 10;
  Smoother s(cfg);
  const Vector6d odo_sigmas = (Vector6d() << 0.001, 0.001, 0.001, 0.01, 0.01, 0.01).finished();
  const Pose3 measured_step(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.002, 0.0, 0.002));
  s.addKeyframe(0, Pose3(), Eigen::Vector3d::Zero(), ImuBias());
  s.addPosePrior(0, Pose3(), Vector6d::Constant(1e-3));
  for (int k = 1; k < 300; ++k) {
    s.addKeyframe(k, s.pose(k - 1) * measured_step, Eigen::Vector3d::Zero(), ImuBias());
    s.addLidarOdometry(k - 1, k, measured_step, odo_sigmas);
    if (k == 280) {
      const Pose3 truth(Eigen::Quaterniond::Identity(), Eigen::Vector3d(280.0, 0.0, 0.0));
      s.addLoopClosure(0, k, truth, (Vector6d() << 0.01, 0.01, 0.01, 0.05, 0.05, 0.05).finished(), 3.0);
      s.optimizeAll(20);
    } else {
      s.optimizeWindow();
    }
  }
  const Pose3 online = s.pose(299);
  s.optimizeAll();
  const Pose3 batch = s.pose(299);
  std::cout << "online - batch: " << (online.t - batch.t).norm() << " m\n";
  EXPECT_LT((online.t - batch.t).norm(), 0.03) << "online " << online.t.transpose() << " batch " << batch.t.transpose();
  EXPECT_LT(std::abs(batch.t.x() - 280.0 - 19 * 1.002), 0.15) << "the loop moved the end (dead reckoning: 0.6 m off): " << batch.t.transpose();
}


/// Four laps of a 60-keyframe route whose odometry is exact on the first and then over-reads every step by
/// 2 cm (3.6 m by the end), each keyframe of laps two to four tied by a revisit factor to the same place one
/// lap before, in the span the prior is rebuilt from (each revisit rebuilds it). The window must use them
/// online, and the rebuilt prior must stay on the window's first keyframe: folding the revisits in tied every
/// pose they reach into it, and it grew dense (a 60 m lap bag then ran ~20 times slower than real time).
/// Measured: the prior on 1 block, 0.17 s, online end 0.014 m from the truth (dead reckoning 3.6 m); before,
/// 338 s and 0.077 m.
TEST(MarginalPrior, RevisitsOfTheLastLapAreUsedAndThePriorStaysSparse) {
  SmootherConfig cfg;
  cfg.window_keyframes = 10;
  Smoother s(cfg);
  const Vector6d odo_sigmas = (Vector6d() << 0.001, 0.001, 0.001, 0.01, 0.01, 0.01).finished();
  const Vector6d revisit_sigmas = (Vector6d() << 0.01, 0.01, 0.01, 0.02, 0.02, 0.02).finished();
  const int lap = 60;
  const auto truth = [&](int k) {
    return Pose3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(k % lap, 0.0, 0.0));
  };
  s.addKeyframe(0, truth(0), Eigen::Vector3d::Zero(), ImuBias());
  s.addPosePrior(0, truth(0), Vector6d::Constant(1e-3));
  size_t largest_prior = 0;
  for (int k = 1; k < 4 * lap; ++k) {
    Pose3 step = truth(k - 1).inverse() * truth(k);
    if (k > lap) step.t.x() += 0.02;  // the odometry's error after the first lap
    s.addKeyframe(k, s.pose(k - 1) * step, Eigen::Vector3d::Zero(), ImuBias());
    s.addLidarOdometry(k - 1, k, step, odo_sigmas);
    if (k >= lap) s.addRevisit(k - lap, k, Pose3(), revisit_sigmas, 1.0);
    s.optimizeWindow();
    largest_prior = std::max(largest_prior, s.priorBlocks());
  }
  const int last = 4 * lap - 1;
  const Pose3 online = s.pose(last);
  EXPECT_LE(largest_prior, 5u);
  s.optimizeAll();
  const Pose3 batch = s.pose(last);
  std::cout << "prior rebuilds " << s.priorRebuilds() << ", largest prior " << largest_prior
            << " blocks, online - batch " << (online.t - batch.t).norm()
            << " m, online - truth " << (online.t - truth(last).t).norm() << " m\n";
  EXPECT_LT((online.t - batch.t).norm(), 0.15);
  EXPECT_LT((online.t - truth(last).t).norm(), 0.1) << "dead reckoning is 3.6 m off";
}

}  // namespace
}  // namespace legslam
