#pragma once
// Test helpers: random poses and a numeric Jacobian check of a Ceres cost function in tangent space.
#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "legslam/core/factors/pose_manifold.hpp"

namespace legslam::test {

/// A random pose with a rotation of `max_angle` rad at most and translations within +-`max_t`.
inline Pose3 randomPose(std::mt19937& rng, double max_angle = 1.2, double max_t = 5.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Vector3d axis(u(rng), u(rng), u(rng));
  axis.normalize();
  const double angle = max_angle * (0.3 + 0.7 * std::abs(u(rng)));  // tens of degrees
  return Pose3(so3::expQ(axis * angle), Eigen::Vector3d(u(rng), u(rng), u(rng)) * max_t);
}

inline Eigen::VectorXd randomVector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd v(n);
  for (int k = 0; k < n; ++k) v[k] = scale * u(rng);
  return v;
}

/// Compares the analytic Jacobians of `cost` with central differences taken along each tangent
/// direction (PoseManifold::Plus for pose blocks, plain addition otherwise). Returns the largest
/// error relative to max(1, largest Jacobian entry) over all blocks.
inline double maxJacobianError(const ceres::CostFunction& cost, std::vector<std::vector<double>> blocks,
                               const std::vector<bool>& is_pose, double h = 1e-6) {
  const int m = cost.num_residuals();
  const auto& sizes = cost.parameter_block_sizes();
  const size_t nb = sizes.size();
  std::vector<const double*> params(nb);
  for (size_t b = 0; b < nb; ++b) params[b] = blocks[b].data();
  std::vector<std::vector<double>> jac(nb);
  std::vector<double*> jac_ptrs(nb);
  for (size_t b = 0; b < nb; ++b) {
    jac[b].assign(static_cast<size_t>(m * sizes[b]), 0.0);
    jac_ptrs[b] = jac[b].data();
  }
  std::vector<double> r0(m);
  EXPECT_TRUE(cost.Evaluate(params.data(), r0.data(), jac_ptrs.data()));

  PoseManifold manifold;
  double worst = 0.0;
  for (size_t b = 0; b < nb; ++b) {
    const int tangent = is_pose[b] ? 6 : sizes[b];
    Eigen::MatrixXd analytic(m, tangent), numeric(m, tangent);
    for (int i = 0; i < m; ++i)
      for (int k = 0; k < tangent; ++k) analytic(i, k) = jac[b][static_cast<size_t>(i * sizes[b] + k)];
    const std::vector<double> original = blocks[b];
    for (int k = 0; k < tangent; ++k) {
      std::vector<double> rp(m), rm(m);
      for (double sign : {1.0, -1.0}) {
        std::vector<double> x = original;
        if (is_pose[b]) {
          double delta[6] = {0, 0, 0, 0, 0, 0};
          delta[k] = sign * h;
          manifold.Plus(original.data(), delta, x.data());
        } else {
          x[static_cast<size_t>(k)] += sign * h;
        }
        blocks[b] = x;
        params[b] = blocks[b].data();
        EXPECT_TRUE(cost.Evaluate(params.data(), sign > 0 ? rp.data() : rm.data(), nullptr));
      }
      for (int i = 0; i < m; ++i) numeric(i, k) = (rp[i] - rm[i]) / (2.0 * h);
    }
    blocks[b] = original;
    params[b] = blocks[b].data();
    const double scale = std::max(1.0, analytic.cwiseAbs().maxCoeff());
    const double err = (analytic - numeric).cwiseAbs().maxCoeff() / scale;
    EXPECT_LT(err, 1e-6) << "block " << b << "\nanalytic\n" << analytic << "\nnumeric\n" << numeric;
    // A pose block's padding column must be zero (see pose_manifold.hpp).
    if (is_pose[b]) {
      for (int i = 0; i < m; ++i) EXPECT_EQ(jac[b][static_cast<size_t>(i * sizes[b] + 6)], 0.0);
    }
    worst = std::max(worst, err);
  }
  return worst;
}

inline std::vector<double> poseBlock(const Pose3& T) {
  std::vector<double> x(7);
  poseToParams(T, x.data());
  return x;
}

inline std::vector<double> vecBlock(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

}  // namespace legslam::test
