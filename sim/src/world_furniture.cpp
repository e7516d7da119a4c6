// Park furniture shared by the park worlds: benches and bike racks standing on the terrain.
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {

void addBench(TriangleMesh& mesh, const Terrain& terrain, const LoopFrame& f, double side, const Eigen::Vector2d& c) {
  const double yaw = std::atan2(f.tangent.y(), f.tangent.x());
  const double g = terrain.height(c.x(), c.y());
  const Eigen::Vector2d back = c + side * f.left * 0.25;
  mesh.addBox({c.x(), c.y(), g + 0.45}, {0.9, 0.22, 0.03}, yaw);
  mesh.addBox({back.x(), back.y(), g + 0.75}, {0.9, 0.025, 0.2}, yaw);
  for (double x : {-0.75, 0.75}) {
    const Eigen::Vector2d leg = c + f.tangent * x;
    mesh.addBox({leg.x(), leg.y(), g + 0.1}, {0.03, 0.2, 0.35}, yaw);
  }
}

void addBikeRack(TriangleMesh& mesh, const Terrain& terrain, const LoopFrame& f, double side, double inner,
                 double outer, int bars) {
  const double yaw = std::atan2(f.tangent.y(), f.tangent.x());
  constexpr double kTopHalfLength = 0.375;  // the top bar spans legs 0.7 m apart, plus their width
  for (int b = 0; b < bars; ++b) {  // inverted U bars standing perpendicular to the path
    const Eigen::Vector2d base = f.p + f.tangent * (0.9 * b);
    for (double d : {inner, outer}) {
      const Eigen::Vector2d q = base + side * f.left * d;
      const double g = terrain.height(q.x(), q.y());
      mesh.addBox({q.x(), q.y(), g + 0.2}, {0.025, 0.025, 0.6}, yaw);
    }
    const Eigen::Vector2d top = base + side * f.left * (0.5 * (inner + outer));
    mesh.addBox({top.x(), top.y(), terrain.height(top.x(), top.y()) + 0.8}, {0.025, kTopHalfLength, 0.025}, yaw);
  }
}

}  // namespace legslam::sim
