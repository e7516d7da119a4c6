// Pose-graph backend and g2o I/O on the public 3D benchmarks (oracle values in shared/data/README.md)
// and on synthetic graphs with known solutions.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

#include "core/factor_test_utils.hpp"
#include "legslam/core/backend/pose_graph.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/g2o.hpp"

namespace legslam {
namespace {

const std::string kDir = std::string(LEGSLAM_DATA_DIR) + "/posegraph/";

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("legslam_pg_" + std::to_string(getpid()) + "_" + name)).string();
}

TEST(PoseGraphG2o, ParkingGarageInitialChi2) {
  const PoseGraph g = io::readG2o(kDir + "parking-garage.g2o");
  EXPECT_EQ(g.poses.size(), 1661u);
  EXPECT_EQ(g.edges.size(), 6275u);
  EXPECT_NEAR(g2oChi2(g), 16720.02, 0.1);
}

TEST(PoseGraphG2o, PublishedOptimumChi2) {
  const PoseGraph g = io::readG2o(kDir + "parking-garage_optimized.g2o");
  EXPECT_NEAR(g2oChi2(g), 1.2387, 5e-4);
}

TEST(PoseGraph, ParkingGarageReachesPublishedOptimum) {
  PoseGraph g = io::readG2o(kDir + "parking-garage.g2o");
  const auto start = std::chrono::steady_clock::now();
  const PoseGraphSummary s = optimizePoseGraph(g, {});
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "parking-garage: chi2 " << s.initial_chi2 << " -> " << s.final_chi2 << " in " << s.iterations
            << " iterations, " << s.seconds << " s solver, " << wall << " s total\n";
  EXPECT_NEAR(s.initial_chi2, 16720.02, 0.1);
  EXPECT_LE(s.final_chi2, 1.25);
  EXPECT_GE(s.final_chi2, 1.2387 - 1e-3);  // cannot beat the optimum of g2o's own error by much
  EXPECT_TRUE(s.converged) << s.report;
  EXPECT_LT(wall, 20.0);
  // The first pose is held fixed.
  EXPECT_LT((g.poses.begin()->second.t).norm(), 1e-12);
}

TEST(PoseGraph, Sphere2500Converges) {
  PoseGraph g = io::readG2o(kDir + "sphere2500.g2o");
  EXPECT_EQ(g.poses.size(), 2500u);
  EXPECT_EQ(g.edges.size(), 4949u);
  const PoseGraphSummary s = optimizePoseGraph(g, {});
  std::cout << "sphere2500: chi2 " << s.initial_chi2 << " -> " << s.final_chi2 << " in " << s.iterations
            << " iterations, " << s.seconds << " s\n";
  EXPECT_LT(s.final_chi2, 1e-3 * s.initial_chi2);
  EXPECT_TRUE(s.converged) << s.report;
  // Near the optimum the chi2 is close to the number of constraint dimensions (6 per edge) or below.
  EXPECT_LT(s.final_chi2, 6.0 * g.edges.size());
}

TEST(PoseGraph, GridGraphsConverge) {
  for (const char* name : {"tinyGrid3D.g2o", "smallGrid3D.g2o"}) {
    PoseGraph g = io::readG2o(kDir + name);
    const PoseGraphSummary s = optimizePoseGraph(g, {});
    std::cout << name << ": " << g.poses.size() << " poses, " << g.edges.size() << " edges, chi2 "
              << s.initial_chi2 << " -> " << s.final_chi2 << " in " << s.iterations << " iterations\n";
    EXPECT_TRUE(s.converged) << name << ": " << s.report;
    EXPECT_LT(s.final_chi2, s.initial_chi2) << name;
    // A second run from the optimum must not move it: it is a stationary point.
    PoseGraph again = g;
    const PoseGraphSummary s2 = optimizePoseGraph(again, {});
    EXPECT_NEAR(s2.final_chi2, s.final_chi2, 1e-6 * std::max(1.0, s.final_chi2)) << name;
  }
}

// A synthetic 3x3x3 grid with exact measurements, started far from the truth: the optimum is the
// truth (up to the fixed first pose) and chi2 goes to zero.
TEST(PoseGraph, SyntheticGridRecoversTruth) {
  std::mt19937 rng(5);
  PoseGraph truth;
  int id = 0;
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y)
      for (int z = 0; z < 3; ++z) {
        Pose3 T = test::randomPose(rng, 1.0, 0.3);
        T.t += Eigen::Vector3d(2.0 * x, 2.0 * y, 2.0 * z);
        truth.poses[id++] = T;
      }
  truth.poses[0] = Pose3();
  for (int a = 0; a < id; ++a)
    for (int b = a + 1; b < id; ++b) {
      if ((truth.poses[a].t - truth.poses[b].t).norm() > 3.0) continue;
      PoseGraphEdge e;
      e.i = a;
      e.j = b;
      e.measurement = truth.poses[a].inverse() * truth.poses[b];
      e.g2o_information = Matrix6d::Identity() * 100.0;
      e.g2o_information.bottomRightCorner<3, 3>() *= 4.0;
      e.information = lieInformationFromG2o(e.g2o_information);
      truth.edges.push_back(e);
    }
  PoseGraph g = truth;
  for (auto& [k, T] : g.poses)
    if (k != 0) T = T * Pose3::exp(test::randomVector(rng, 6, 0.3));
  const PoseGraphSummary s = optimizePoseGraph(g, {});
  EXPECT_GT(s.initial_chi2, 100.0);
  EXPECT_LT(s.final_chi2, 1e-12);
  for (const auto& [k, T] : g.poses) EXPECT_LT(Pose3::log(truth.poses[k].inverse() * T).norm(), 1e-7) << k;
}

// The information conversion: for a small error, g2o's chi2 equals the Lie cost xi^T information xi
// to first order, for a full (correlated) g2o information matrix.
TEST(PoseGraph, InformationConversionMatchesG2oChi2) {
  std::mt19937 rng(6);
  Matrix6d A = Matrix6d::Random();
  const Matrix6d omega = A * A.transpose() + Matrix6d::Identity();
  EXPECT_LT((g2oInformationFromLie(lieInformationFromG2o(omega)) - omega).norm(), 1e-10);
  for (int trial = 0; trial < 5; ++trial) {
    PoseGraph g;
    g.poses[0] = test::randomPose(rng);
    PoseGraphEdge e;
    e.i = 0;
    e.j = 1;
    e.measurement = test::randomPose(rng);
    e.g2o_information = omega;
    e.information = lieInformationFromG2o(omega);
    g.edges.push_back(e);
    const Vector6d xi = test::randomVector(rng, 6, 1e-4);
    g.poses[1] = g.poses[0] * e.measurement * Pose3::exp(xi);
    const double lie = xi.dot(e.information * xi);
    EXPECT_NEAR(g2oChi2(g) / lie, 1.0, 1e-3);
  }
}

TEST(PoseGraphG2o, WriteReadRoundTrip) {
  const PoseGraph g = io::readG2o(kDir + "tinyGrid3D.g2o");
  const std::string path = tempPath("roundtrip.g2o");
  io::writeG2o(path, g);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const PoseGraph back = io::readG2o(path);
  std::remove(path.c_str());
  ASSERT_EQ(back.poses.size(), g.poses.size());
  ASSERT_EQ(back.edges.size(), g.edges.size());
  for (const auto& [k, T] : g.poses) {
    EXPECT_EQ(back.poses.at(k).t, T.t);
    EXPECT_LT(so3::log(back.poses.at(k).q.conjugate() * T.q).norm(), 1e-15);
  }
  for (size_t n = 0; n < g.edges.size(); ++n) {
    EXPECT_EQ(back.edges[n].i, g.edges[n].i);
    EXPECT_EQ(back.edges[n].j, g.edges[n].j);
    EXPECT_EQ(back.edges[n].g2o_information, g.edges[n].g2o_information);
  }
  EXPECT_DOUBLE_EQ(g2oChi2(back), g2oChi2(g));
}

void expectReadError(const std::string& content, const std::string& expected_fragment) {
  const std::string path = tempPath("bad.g2o");
  {
    std::ofstream out(path);
    out << content;
  }
  try {
    io::readG2o(path);
    ADD_FAILURE() << "no error for:\n" << content;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(expected_fragment), std::string::npos) << msg;
  }
  std::remove(path.c_str());
}

TEST(PoseGraphG2o, ErrorsNameFileAndLine) {
  const std::string v0 = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n", v1 = "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";
  const std::string info = " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n";
  expectReadError(v0 + "VERTEX_SE3:QUAT 1 1 0 0 0 0 1\n", ":2: VERTEX_SE3:QUAT expects 8 numbers");
  expectReadError(v0 + v1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 0\n", ":3: EDGE_SE3:QUAT expects 30 numbers");
  expectReadError(v0 + "# comment\nVERTEX_SE3:QUAT 1 1 0 x 0 0 0 1\n", ":3: 'x' is not a number");
  expectReadError(v0 + v0, ":2: duplicate vertex id 0");
  expectReadError(v0 + "EDGE_SE3:QUAT 0 7 1 0 0 0 0 0 1" + info, ":2: edge names vertex 7");
  expectReadError(v0 + "VERTEX_SE2 1 0 0 0\n", ":2: unsupported tag 'VERTEX_SE2'");
  expectReadError("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 0\n", ":1: quaternion (qx qy qz qw) is zero");
  try {
    io::readG2o("/nonexistent/graph.g2o");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/graph.g2o"), std::string::npos);
  }
}

}  // namespace
}  // namespace legslam
