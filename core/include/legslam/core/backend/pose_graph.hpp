#pragma once
// 3D pose-graph optimisation (SE(3) poses, relative-pose edges) on Ceres, and the g2o chi2.
//
// Information matrices. An edge holds two views of the same information:
//  - g2o_information, as g2o files store it: order [t; q_xyz], for g2o's error e = [t; q_xyz] of
//    E = Z^-1 Xi^-1 Xj (quaternion with w >= 0);
//  - information, order [rot; trans], for legslam's Lie error xi = Log(E) = [phi; rho].
// Near E = identity, q_xyz = phi / 2 and t = rho to first order, i.e. e = M xi with
// M = [[0, I], [I/2, 0]], hence information = M^T g2o_information M:
//   rot-rot = Omega_qq / 4, rot-trans = Omega_qt / 2, trans-trans = Omega_tt.
// Use lieInformationFromG2o / g2oInformationFromLie to keep the two consistent.
#include <map>
#include <string>
#include <vector>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

struct PoseGraphEdge {
  int i = 0, j = 0;
  Pose3 measurement;        ///< Z = expected Xi^-1 Xj
  Matrix6d information{Matrix6d::Identity()};      ///< [rot; trans] order (the optimiser uses this)
  Matrix6d g2o_information{Matrix6d::Identity()};  ///< as read, [t; q_xyz] order (g2oChi2 uses this)
};

struct PoseGraph {
  std::map<int, Pose3> poses;  ///< vertex id -> T_world_vertex
  std::vector<PoseGraphEdge> edges;
};

struct PoseGraphOptions {
  int max_iterations = 100;            ///< Levenberg-Marquardt iterations at most
  int threads = 1;                     ///< Ceres threads for Jacobian evaluation and linear solver
  double function_tolerance = 1e-12;   ///< relative cost decrease that counts as converged
  double gradient_tolerance = 1e-12;   ///< max-norm of the gradient that counts as converged
  double parameter_tolerance = 1e-12;  ///< relative step size that counts as converged
};

struct PoseGraphSummary {
  double initial_chi2 = 0.0;  ///< g2oChi2 before optimisation
  double final_chi2 = 0.0;    ///< g2oChi2 after
  int iterations = 0;         ///< solver iterations (successful and unsuccessful steps)
  double seconds = 0.0;       ///< solver wall time
  bool converged = false;     ///< Ceres terminated by one of its tolerances
  std::string report;         ///< Ceres' one-line report
};

/// Converts between the [t; q_xyz] g2o information and the [rot; trans] Lie information (see above).
Matrix6d lieInformationFromG2o(const Matrix6d& g2o_information);
Matrix6d g2oInformationFromLie(const Matrix6d& information);

/// Optimises all poses except the one with the smallest id (held fixed to remove the gauge freedom),
/// minimising sum Log(Z^-1 Xi^-1 Xj)^T information Log(.) with Levenberg-Marquardt and a sparse
/// Cholesky solver (SuiteSparse). Edges naming unknown vertices are ignored.
PoseGraphSummary optimizePoseGraph(PoseGraph& graph, const PoseGraphOptions& options = {});

/// g2o's chi2: sum over edges of e^T g2o_information e, e = [t; q_xyz] of Z^-1 Xi^-1 Xj, with the
/// quaternion of the error taken with w >= 0.
double g2oChi2(const PoseGraph& graph);

}  // namespace legslam
