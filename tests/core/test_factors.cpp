// Factors of the estimator: residual values against independent formulas and every analytic Jacobian
// against central differences along the manifold, at random states with rotations of tens of degrees.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <limits>
#include <memory>
#include <random>

#include "core/factor_test_utils.hpp"
#include "legslam/core/factors/between_factor.hpp"
#include "legslam/core/factors/bias_prior_factor.hpp"
#include "legslam/core/factors/bias_random_walk_factor.hpp"
#include "legslam/core/factors/climbing_between_factor.hpp"
#include "legslam/core/factors/elevation_prior_factor.hpp"
#include "legslam/core/factors/gnss_position_factor.hpp"
#include "legslam/core/factors/imu_factor.hpp"
#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/pose_prior_factor.hpp"
#include "legslam/core/factors/se3_jacobians.hpp"
#include "legslam/core/factors/velocity_prior_factor.hpp"
#include "legslam/core/factors/world_frame_coupling_factor.hpp"

namespace legslam {
namespace {

using test::maxJacobianError;
using test::poseBlock;
using test::randomPose;
using test::randomVector;
using test::vecBlock;

Matrix6d randomSqrtInformation(std::mt19937& rng) {
  // Upper triangular with a dominant diagonal, like a Cholesky factor of an information matrix.
  Matrix6d S = Matrix6d::Zero();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int r = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c) S(r, c) = (r == c) ? 2.0 + std::abs(u(rng)) * 10.0 : u(rng);
  return S;
}

TEST(Se3Jacobians, RightJacobianInverseMatchesNumericLog) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    Vector6d xi = randomVector(rng, 6, 1.5);
    if (trial == 0) xi.head<3>() *= 1e-6;  // near-zero rotation uses the series branch
    const Matrix6d J = se3RightJacobianInverse(xi);
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Vector6d d = Vector6d::Zero();
      d[k] = h;
      const Vector6d numeric = (Pose3::log(Pose3::exp(xi) * Pose3::exp(d)) -
                                Pose3::log(Pose3::exp(xi) * Pose3::exp(-d))) / (2 * h);
      EXPECT_LT((J.col(k) - numeric).norm(), 1e-7) << "trial " << trial << " column " << k;
    }
    EXPECT_LT((se3RightJacobian(xi) * J - Matrix6d::Identity()).norm(), 1e-10);
  }
}

TEST(Se3Jacobians, AdjointMovesPerturbations) {
  std::mt19937 rng(2);
  const Pose3 T = randomPose(rng);
  const Vector6d xi = randomVector(rng, 6, 0.5);
  const Pose3 lhs = T * Pose3::exp(xi) * T.inverse();
  const Pose3 rhs = Pose3::exp(adjoint(T) * xi);
  EXPECT_LT(Pose3::log(lhs.inverse() * rhs).norm(), 1e-12);
}

TEST(PoseManifold, PlusMinusRoundTrip) {
  std::mt19937 rng(3);
  PoseManifold m;
  for (int trial = 0; trial < 10; ++trial) {
    const auto x = poseBlock(randomPose(rng));
    const Vector6d d = randomVector(rng, 6, 0.8);
    double y[7], back[6];
    m.Plus(x.data(), d.data(), y);
    m.Minus(y, x.data(), back);
    EXPECT_LT((Eigen::Map<Vector6d>(back) - d).norm(), 1e-12);
    // Plus is the right perturbation with the full SE(3) exponential.
    const Pose3 expected = poseFromParams(x.data()) * Pose3::exp(d);
    EXPECT_LT(Pose3::log(expected.inverse() * poseFromParams(y)).norm(), 1e-12);
  }
}

TEST(BetweenFactor, ResidualAndJacobians) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose3 Ti = randomPose(rng), Tj = randomPose(rng), Z = randomPose(rng);
    const Matrix6d S = randomSqrtInformation(rng);
    BetweenFactor f(Z, S);
    auto bi = poseBlock(Ti), bj = poseBlock(Tj);
    const double* p[2] = {bi.data(), bj.data()};
    Vector6d r;
    ASSERT_TRUE(f.Evaluate(p, r.data(), nullptr));
    EXPECT_LT((r - S * Pose3::log(Z.inverse() * Ti.inverse() * Tj)).norm(), 1e-12);
    maxJacobianError(f, {bi, bj}, {true, true});
  }
  // Zero at the measurement.
  const Pose3 Ti = randomPose(rng), Z = randomPose(rng);
  BetweenFactor f(Z, Matrix6d::Identity());
  auto bi = poseBlock(Ti), bj = poseBlock(Ti * Z);
  const double* p[2] = {bi.data(), bj.data()};
  Vector6d r;
  f.Evaluate(p, r.data(), nullptr);
  EXPECT_LT(r.norm(), 1e-12);
  maxJacobianError(f, {bi, bj}, {true, true});  // at the zero residual
}

TEST(ClimbingBetweenFactor, ResidualAndJacobians) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose3 Ti = randomPose(rng), Tj = randomPose(rng), Z = randomPose(rng);
    const Matrix6d S = randomSqrtInformation(rng);
    const double c = 0.05 * (trial - 5);
    ClimbingBetweenFactor f(Z, S);
    auto bi = poseBlock(Ti), bj = poseBlock(Tj);
    std::vector<double> bc{c};
    const double* p[3] = {bi.data(), bj.data(), bc.data()};
    Vector6d r;
    ASSERT_TRUE(f.Evaluate(p, r.data(), nullptr));
    // The measurement less the climb c over its horizontal length.
    const Pose3 Zc(Z.q, Z.t - Eigen::Vector3d(0, 0, c * Z.t.head<2>().norm()));
    EXPECT_LT((r - S * Pose3::log(Zc.inverse() * Ti.inverse() * Tj)).norm(), 1e-12);
    maxJacobianError(f, {bi, bj, bc}, {true, true, false});
  }
  // A flat step measured as a 2 % climb is explained exactly by c = 0.02.
  const Pose3 Ti = randomPose(rng);
  const Pose3 step(Eigen::Quaterniond::Identity(), Eigen::Vector3d(3.0, 4.0, 0.0));
  ClimbingBetweenFactor f(Pose3(step.q, step.t + Eigen::Vector3d(0, 0, 0.1)), Matrix6d::Identity());
  auto bi = poseBlock(Ti), bj = poseBlock(Ti * step);
  std::vector<double> bc{0.02};
  const double* p[3] = {bi.data(), bj.data(), bc.data()};
  Vector6d r;
  f.Evaluate(p, r.data(), nullptr);
  EXPECT_LT(r.norm(), 1e-12);
}

TEST(PosePriorFactor, ResidualAndJacobians) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose3 T = randomPose(rng), P = randomPose(rng);
    const Matrix6d S = randomSqrtInformation(rng);
    PosePriorFactor f(P, S);
    auto b = poseBlock(T);
    const double* p[1] = {b.data()};
    Vector6d r;
    f.Evaluate(p, r.data(), nullptr);
    EXPECT_LT((r - S * Pose3::log(P.inverse() * T)).norm(), 1e-12);
    maxJacobianError(f, {b}, {true});
  }
}

TEST(GnssPositionFactor, ResidualAndJacobians) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose3 T = randomPose(rng);
    const auto T_world_enu = std::make_shared<Pose3>(
        Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * trial, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(1, -2, 0.5));
    const Eigen::Vector3d p_enu = test::randomVector(rng, 3, 5.0), lever(0.1, -0.2, 0.4);
    const Eigen::Matrix3d cov = Eigen::Vector3d(0.09, 0.16, 0.36).asDiagonal();
    for (bool elevation : {true, false}) {
      GnssPositionFactor f(p_enu, cov, T_world_enu, lever, elevation);
      auto b = poseBlock(T);
      const double* p[1] = {b.data()};
      Eigen::Vector3d r;
      f.Evaluate(p, r.data(), nullptr);
      // The whitened world-frame error; ENU and world differ by a yaw, which leaves z alone.
      const Eigen::Vector3d e = (*T_world_enu) * p_enu - T * lever;
      const Eigen::Vector3d e_enu = T_world_enu->R().transpose() * e;
      EXPECT_NEAR(r.head<2>().squaredNorm(), e_enu.x() * e_enu.x() / 0.09 + e_enu.y() * e_enu.y() / 0.16, 1e-9);
      EXPECT_NEAR(r.z(), elevation ? e.z() / 0.6 : 0.0, 1e-9);
      maxJacobianError(f, {b}, {true});
    }
  }
}

TEST(ElevationPriorFactor, ResidualAndJacobians) {
  std::mt19937 rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose3 T = randomPose(rng);
    ElevationPriorFactor f(0.7, 0.05);
    auto b = poseBlock(T);
    const double* p[1] = {b.data()};
    double r;
    f.Evaluate(p, &r, nullptr);
    EXPECT_NEAR(r, (T.t.z() - 0.7) / 0.05, 1e-12);
    maxJacobianError(f, {b}, {true});
  }
}

TEST(ElevationPriorFactor, TiltCorrectionFollowsTheSharedEstimate) {
  // Walked 100 m forward with a 0.2 deg pitch bias: the chain climbed 0.35 m, the prior takes it out, and a
  // later estimate changes a prior already made.
  const auto tilt = std::make_shared<Eigen::Vector2d>(0.0, 0.2 * M_PI / 180.0);
  ElevationPriorFactor f(0.7 - 0.349, 0.05, Eigen::Vector2d(100.0, 0.0), tilt);
  Pose3 T = Pose3::identity();
  T.t.z() = 0.7;
  auto b = poseBlock(T);
  const double* p[1] = {b.data()};
  double r;
  f.Evaluate(p, &r, nullptr);
  EXPECT_NEAR(r, (0.7 - (0.7 - 0.349 + 100.0 * 0.2 * M_PI / 180.0)) / 0.05, 1e-9);
  EXPECT_LT(std::abs(r), 0.01);
  tilt->setZero();
  f.Evaluate(p, &r, nullptr);
  EXPECT_NEAR(r, 0.349 / 0.05, 1e-9);
  maxJacobianError(f, {b}, {true});
}

TEST(WorldFrameCouplingFactor, ResidualAndJacobians) {
  std::mt19937 rng(7);
  Vector6d sigmas;
  sigmas << 0.5, 0.4, 0.3, 1.0, 2.0, 0.01;
  for (int trial = 0; trial < 10; ++trial) {
    const Pose3 X = randomPose(rng), Y = randomPose(rng);
    WorldFrameCouplingFactor f(sigmas);
    auto bx = poseBlock(X), by = poseBlock(Y);
    const double* p[2] = {bx.data(), by.data()};
    Vector6d r;
    f.Evaluate(p, r.data(), nullptr);
    // The last residual is the world z difference over its sigma, whatever the rotations.
    EXPECT_NEAR(r[5], (Y.t.z() - X.t.z()) / 0.01, 1e-9);
    EXPECT_LT((r.head<3>() - so3::log(X.q.conjugate() * Y.q).cwiseQuotient(sigmas.head<3>())).norm(), 1e-12);
    maxJacobianError(f, {bx, by}, {true, true});
  }
}

TEST(WorldFrameCouplingFactor, AnInfiniteSigmaLeavesItsAxisUncoupled) {
  // The default coupling: world z alone. The other rows are zero, so do their Jacobians (checked numerically).
  std::mt19937 rng(17);
  const double inf = std::numeric_limits<double>::infinity();
  const Vector6d sigmas = (Vector6d() << inf, inf, inf, inf, inf, 0.02).finished();
  WorldFrameCouplingFactor f(sigmas);
  for (int trial = 0; trial < 5; ++trial) {
    const Pose3 X = randomPose(rng), Y = randomPose(rng);
    auto bx = poseBlock(X), by = poseBlock(Y);
    const double* p[2] = {bx.data(), by.data()};
    Vector6d r;
    Eigen::Matrix<double, 6, 7, Eigen::RowMajor> Jx, Jy;
    double* J[2] = {Jx.data(), Jy.data()};
    f.Evaluate(p, r.data(), J);
    EXPECT_EQ(r.head<5>().norm(), 0.0);
    EXPECT_NEAR(r[5], (Y.t.z() - X.t.z()) / 0.02, 1e-9);
    EXPECT_EQ(Jx.topRows<5>().norm() + Jy.topRows<5>().norm(), 0.0);
    maxJacobianError(f, {bx, by}, {true, true});
  }
}

TEST(VelocityAndBiasFactors, ResidualAndJacobians) {
  std::mt19937 rng(8);
  const Eigen::Vector3d v0(0.3, -1.0, 0.2);
  const Eigen::Vector3d v = randomVector(rng, 3, 2.0);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity() * 4.0;
  S(0, 1) = 0.5;
  VelocityPriorFactor fv(v0, S);
  const double* pv[1] = {v.data()};
  Eigen::Vector3d rv;
  fv.Evaluate(pv, rv.data(), nullptr);
  EXPECT_LT((rv - S * (v - v0)).norm(), 1e-12);
  maxJacobianError(fv, {vecBlock(v)}, {false});
  VelocityPriorFactor fv_iso(v0, 0.5);
  fv_iso.Evaluate(pv, rv.data(), nullptr);
  EXPECT_LT((rv - (v - v0) / 0.5).norm(), 1e-12);

  ImuBias prior;
  prior.acc = {0.1, -0.05, 0.02};
  prior.gyro = {0.001, 0.002, -0.003};
  const Eigen::VectorXd b = randomVector(rng, 6, 0.1);
  BiasPriorFactor fb(prior, 0.1, 0.01);
  const double* pb[1] = {b.data()};
  Eigen::Matrix<double, 6, 1> rb;
  fb.Evaluate(pb, rb.data(), nullptr);
  EXPECT_NEAR(rb[0], (b[0] - 0.1) / 0.1, 1e-12);
  EXPECT_NEAR(rb[5], (b[5] + 0.003) / 0.01, 1e-12);
  maxJacobianError(fb, {vecBlock(b)}, {false});

  ImuNoiseParams params;
  const double dt = 0.25;
  BiasRandomWalkFactor fw(params, dt);
  const Eigen::VectorXd bj = randomVector(rng, 6, 0.1);
  const double* pw[2] = {b.data(), bj.data()};
  Eigen::Matrix<double, 6, 1> rw;
  fw.Evaluate(pw, rw.data(), nullptr);
  EXPECT_NEAR(rw[1], (bj[1] - b[1]) / (params.acc_bias_walk * std::sqrt(dt)), 1e-9);
  EXPECT_NEAR(rw[4], (bj[4] - b[4]) / (params.gyro_bias_walk * std::sqrt(dt)), 1e-9);
  maxJacobianError(fw, {vecBlock(b), vecBlock(bj)}, {false, false});
}

// A preintegration over 0.5 s of varied, non-trivial measurements with a non-zero bias_hat.
std::shared_ptr<ImuPreintegration> makePreintegration(std::mt19937& rng, const ImuBias& bias_hat) {
  ImuNoiseParams params;
  auto pim = std::make_shared<ImuPreintegration>(params, bias_hat);
  const Eigen::Vector3d acc0 = randomVector(rng, 3, 2.0) + Eigen::Vector3d(0, 0, 9.81);
  const Eigen::Vector3d gyro0 = randomVector(rng, 3, 0.8);
  for (int k = 0; k < 100; ++k) {
    const double s = 0.05 * k;
    pim->integrate(acc0 + Eigen::Vector3d(std::sin(s), std::cos(2 * s), 0.5 * s),
                   gyro0 + Eigen::Vector3d(0.2 * std::cos(s), 0.1 * s, -0.3 * std::sin(s)), 0.005);
  }
  return pim;
}

TEST(ImuFactor, JacobiansAtRandomStates) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 8; ++trial) {
    ImuBias bias_hat;
    bias_hat.acc = randomVector(rng, 3, 0.2);
    bias_hat.gyro = randomVector(rng, 3, 0.02);
    const auto pim = makePreintegration(rng, bias_hat);
    const Pose3 T_base_imu = trial == 0 ? Pose3() : randomPose(rng, 1.0, 0.3);
    ImuFactor f(pim, T_base_imu);
    const Pose3 Ti = randomPose(rng), Tj = randomPose(rng);
    const Eigen::VectorXd vi = randomVector(rng, 3, 2.0), vj = randomVector(rng, 3, 2.0);
    const Eigen::VectorXd b = randomVector(rng, 6, 0.1);  // differs from bias_hat: correction active
    const double worst = maxJacobianError(f, {poseBlock(Ti), vecBlock(vi), poseBlock(Tj), vecBlock(vj), vecBlock(b)},
                                          {true, false, true, false, false});
    EXPECT_LT(worst, 1e-6);
  }
}

TEST(ImuFactor, ZeroResidualAtPredictionAndWhitening) {
  std::mt19937 rng(10);
  ImuBias bias_hat;
  bias_hat.acc = {0.05, -0.02, 0.1};
  bias_hat.gyro = {0.01, 0.0, -0.02};
  const auto pim = makePreintegration(rng, bias_hat);
  const Pose3 T_base_imu = randomPose(rng, 0.8, 0.3);
  ImuBias bias = bias_hat;
  bias.acc += Eigen::Vector3d(0.01, 0.02, -0.01);
  bias.gyro += Eigen::Vector3d(0.001, -0.002, 0.003);
  NavState si;
  si.pose = randomPose(rng);
  si.velocity = {1.0, -0.5, 0.2};
  const NavState sj = pim->predict(si, bias);
  // Base poses whose IMU poses are si, sj.
  const Pose3 Tbi_inv = T_base_imu.inverse();
  auto pi = poseBlock(si.pose * Tbi_inv), pj = poseBlock(sj.pose * Tbi_inv);
  std::vector<double> bb(6);
  biasToParams(bias, bb.data());
  ImuFactor f(pim, T_base_imu);
  const double* p[5] = {pi.data(), si.velocity.data(), pj.data(), sj.velocity.data(), bb.data()};
  Eigen::Matrix<double, 9, 1> r;
  f.Evaluate(p, r.data(), nullptr);
  EXPECT_LT(r.norm(), 1e-7);
  // Jacobians at the zero residual (the small-angle branches of the SO(3) Jacobians).
  maxJacobianError(f, {pi, vecBlock(si.velocity), pj, vecBlock(sj.velocity), bb}, {true, false, true, false, false});
  // The whitening satisfies S^T S = covariance^-1.
  const Eigen::Matrix<double, 9, 9> SS = f.sqrtInformation().transpose() * f.sqrtInformation();
  EXPECT_LT((SS * pim->covariance() - Eigen::Matrix<double, 9, 9>::Identity()).norm(), 1e-6);
}

// The whitened IMU residual at the true states is standard normal when the measurements carry the
// modelled noise. Scenario constants from gtsam/navigation/tests/testImuFactorCovariance.cpp
// (acc (0.3, -0.2, 9.7), gyro (0.15, -0.1, 1.0), 60 steps of 20 ms, gravity 10 along z down, no
// integration noise, tolerance 0.12 on the relative Frobenius error); isotropic sigmas here.
TEST(ImuFactor, WhitenedResidualIsStandardNormal) {
  ImuNoiseParams params;
  params.acc_noise = 0.08;
  params.gyro_noise = 0.04;
  params.integration_sigma = 0.0;
  params.gravity = Eigen::Vector3d(0, 0, 10.0);
  const Eigen::Vector3d acc(0.3, -0.2, 9.7), gyro(0.15, -0.10, 1.0);
  const double dt = 0.02;
  auto ideal = std::make_shared<ImuPreintegration>(params, ImuBias());
  for (int k = 0; k < 60; ++k) ideal->integrate(acc, gyro, dt);
  std::mt19937 rng(2384);
  const Pose3 T_base_imu = randomPose(rng, 0.7, 0.2);
  NavState si;
  si.pose = randomPose(rng);
  si.velocity = {0.4, -0.3, 0.1};
  const NavState sj = ideal->predict(si, ImuBias());
  auto pi = poseBlock(si.pose * T_base_imu.inverse()), pj = poseBlock(sj.pose * T_base_imu.inverse());
  std::vector<double> b(6, 0.0);
  const ImuFactor ideal_factor(ideal, T_base_imu);
  const Eigen::Matrix<double, 9, 9> S = ideal_factor.sqrtInformation();
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sa = params.acc_noise / std::sqrt(dt), sg = params.gyro_noise / std::sqrt(dt);
  const int N = 5000;
  Eigen::Matrix<double, 9, 9> raw = Eigen::Matrix<double, 9, 9>::Zero(), white = raw;
  for (int n = 0; n < N; ++n) {
    auto noisy = std::make_shared<ImuPreintegration>(params, ImuBias());
    for (int k = 0; k < 60; ++k) {
      noisy->integrate(acc + sa * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)),
                       gyro + sg * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)), dt);
    }
    ImuFactor f(noisy, T_base_imu);
    const double* p[5] = {pi.data(), si.velocity.data(), pj.data(), sj.velocity.data(), b.data()};
    Eigen::Matrix<double, 9, 1> r;
    f.Evaluate(p, r.data(), nullptr);
    // f whitens with the noisy preintegration's covariance; undo it to compare with the ideal one.
    const Eigen::Matrix<double, 9, 1> e = f.sqrtInformation().triangularView<Eigen::Upper>().solve(r);
    raw += e * e.transpose() / N;
    white += (S * e) * (S * e).transpose() / N;
  }
  const double rel = (raw - ideal->covariance()).norm() / ideal->covariance().norm();
  EXPECT_LT(rel, 0.12);
  EXPECT_LT((white - Eigen::Matrix<double, 9, 9>::Identity()).cwiseAbs().maxCoeff(), 0.1) << white;
  std::cout << "IMU residual covariance: relative error " << rel << " against the preintegration's\n";
}

// Degenerate inputs (no IMU samples, zero noise densities, dt = 0) give finite residuals and Jacobians.
TEST(ImuFactor, DegenerateInputsStayFinite) {
  ImuNoiseParams zero_noise;
  zero_noise.acc_noise = zero_noise.gyro_noise = zero_noise.integration_sigma = 0.0;
  std::mt19937 rng(14);
  for (int samples : {0, 3}) {
    auto pim = std::make_shared<ImuPreintegration>(zero_noise, ImuBias());
    for (int k = 0; k < samples; ++k) pim->integrate(Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d(0.1, 0, 0), 0.01);
    ImuFactor f(pim, Pose3());
    auto pi = poseBlock(randomPose(rng)), pj = poseBlock(randomPose(rng));
    std::vector<double> vi(3, 0.1), vj(3, 0.2), b(6, 0.0);
    const double* p[5] = {pi.data(), vi.data(), pj.data(), vj.data(), b.data()};
    Eigen::Matrix<double, 9, 1> r;
    std::vector<double> J0(63), J1(27), J2(63), J3(27), J4(54);
    double* J[5] = {J0.data(), J1.data(), J2.data(), J3.data(), J4.data()};
    ASSERT_TRUE(f.Evaluate(p, r.data(), J));
    EXPECT_TRUE(r.allFinite()) << samples;
    for (const auto* Jk : {&J0, &J1, &J2, &J3, &J4})
      for (double v : *Jk) ASSERT_TRUE(std::isfinite(v)) << samples;
  }
  BiasRandomWalkFactor walk(ImuNoiseParams(), 0.0);
  std::vector<double> bi(6, 0.0), bj(6, 0.01);
  const double* pw[2] = {bi.data(), bj.data()};
  Eigen::Matrix<double, 6, 1> rw;
  walk.Evaluate(pw, rw.data(), nullptr);
  EXPECT_TRUE(rw.allFinite());
}

// Ceres with PoseManifold: pose chain with exact betweens and a prior, started tens of degrees away,
// must land on the truth.
TEST(PoseManifold, CeresSolvesPoseChainExactly) {
  std::mt19937 rng(11);
  std::vector<Pose3> truth;
  for (int k = 0; k < 6; ++k) truth.push_back(randomPose(rng));
  std::vector<std::vector<double>> x;
  for (const auto& T : truth) x.push_back(poseBlock(T * Pose3::exp(randomVector(rng, 6, 0.5))));
  ceres::Problem problem;
  PoseManifold* manifold = new PoseManifold;
  for (auto& b : x) problem.AddParameterBlock(b.data(), 7, manifold);
  problem.AddResidualBlock(new PosePriorFactor(truth[0], Matrix6d::Identity() * 100), nullptr, x[0].data());
  for (size_t k = 0; k + 1 < truth.size(); ++k)
    problem.AddResidualBlock(new BetweenFactor(truth[k].inverse() * truth[k + 1], randomSqrtInformation(rng)),
                             nullptr, x[k].data(), x[k + 1].data());
  // World-frame coupling of the last pose with a copy of itself displaced in z only.
  ceres::Solver::Options options;
  options.max_num_iterations = 50;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (size_t k = 0; k < truth.size(); ++k)
    EXPECT_LT(Pose3::log(truth[k].inverse() * poseFromParams(x[k].data())).norm(), 1e-8) << k;
}

// Ceres with the IMU factor: with pose_i, vel_i and bias fixed, the solution for (pose_j, vel_j) is
// the preintegration's prediction, through a non-trivial extrinsic.
TEST(ImuFactor, CeresRecoversPredictedState) {
  std::mt19937 rng(12);
  ImuBias bias_hat;
  bias_hat.gyro = {0.01, -0.01, 0.02};
  const auto pim = makePreintegration(rng, bias_hat);
  const Pose3 T_base_imu = randomPose(rng, 0.6, 0.2);
  NavState si;
  si.pose = randomPose(rng);
  si.velocity = {0.5, 0.3, -0.1};
  const ImuBias bias = bias_hat;
  const NavState sj = pim->predict(si, bias);
  auto pi = poseBlock(si.pose * T_base_imu.inverse());
  auto pj = poseBlock(sj.pose * T_base_imu.inverse() * Pose3::exp(randomVector(rng, 6, 0.4)));
  Eigen::Vector3d vi = si.velocity, vj = sj.velocity + Eigen::Vector3d(1.0, -2.0, 0.5);
  std::vector<double> bb(6);
  biasToParams(bias, bb.data());
  ceres::Problem problem;
  PoseManifold* manifold = new PoseManifold;
  problem.AddParameterBlock(pi.data(), 7, manifold);
  problem.AddParameterBlock(pj.data(), 7, manifold);
  problem.AddResidualBlock(new ImuFactor(pim, T_base_imu), nullptr, pi.data(), vi.data(), pj.data(), vj.data(),
                           bb.data());
  problem.SetParameterBlockConstant(pi.data());
  problem.SetParameterBlockConstant(vi.data());
  problem.SetParameterBlockConstant(bb.data());
  ceres::Solver::Options options;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  const Pose3 Tj_imu = poseFromParams(pj.data()) * T_base_imu;
  EXPECT_LT(Pose3::log(sj.pose.inverse() * Tj_imu).norm(), 1e-8);
  EXPECT_LT((vj - sj.velocity).norm(), 1e-8);
}

// After gtsam/navigation/tests/testImuFactor.cpp, TEST bodyPSensorWithBias: a stationary IMU mounted
// upside down (sensor z down, extrinsic = roll of pi) measures a gyroscope bias of 0.01 rad/s about its
// y axis. Ten 1 s IMU factors with bias random-walk factors and priors on the first pose, velocity and
// bias (the known bias) must keep that bias up to the last state, and the poses at rest.
TEST(ImuFactor, CeresKeepsKnownBiasThroughExtrinsic) {
  ImuNoiseParams params;
  params.acc_noise = std::sqrt(1e-7);
  params.gyro_noise = std::sqrt(1e-8);
  params.integration_sigma = std::sqrt(1e-9);
  params.acc_bias_walk = 2e-5;  // their between-bias sigmas over 1 s
  params.gyro_bias_walk = 3e-6;
  const Pose3 T_base_imu(so3::expQ(Eigen::Vector3d(M_PI, 0, 0)), Eigen::Vector3d::Zero());
  const Eigen::Vector3d gyro(0, 0.01, 0), acc(0, 0, -9.81);
  ImuBias prior_bias;
  prior_bias.gyro = {0, 0.01, 0};
  const int n = 10;
  std::vector<std::vector<double>> poses(n, poseBlock(Pose3())), vels(n, std::vector<double>(3, 0.0)),
      biases(n, std::vector<double>(6, 0.0));
  for (auto& b : biases) biasToParams(prior_bias, b.data());
  ceres::Problem problem;
  PoseManifold* manifold = new PoseManifold;
  for (auto& p : poses) problem.AddParameterBlock(p.data(), 7, manifold);
  Vector6d prior_sigmas;
  prior_sigmas << 0.001, 0.001, 0.001, 0.01, 0.01, 0.01;
  problem.AddResidualBlock(new PosePriorFactor(Pose3(), prior_sigmas.cwiseInverse().asDiagonal()), nullptr,
                           poses[0].data());
  problem.AddResidualBlock(new VelocityPriorFactor(Eigen::Vector3d::Zero(), 0.1), nullptr, vels[0].data());
  problem.AddResidualBlock(new BiasPriorFactor(prior_bias, 0.1, 0.05), nullptr, biases[0].data());
  for (int i = 1; i < n; ++i) {
    auto pim = std::make_shared<ImuPreintegration>(params, prior_bias);
    for (int k = 0; k < 200; ++k) pim->integrate(acc, gyro, 0.005);
    problem.AddResidualBlock(new ImuFactor(pim, T_base_imu), nullptr, poses[i - 1].data(), vels[i - 1].data(),
                             poses[i].data(), vels[i].data(), biases[i - 1].data());
    problem.AddResidualBlock(new BiasRandomWalkFactor(params, 1.0), nullptr, biases[i - 1].data(), biases[i].data());
  }
  // Start away from the answer so that the solver has work to do.
  std::mt19937 rng(13);
  for (int i = 1; i < n; ++i) {
    poseToParams(Pose3::exp(randomVector(rng, 6, 0.05)), poses[i].data());
    biases[i][4] += 0.005;
  }
  ceres::Solver::Options options;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  const ImuBias last = biasFromParams(biases[n - 1].data());
  EXPECT_LT((last.gyro - prior_bias.gyro).norm(), 1e-3) << summary.BriefReport();
  EXPECT_LT(last.acc.norm(), 1e-3);
  for (int i = 0; i < n; ++i) EXPECT_LT(Pose3::log(poseFromParams(poses[i].data())).norm(), 1e-6) << i;
}

}  // namespace
}  // namespace legslam
