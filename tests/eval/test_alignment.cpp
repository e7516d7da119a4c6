// Umeyama and start alignment on synthetic point sets with known transforms.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "legslam/core/error.hpp"
#include "legslam/eval/alignment.hpp"

namespace legslam::eval {
namespace {

Eigen::Quaterniond rpy(double roll, double pitch, double yaw) { return quaternionFromRpy({roll, pitch, yaw}); }

std::vector<Eigen::Vector3d> randomPoints(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::vector<Eigen::Vector3d> points(n);
  for (auto& p : points) p = Eigen::Vector3d(u(rng), u(rng), 0.1 * u(rng));
  return points;
}

TEST(Umeyama, RecoversKnownTransformExactly) {
  const Pose3 truth(rpy(0.3, -0.2, 2.5), Eigen::Vector3d(12.0, -7.5, 3.25));
  const std::vector<Eigen::Vector3d> src = randomPoints(200, 1);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(truth * p);
  const Pose3 T = umeyamaAlignment(src, dst);
  EXPECT_LT((T.R() - truth.R()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((T.t - truth.t).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Umeyama, RotationNearPiAndPlanarPointsAreNotReflected) {
  // Planar points: the cross-covariance has rank 2, a reflection fits them equally well.
  const Pose3 truth(rpy(0.0, 0.0, M_PI - 1e-4), Eigen::Vector3d(1.0, 2.0, 3.0));
  std::vector<Eigen::Vector3d> src = randomPoints(50, 2);
  for (auto& p : src) p.z() = 0.0;
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(truth * p);
  const Pose3 T = umeyamaAlignment(src, dst);
  EXPECT_NEAR(T.R().determinant(), 1.0, 1e-12);
  EXPECT_LT((T.R() - truth.R()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((T.t - truth.t).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Umeyama, NoisyFitIsNoWorseThanTheTrueTransform) {
  const Pose3 truth(rpy(-0.1, 0.05, -1.0), Eigen::Vector3d(-3.0, 4.0, 0.5));
  const std::vector<Eigen::Vector3d> src = randomPoints(500, 3);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(truth * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  const Pose3 T = umeyamaAlignment(src, dst);
  double sse_fit = 0.0, sse_truth = 0.0;
  for (size_t i = 0; i < src.size(); ++i) {
    sse_fit += (T * src[i] - dst[i]).squaredNorm();
    sse_truth += (truth * src[i] - dst[i]).squaredNorm();
  }
  EXPECT_LE(sse_fit, sse_truth);
  // The least-squares fit is close to the truth: 500 points spread over 100 m, noise 0.2 m.
  EXPECT_LT(Eigen::AngleAxisd(T.q.inverse() * truth.q).angle(), 2e-3);
  EXPECT_LT((T.t - truth.t).norm(), 0.05);
}

// Best proper rotation by Horn's closed-form quaternion method (eigenvector of the 4x4 matrix N), an
// independent check on the SVD-based fit; returns the sum of squared residuals.
double hornSse(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst) {
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), md = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    ms += src[i];
    md += dst[i];
  }
  ms /= double(src.size());
  md /= double(src.size());
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) S += (src[i] - ms) * (dst[i] - md).transpose();
  Eigen::Matrix4d N;
  N << S(0, 0) + S(1, 1) + S(2, 2), S(1, 2) - S(2, 1), S(2, 0) - S(0, 2), S(0, 1) - S(1, 0),  //
      S(1, 2) - S(2, 1), S(0, 0) - S(1, 1) - S(2, 2), S(0, 1) + S(1, 0), S(2, 0) + S(0, 2),   //
      S(2, 0) - S(0, 2), S(0, 1) + S(1, 0), -S(0, 0) + S(1, 1) - S(2, 2), S(1, 2) + S(2, 1),  //
      S(0, 1) - S(1, 0), S(2, 0) + S(0, 2), S(1, 2) + S(2, 1), -S(0, 0) - S(1, 1) + S(2, 2);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(N);
  const Eigen::Vector4d v = solver.eigenvectors().col(3);
  const Eigen::Matrix3d R = Eigen::Quaterniond(v(0), v(1), v(2), v(3)).normalized().toRotationMatrix();
  double sse = 0.0;
  for (size_t i = 0; i < src.size(); ++i) sse += (R * (src[i] - ms) + md - dst[i]).squaredNorm();
  return sse;
}

TEST(Umeyama, MirroredPointsGetTheBestProperRotationNotAReflection) {
  // dst is a mirror image of src: a reflection would fit exactly, the best rotation cannot.
  std::vector<Eigen::Vector3d> src = randomPoints(100, 11);
  for (auto& p : src) p.z() *= 50.0;  // spread in all three axes
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(Eigen::Vector3d(p.x(), -p.y(), p.z()) + Eigen::Vector3d(5, 6, 7));
  const Pose3 T = umeyamaAlignment(src, dst);
  double sse = 0.0;
  for (size_t i = 0; i < src.size(); ++i) sse += (T * src[i] - dst[i]).squaredNorm();
  const double horn = hornSse(src, dst);
  EXPECT_GT(horn, 1.0);
  EXPECT_NEAR(sse, horn, 1e-9 * horn);
}

TEST(Umeyama, RejectsMismatchedOrEmptyInput) {
  EXPECT_THROW(umeyamaAlignment(randomPoints(3, 5), randomPoints(4, 6)), Error);
  EXPECT_THROW(umeyamaAlignment({}, {}), Error);
}

TEST(StartAlignment, MatchesPositionAndYawButKeepsRollAndPitch) {
  const Pose3 gt_first(rpy(0.02, -0.03, 0.7), Eigen::Vector3d(5.0, -2.0, 1.0));
  const Pose3 est_first(rpy(-0.05, 0.04, -2.9), Eigen::Vector3d(-8.0, 3.0, 4.0));
  const Pose3 S = startAlignment(est_first, gt_first);
  const Pose3 aligned = S * est_first;
  EXPECT_LT((aligned.t - gt_first.t).norm(), 1e-12);
  // Yaw equal (z-y-x angles), roll and pitch those of the estimate.
  const Eigen::Matrix3d expected = rpy(-0.05, 0.04, 0.7).toRotationMatrix();
  EXPECT_LT((aligned.R() - expected).cwiseAbs().maxCoeff(), 1e-12);
  // S itself is a pure yaw: it leaves the world z axis alone.
  EXPECT_LT((S.R() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
}

}  // namespace
}  // namespace legslam::eval
