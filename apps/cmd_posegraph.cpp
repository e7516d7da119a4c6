// `legslam posegraph IN.g2o --out OUT.g2o`: 3D pose-graph optimisation of a g2o file.
#include <chrono>
#include <cstdio>

#include "commands.hpp"
#include "legslam/core/backend/pose_graph.hpp"
#include "legslam/io/g2o.hpp"

namespace legslam::apps {

int runPosegraph(const PosegraphOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  PoseGraph graph = io::readG2o(options.input);
  const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  PoseGraphOptions pg;
  pg.max_iterations = options.iterations;
  pg.threads = options.threads;
  const PoseGraphSummary s = optimizePoseGraph(graph, pg);
  io::writeG2o(options.output, graph);
  if (!options.quiet) {
    std::printf("%s: %zu vertices, %zu edges (read in %.2f s)\n", options.input.c_str(), graph.poses.size(),
                graph.edges.size(), read_s);
    std::printf("initial chi2: %.6f\n", s.initial_chi2);
    std::printf("final chi2:   %.6f\n", s.final_chi2);
    std::printf("iterations:   %d (%s)\n", s.iterations, s.converged ? "converged" : "not converged");
    std::printf("solver time:  %.3f s\n", s.seconds);
    std::printf("wrote %s\n", options.output.c_str());
  }
  return 0;
}

}  // namespace legslam::apps
