#include "legslam/core/backend/pose_graph.hpp"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <array>

#include "legslam/core/factors/between_factor.hpp"
#include "legslam/core/factors/pose_manifold.hpp"

namespace legslam {
namespace {

// e_g2o = M xi to first order, M = [[0, I], [I/2, 0]].
Matrix6d g2oFromLieMap() {
  Matrix6d M = Matrix6d::Zero();
  M.block<3, 3>(0, 3).setIdentity();
  M.block<3, 3>(3, 0) = 0.5 * Eigen::Matrix3d::Identity();
  return M;
}

Matrix6d sqrtInformation(const Matrix6d& information) {
  const Matrix6d symmetric = 0.5 * (information + information.transpose());
  Eigen::LLT<Matrix6d> llt(symmetric);
  if (llt.info() == Eigen::Success) return llt.matrixL().transpose();
  // Semi-definite information: fall back to a symmetric square root of the clamped eigenvalues.
  Eigen::SelfAdjointEigenSolver<Matrix6d> eig(symmetric);
  const Vector6d root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return root.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

Matrix6d lieInformationFromG2o(const Matrix6d& g2o_information) {
  const Matrix6d M = g2oFromLieMap();
  return M.transpose() * g2o_information * M;
}

Matrix6d g2oInformationFromLie(const Matrix6d& information) {
  const Matrix6d M_inv = g2oFromLieMap().inverse();
  return M_inv.transpose() * information * M_inv;
}

double g2oChi2(const PoseGraph& graph) {
  double chi2 = 0.0;
  for (const auto& e : graph.edges) {
    const auto it_i = graph.poses.find(e.i), it_j = graph.poses.find(e.j);
    if (it_i == graph.poses.end() || it_j == graph.poses.end()) continue;
    const Pose3 E = e.measurement.inverse() * it_i->second.inverse() * it_j->second;
    Eigen::Quaterniond q = E.q.normalized();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    Vector6d err;
    err << E.t, q.vec();
    chi2 += err.dot(e.g2o_information * err);
  }
  return chi2;
}

PoseGraphSummary optimizePoseGraph(PoseGraph& graph, const PoseGraphOptions& options) {
  PoseGraphSummary out;
  out.initial_chi2 = g2oChi2(graph);
  if (graph.poses.empty()) {
    out.converged = true;
    return out;
  }
  std::map<int, std::array<double, 7>> params;
  for (const auto& [id, T] : graph.poses) poseToParams(T, params[id].data());

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  PoseManifold manifold;
  for (auto& [id, x] : params) problem.AddParameterBlock(x.data(), 7, &manifold);
  int residual_blocks = 0;
  for (const auto& e : graph.edges) {
    auto it_i = params.find(e.i), it_j = params.find(e.j);
    if (it_i == params.end() || it_j == params.end() || e.i == e.j) continue;
    problem.AddResidualBlock(new BetweenFactor(e.measurement, sqrtInformation(e.information)), nullptr,
                             it_i->second.data(), it_j->second.data());
    ++residual_blocks;
  }
  problem.SetParameterBlockConstant(params.begin()->second.data());

  if (residual_blocks > 0) {
    ceres::Solver::Options solver_options;
    solver_options.minimizer_type = ceres::TRUST_REGION;
    solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    solver_options.max_num_iterations = options.max_iterations;
    solver_options.num_threads = std::max(1, options.threads);
    solver_options.function_tolerance = options.function_tolerance;
    solver_options.gradient_tolerance = options.gradient_tolerance;
    solver_options.parameter_tolerance = options.parameter_tolerance;
    solver_options.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    out.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
    out.seconds = summary.total_time_in_seconds;
    out.converged = summary.termination_type == ceres::CONVERGENCE;
    out.report = summary.BriefReport();
  } else {
    out.converged = true;
  }
  for (auto& [id, T] : graph.poses) T = poseFromParams(params[id].data());
  out.final_chi2 = g2oChi2(graph);
  return out;
}

}  // namespace legslam
