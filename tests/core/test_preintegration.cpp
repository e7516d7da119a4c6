// IMU preintegration: GTSAM's published test values, an analytic trajectory, a Monte-Carlo estimate
// of the covariance and numeric bias Jacobians.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "legslam/core/imu/preintegration.hpp"
#include "legslam/core/math/so3.hpp"

namespace legslam {
namespace {

// GTSAM's imuFactorTesting.h test parameters: kGravity = 10 along nav z DOWN, gyroscope sigma
// 0.5 deg / 60 per sqrt(Hz), accelerometer sigma 0.1 / 60, integrationCovariance 1e-4 I.
ImuNoiseParams gtsamTestParams() {
  ImuNoiseParams p;
  p.gyro_noise = 0.5 * M_PI / 180.0 / 60.0;
  p.acc_noise = 0.1 / 60.0;
  p.integration_sigma = 0.01;  // sigma^2 = 1e-4
  p.gravity = Eigen::Vector3d(0, 0, 10.0);
  return p;
}

Eigen::Matrix3d rzRyRx(double x, double y, double z) {  // GTSAM's Rot3::RzRyRx(x, y, z)
  return (Eigen::AngleAxisd(z, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(y, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(x, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

double rotationError(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return so3::log(a.conjugate() * b).norm();
}

// gtsam/navigation/tests/testImuFactor.cpp, TEST PreintegratedMeasurements.
TEST(Preintegration, GtsamPreintegratedMeasurements) {
  const double a = 0.1, w = M_PI / 100.0, dt = 0.5;
  const Eigen::Vector3d acc(a, 0, 0), gyro(w, 0, 0);
  ImuPreintegration pim(gtsamTestParams(), ImuBias());
  EXPECT_EQ(pim.deltaT(), 0.0);
  pim.integrate(acc, gyro, dt);
  EXPECT_LT(rotationError(pim.deltaR(), so3::expQ(Eigen::Vector3d(w * dt, 0, 0))), 1e-12);
  EXPECT_LT((pim.deltaP() - Eigen::Vector3d(0.5 * a * dt * dt, 0, 0)).norm(), 1e-12);
  EXPECT_LT((pim.deltaV() - Eigen::Vector3d(0.05, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(pim.deltaT(), 0.5, 1e-12);
  const Eigen::Quaterniond R1 = pim.deltaR();
  pim.integrate(acc, gyro, dt);
  EXPECT_LT(rotationError(pim.deltaR(), so3::expQ(Eigen::Vector3d(2 * 0.5 * w, 0, 0))), 1e-12);
  EXPECT_LT((pim.deltaP() - Eigen::Vector3d(0.025 + 0.5 * a * dt * dt + 0.5 * 0.1 * 0.25, 0, 0)).norm(), 1e-12);
  EXPECT_LT((pim.deltaV() - (Eigen::Vector3d(0.05, 0, 0) + R1 * acc * 0.5)).norm(), 1e-12);
  EXPECT_NEAR(pim.deltaT(), 1.0, 1e-12);
}

// gtsam/navigation/tests/testImuFactor.cpp, TEST CheckCovariance (preintMeasCov after one step).
TEST(Preintegration, GtsamCheckCovariance) {
  ImuPreintegration pim(gtsamTestParams(), ImuBias());
  pim.integrate(Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(M_PI / 100.0, 0, 0), 0.5);
  Eigen::Matrix<double, 9, 9> expected = Eigen::Matrix<double, 9, 9>::Zero();
  for (int k = 0; k < 3; ++k) {
    expected(k, k) = 1.0577e-08;
    expected(3 + k, 3 + k) = 5.00868e-05;
    expected(6 + k, 6 + k) = 1.38889e-06;
    expected(3 + k, 6 + k) = expected(6 + k, 3 + k) = 3.47222e-07;
  }
  const auto& P = pim.covariance();
  for (int r = 0; r < 9; ++r)
    for (int c = 0; c < 9; ++c) {
      if (expected(r, c) == 0.0)
        EXPECT_NEAR(P(r, c), 0.0, 1e-15) << r << "," << c;
      else
        EXPECT_NEAR(P(r, c) / expected(r, c), 1.0, 1e-4) << r << "," << c;  // 5-6 published digits
    }
}

// A sample held across a gap in the data is integrated with its noise densities scaled: the deltas are the
// same, the covariance of that piece grows by the square of the scale.
TEST(Preintegration, NoiseScaleGrowsThePieceCovarianceByItsSquare) {
  ImuNoiseParams params = gtsamTestParams();
  params.integration_sigma = 0.0;  // the one term that does not come from the sensor's densities
  ImuPreintegration plain(params, ImuBias()), scaled(params, ImuBias());
  const Eigen::Vector3d acc(0.3, -0.1, 9.7), gyro(0.02, 0.1, -0.05);
  plain.integrate(acc, gyro, 0.4);
  scaled.integrate(acc, gyro, 0.4, 3.0);
  EXPECT_EQ(plain.deltaP(), scaled.deltaP());
  EXPECT_EQ(plain.deltaV(), scaled.deltaV());
  EXPECT_LT((scaled.covariance() - 9.0 * plain.covariance()).norm(), 1e-12 * plain.covariance().norm());
  EXPECT_GT(plain.covariance().norm(), 0.0);
}

// gtsam/navigation/tests/testImuFactor.cpp, TESTs PredictPositionAndVelocity and PredictRotation:
// 1000 steps of 1 ms with bias_hat acc (0.2, 0, 0), predicted with zero bias.
TEST(Preintegration, GtsamPredictPositionVelocityAndRotation) {
  ImuBias bias_hat;
  bias_hat.acc = {0.2, 0, 0};
  {
    ImuPreintegration pim(gtsamTestParams(), bias_hat);
    for (int i = 0; i < 1000; ++i) pim.integrate(Eigen::Vector3d(0, 1, -10), Eigen::Vector3d::Zero(), 0.001);
    const NavState s = pim.predict(NavState(), ImuBias());
    EXPECT_LT((s.pose.t - Eigen::Vector3d(0, 0.5, 0)).norm(), 1e-9);
    EXPECT_LT((s.velocity - Eigen::Vector3d(0, 1, 0)).norm(), 1e-9);
    EXPECT_LT(rotationError(s.pose.q, Eigen::Quaterniond::Identity()), 1e-12);
  }
  {
    ImuPreintegration pim(gtsamTestParams(), bias_hat);
    for (int i = 0; i < 1000; ++i) pim.integrate(Eigen::Vector3d(0, 0, -10), Eigen::Vector3d(0, 0, M_PI / 10), 0.001);
    const NavState s = pim.predict(NavState(), ImuBias());
    EXPECT_LT(rotationError(s.pose.q, so3::expQ(Eigen::Vector3d(0, 0, M_PI / 10))), 1e-9);
    EXPECT_LT(s.pose.t.norm(), 1e-9);
    EXPECT_LT(s.velocity.norm(), 1e-9);
  }
}

// gtsam/navigation/tests/testImuFactor.cpp, TEST PredictArbitrary (regression values printed there).
TEST(Preintegration, GtsamPredictArbitrary) {
  ImuNoiseParams p = gtsamTestParams();
  p.integration_sigma = 0.0;
  ImuBias bias_hat;
  bias_hat.acc = {0.2, 0, 0};
  ImuPreintegration pim(p, bias_hat);
  // Specific force and rate of their AcceleratingScenario at t = 0 (a = (0.1, 0.2, 0), gravity +10 z).
  const Eigen::Vector3d acc(0.1, 0.2, -10.0), gyro = Eigen::Vector3d::Constant(M_PI / 10);
  for (int i = 0; i < 1000; ++i) pim.integrate(acc, gyro, 0.001);
  const NavState s = pim.predict(NavState(), ImuBias());
  Eigen::Matrix3d R;
  R << 0.903715275, -0.250741668, 0.347026393, 0.347026393, 0.903715275, -0.250741668, -0.250741668, 0.347026393,
      0.903715275;
  EXPECT_LT((s.pose.R() - R).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((s.pose.t - Eigen::Vector3d(-0.516077031, 0.57842919, 0.0876478403)).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((s.velocity - Eigen::Vector3d(-1.62337767, 1.57954409, 0.343833571)).cwiseAbs().maxCoeff(), 1e-7);
}

// gtsam/navigation/tests/testImuFactor.cpp, TEST ErrorAndJacobians (namespace common): one 1 s step
// predicts state2 exactly; with v2 + 0.1 (1,1,1) GTSAM's velocity error is printed there. GTSAM's
// error is predicted-minus-actual, ours (Forster's) actual-minus-predicted, both in frame i.
TEST(Preintegration, GtsamErrorAndJacobiansCommonCase) {
  const double w = M_PI / 100;
  NavState s1;
  s1.pose = Pose3(rzRyRx(M_PI / 12.0, M_PI / 6.0, M_PI / 4.0), Eigen::Vector3d(5, 1, 0));
  s1.velocity = {0.5, 0, 0};
  NavState s2;
  s2.pose = Pose3(rzRyRx(M_PI / 12.0 + w, M_PI / 6.0, M_PI / 4.0), Eigen::Vector3d(5.5, 1, 0));
  s2.velocity = {0.5, 0, 0};
  const Eigen::Vector3d acc = s1.pose.R().transpose() * Eigen::Vector3d(0, 0, -10);
  ImuPreintegration pim(gtsamTestParams(), ImuBias());
  pim.integrate(acc, Eigen::Vector3d(w, 0, 0), 1.0);
  const NavState pred = pim.predict(s1, ImuBias());
  EXPECT_LT(rotationError(pred.pose.q, s2.pose.q), 1e-12);
  EXPECT_LT((pred.pose.t - s2.pose.t).norm(), 1e-12);
  EXPECT_LT((pred.velocity - s2.velocity).norm(), 1e-12);
  EXPECT_LT(pim.residual(s1, s2, ImuBias()).norm(), 1e-12);

  NavState wrong = s2;
  wrong.velocity += Eigen::Vector3d(0.1, 0.1, 0.1);
  const auto r = pim.residual(s1, wrong, ImuBias());
  EXPECT_LT(r.head<6>().norm(), 1e-12);
  const Eigen::Vector3d gtsam_error(-0.0724744871, -0.040715657, -0.151952901);
  EXPECT_LT((r.tail<3>() + gtsam_error).norm(), 1e-9);
}

// A smooth analytic trajectory: R(t) = Exp(phi(t)), p(t) closed form. Its body rate is
// Jr(phi) phi' and its specific force R^T (p'' - g). The preintegration must converge to the
// trajectory: the zero-order-hold scheme (Forster, GTSAM) is first order in dt, so halving dt halves
// the error.
struct AnalyticTrajectory {
  Eigen::Vector3d phi(double t) const { return {0.3 * std::sin(t), 0.2 * std::cos(0.7 * t), 0.5 * t}; }
  Eigen::Vector3d dphi(double t) const { return {0.3 * std::cos(t), -0.14 * std::sin(0.7 * t), 0.5}; }
  Eigen::Vector3d p(double t) const { return {2 * std::sin(t), 1.5 * std::cos(0.8 * t), 0.3 * t * t}; }
  Eigen::Vector3d v(double t) const { return {2 * std::cos(t), -1.2 * std::sin(0.8 * t), 0.6 * t}; }
  Eigen::Vector3d a(double t) const { return {-2 * std::sin(t), -0.96 * std::cos(0.8 * t), 0.6}; }
  NavState state(double t) const {
    NavState s;
    s.pose = Pose3(so3::expQ(phi(t)), p(t));
    s.velocity = v(t);
    return s;
  }
  Eigen::Vector3d gyro(double t) const { return so3::rightJacobian(phi(t)) * dphi(t); }
  Eigen::Vector3d acc(double t, const Eigen::Vector3d& g) const {
    return so3::expQ(phi(t)).toRotationMatrix().transpose() * (a(t) - g);
  }
};

double predictionError(const AnalyticTrajectory& traj, const ImuNoiseParams& params, double t0, double T, int steps,
                       const ImuBias& bias) {
  ImuPreintegration pim(params, bias);
  const double dt = T / steps;
  for (int k = 0; k < steps; ++k) {
    const double tm = t0 + (k + 0.5) * dt;
    pim.integrate(traj.acc(tm, params.gravity) + bias.acc, traj.gyro(tm) + bias.gyro, dt);
  }
  const NavState pred = pim.predict(traj.state(t0), bias);
  const NavState truth = traj.state(t0 + T);
  return std::max({(pred.pose.t - truth.pose.t).norm(), (pred.velocity - truth.velocity).norm(),
                   rotationError(pred.pose.q, truth.pose.q)});
}

TEST(Preintegration, ReproducesAnalyticTrajectory) {
  AnalyticTrajectory traj;
  ImuNoiseParams params;  // z-up gravity
  ImuBias bias;
  bias.acc = {0.1, -0.2, 0.05};
  bias.gyro = {0.01, 0.02, -0.01};
  const double e1 = predictionError(traj, params, 0.3, 2.0, 2000, bias);
  const double e2 = predictionError(traj, params, 0.3, 2.0, 4000, bias);
  const double e4 = predictionError(traj, params, 0.3, 2.0, 8000, bias);
  EXPECT_LT(e1, 4e-3);
  EXPECT_LT(e4, 1e-3);
  EXPECT_NEAR(e1 / e2, 2.0, 0.1);  // first order in dt
  EXPECT_NEAR(e2 / e4, 2.0, 0.1);
  std::cout << "analytic trajectory over 2 s: error " << e1 << " (dt 1 ms), " << e2 << " (dt 0.5 ms)\n";
}

// Covariance against a Monte-Carlo estimate (fixed seed): whitening the sample covariance by the
// predicted one must give the identity within the sampling error of N draws.
TEST(Preintegration, CovarianceMatchesMonteCarlo) {
  AnalyticTrajectory traj;
  ImuNoiseParams params;
  params.integration_sigma = 0.0;  // sampled noise is on the measurements only
  const int steps = 100;
  const double dt = 0.01;
  ImuPreintegration nominal(params, ImuBias());
  std::vector<Eigen::Vector3d> acc(steps), gyro(steps);
  for (int k = 0; k < steps; ++k) {
    acc[k] = traj.acc(k * dt, params.gravity);
    gyro[k] = traj.gyro(k * dt);
    nominal.integrate(acc[k], gyro[k], dt);
  }
  std::mt19937 rng(42);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sa = params.acc_noise / std::sqrt(dt), sg = params.gyro_noise / std::sqrt(dt);
  const int N = 4000;
  Eigen::Matrix<double, 9, 9> sample = Eigen::Matrix<double, 9, 9>::Zero();
  for (int n = 0; n < N; ++n) {
    ImuPreintegration noisy(params, ImuBias());
    for (int k = 0; k < steps; ++k) {
      const Eigen::Vector3d na(n01(rng), n01(rng), n01(rng)), ng(n01(rng), n01(rng), n01(rng));
      noisy.integrate(acc[k] + sa * na, gyro[k] + sg * ng, dt);
    }
    Eigen::Matrix<double, 9, 1> e;
    e << so3::log(nominal.deltaR().conjugate() * noisy.deltaR()), noisy.deltaP() - nominal.deltaP(),
        noisy.deltaV() - nominal.deltaV();
    sample += e * e.transpose() / N;
  }
  const Eigen::Matrix<double, 9, 9> L = nominal.covariance().llt().matrixL();
  const Eigen::Matrix<double, 9, 9> W = L.triangularView<Eigen::Lower>().solve(
      L.triangularView<Eigen::Lower>().solve(sample).transpose());
  // Diagonal sampling std sqrt(2/N) = 0.022, off-diagonal sqrt(1/N) = 0.016: allow ~5 sigma.
  EXPECT_LT((W - Eigen::Matrix<double, 9, 9>::Identity()).cwiseAbs().maxCoeff(), 0.11) << W;
  // And the prediction is not trivially diagonal: position-rotation and position-velocity coupling.
  const auto& P = nominal.covariance();
  EXPECT_GT(std::abs(P(3, 6)) / std::sqrt(P(3, 3) * P(6, 6)), 0.5);
}

// Bias Jacobians against central differences of a full re-integration.
TEST(Preintegration, BiasJacobiansMatchReintegration) {
  AnalyticTrajectory traj;
  ImuNoiseParams params;
  ImuBias bias_hat;
  bias_hat.acc = {0.05, 0.1, -0.1};
  bias_hat.gyro = {0.02, -0.01, 0.03};
  auto integrateWith = [&](const ImuBias& b) {
    ImuPreintegration pim(params, b);
    for (int k = 0; k < 200; ++k) {
      const double t = 0.005 * k;
      pim.integrate(traj.acc(t, params.gravity), traj.gyro(t), 0.005);
    }
    return pim;
  };
  const ImuPreintegration pim = integrateWith(bias_hat);
  const double h = 1e-5;
  for (int k = 0; k < 6; ++k) {
    ImuBias bp = bias_hat, bm = bias_hat;
    (k < 3 ? bp.acc : bp.gyro)[k % 3] += h;
    (k < 3 ? bm.acc : bm.gyro)[k % 3] -= h;
    const ImuPreintegration ip = integrateWith(bp), im = integrateWith(bm);
    const Eigen::Vector3d dR = (so3::log(pim.deltaR().conjugate() * ip.deltaR()) -
                                so3::log(pim.deltaR().conjugate() * im.deltaR())) / (2 * h);
    const Eigen::Vector3d dP = (ip.deltaP() - im.deltaP()) / (2 * h);
    const Eigen::Vector3d dV = (ip.deltaV() - im.deltaV()) / (2 * h);
    const Eigen::Vector3d aR = k < 3 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(pim.dRdBg().col(k - 3));
    const Eigen::Vector3d aP = k < 3 ? pim.dPdBa().col(k) : pim.dPdBg().col(k - 3);
    const Eigen::Vector3d aV = k < 3 ? pim.dVdBa().col(k) : pim.dVdBg().col(k - 3);
    EXPECT_LT((dR - aR).norm(), 1e-6 * std::max(1.0, aR.norm())) << "bias component " << k;
    EXPECT_LT((dP - aP).norm(), 1e-6 * std::max(1.0, aP.norm())) << "bias component " << k;
    EXPECT_LT((dV - aV).norm(), 1e-6 * std::max(1.0, aV.norm())) << "bias component " << k;
  }
  // The first-order correction approximates re-integration to second order in the bias change.
  ImuBias b = bias_hat;
  b.acc += Eigen::Vector3d(0.01, -0.02, 0.01);
  b.gyro += Eigen::Vector3d(0.002, 0.001, -0.002);
  const auto c = pim.corrected(b);
  const ImuPreintegration exact = integrateWith(b);
  EXPECT_LT(rotationError(c.R, exact.deltaR()), 1e-5);
  EXPECT_LT((c.p - exact.deltaP()).norm(), 1e-4);
  EXPECT_LT((c.v - exact.deltaV()).norm(), 1e-4);
  // The correction removes almost all of the change that the bias causes.
  EXPECT_LT((c.p - exact.deltaP()).norm(), 0.01 * (pim.deltaP() - exact.deltaP()).norm());
  EXPECT_LT((c.v - exact.deltaV()).norm(), 0.01 * (pim.deltaV() - exact.deltaV()).norm());
}

TEST(Preintegration, ResetClearsEverything) {
  ImuPreintegration pim(gtsamTestParams(), ImuBias());
  pim.integrate(Eigen::Vector3d(0.5, 1.0, 0.5), Eigen::Vector3d(0.1, 0.3, 0.1), 1.0);
  ImuBias b;
  b.acc = {0.2, 0, 0};
  b.gyro = {0.1, 0, 0.3};
  pim.reset(b);
  EXPECT_EQ(pim.deltaT(), 0.0);
  EXPECT_EQ(pim.numMeasurements(), 0);
  EXPECT_EQ(pim.covariance().norm(), 0.0);
  EXPECT_EQ(pim.deltaP().norm() + pim.deltaV().norm() + pim.dVdBa().norm(), 0.0);
  EXPECT_EQ(pim.biasHat().gyro, b.gyro);
}

}  // namespace
}  // namespace legslam
